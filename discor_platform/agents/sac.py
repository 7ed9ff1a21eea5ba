"""Soft Actor-Critic: tanh-Gaussian policy, twin critics with Polyak targets, automatic
entropy tuning. ``update(batch, weights, proposal)`` knows nothing of how the weights were chosen."""
from __future__ import annotations

import copy
import functools
import math
from typing import Dict

import numpy as np
import torch
from torch import nn

from discor_platform.agents import fused, sac_losses
from discor_platform.agents.flat import FlatOptimizer, flatten_, matched_tensors
from discor_platform.agents.networks import StateActionEnsemble, mlp
from discor_platform.agents.precision import compute


class TanhGaussianActor(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, hidden, log_std_min: float, log_std_max: float):
        super().__init__()
        self.net = mlp(obs_dim, hidden, 2 * act_dim)
        self.log_std_min, self.log_std_max = log_std_min, log_std_max

    def forward(self, obs: torch.Tensor):
        mean, log_std = self.net(obs).chunk(2, dim=-1)
        return mean, log_std.clamp(self.log_std_min, self.log_std_max)

    @staticmethod
    def draw(mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
        """u ~ N(mean, exp(log_std)^2), reparameterised; the action is tanh(u)."""
        return mean + log_std.exp() * torch.randn_like(mean)

    def sample(self, obs: torch.Tensor):
        mean, log_std = self(obs)
        u = self.draw(mean, log_std)
        return torch.tanh(u), sac_losses.tanh_gaussian_log_prob(u, mean, log_std)


class SAC(fused.Fusable):
    # what it supports (config/validate.py reads these before any compute)
    action_types = ("continuous",)  # the action spaces it acts in
    fusable = True                  # seeds= stacks its seeds' networks (fused_networks)
    compilable = True               # compile=true torch.compiles its update's three regions
    mixed_precision = True          # precision=bf16 autocasts its learning step
    n_critics = 2
    next_action_distribution = False  # DisCor's a' ~ pi(.|s') are sampled (DQN sums over its pi exactly)
    # DisCor's next actions are policy samples: its own (independent) or the target's (shared).
    resample_error_actions = True

    @classmethod
    def build(cls, cfg, spec, device, *, precision, compile_, **parts):
        return cls(cfg, spec, device, precision, compile_)

    def __init__(self, cfg, spec, device: torch.device, precision: str = "fp32", compile_: bool = False):
        obs_dim, act_dim = int(np.prod(spec.obs_shape)), spec.action_dim
        self.obs_dim, self.act_dim, self.obs_shape = obs_dim, act_dim, tuple(spec.obs_shape)
        self.cfg, self.device = cfg, device
        self.compute = functools.partial(compute, device, precision)  # the hidden layers' arithmetic
        self.gamma, self.target_update_rate, self.q_lr = (float(cfg.gamma), float(cfg.target_update_rate),
                                                          float(cfg.critic_lr))
        hidden = list(cfg.hidden_sizes)
        self.actor = TanhGaussianActor(obs_dim, act_dim, hidden, cfg.log_std_min, cfg.log_std_max).to(device)
        self.critic = StateActionEnsemble(self.n_critics, obs_dim, act_dim, hidden).to(device)
        self.critic_target = flatten_(copy.deepcopy(self.critic).requires_grad_(False))
        # MT-SAC: one temperature per task (the task read from the observation's one-hot),
        # else a scalar.
        self.n_tasks = int(spec.num_tasks) if cfg.per_task_alpha and spec.num_tasks > 1 else 1
        shape = (self.n_tasks,) if self.n_tasks > 1 else ()
        self.log_alpha = torch.full(shape, math.log(cfg.init_alpha), device=device, requires_grad=bool(cfg.learn_alpha))
        self.target_entropy = float(-act_dim if cfg.target_entropy is None else cfg.target_entropy)
        # One flat buffer per network: one fused Adam kernel per step, not one per tensor.
        self.actor_opt = FlatOptimizer(self.actor, lr=cfg.actor_lr)
        self.critic_opt = FlatOptimizer(self.critic, lr=cfg.critic_lr)
        self.alpha_opt = _temperature_optimizer(self.log_alpha, cfg) if cfg.learn_alpha else None
        self.compiled = compile_
        self._bind_forwards(compile_)

    # K seeds trained together (agents/fused.py's Fusable.fuse): what is stacked, and its optimisers
    fused_networks = {"actor": "actor_opt", "critic": "critic_opt", "critic_target": None}
    fused_tensors = {"log_alpha": "alpha_opt"}

    def stack(self, name: str, modules):
        if name == "actor":
            actor = copy.copy(modules[0])  # the log-std bounds; its net stacked
            actor._modules = {"net": fused.stack_members([a.net for a in modules])}
            return actor
        return _fused_critic(modules)

    def fused_optimizer(self, name: str, stacked, n_seeds: int):
        if name == "alpha_opt":
            return _temperature_optimizer(stacked, self.cfg) if self.cfg.learn_alpha else None
        return fused.FusedFlatOptimizer(stacked, n_seeds,
                                        lr=self.cfg.actor_lr if name == "actor_opt" else self.cfg.critic_lr)

    def after_fuse(self) -> None:
        self._bind_forwards(self.compiled)  # this agent's networks, not the first seed's

    def _flat_obs(self, obs: torch.Tensor) -> torch.Tensor:
        """Observations [..., B, *obs_shape] as vectors [..., B, obs_dim] (any seed axis kept)."""
        return obs.flatten(obs.dim() - len(self.obs_shape))

    def _per_seed_mean(self, x: torch.Tensor) -> torch.Tensor:
        """A logged mean: a scalar, or one per seed."""
        return x.flatten(1).mean(1) if self.n_seeds else x.mean()

    def _alpha(self, obs: torch.Tensor):
        """(alpha per sample [B] or a scalar, log alpha per sample or the scalar). With seeds:
        [K, 1], one temperature per seed, or [K, B] with per-task temperatures ([K, T])."""
        if self.n_tasks == 1:
            log_alpha = self.log_alpha[:, None] if self.n_seeds else self.log_alpha
        else:
            task = obs[..., -self.n_tasks:].argmax(-1)  # the one-hot's task: [B], or [K, B]
            log_alpha = self.log_alpha.gather(-1, task) if self.n_seeds else self.log_alpha[task]
        return log_alpha.detach().exp(), log_alpha

    def q_values(self, critic: nn.Module, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return critic(obs, action)  # [n_critics, B]

    @torch.no_grad()
    def critic_values(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Q_i(s, a) of the online critics, [n_critics, B] (the Monte-Carlo error check)."""
        return self.critic(self._flat_obs(obs), action)

    # ---- what DisCor asks of an agent ----
    def make_error_model(self) -> nn.Module:
        """One error model per critic: the critic's architecture plus one hidden layer."""
        hidden = list(self.cfg.hidden_sizes)
        return StateActionEnsemble(self.n_critics, self.obs_dim, self.act_dim, hidden + hidden[-1:])

    def fuse_error_models(self, models) -> nn.Module:
        """The single-seed error models of ``make_error_model`` as one module of this fused agent."""
        return _fused_critic(models)

    @torch.no_grad()
    def propose_next_actions(self, next_obs: torch.Tensor, shared: bool = False):
        """(a' ~ pi(.|s'), None); shared: (a', (a', log pi(a'|s'))), the proposal that update
        bootstraps its critic target from when handed it."""
        if not shared:
            with self.compute():
                return self.actor.sample(self._flat_obs(next_obs))[0], None
        next_action, next_log_prob = self._policy_forward(self._flat_obs(next_obs))  # as update's own
        return next_action, (next_action, next_log_prob)

    def update_error_target(self, target: nn.Module, online: nn.Module) -> None:
        sac_losses.polyak_(*matched_tensors(target, online), self.target_update_rate)

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool, step: int = 0) -> np.ndarray:
        """Actions for observations [n_envs, *obs_shape] ([K, n_envs, ...] for K fused seeds:
        one stacked forward). In fp32 whatever ``precision``: for a few rows, casting the
        weights to bf16 costs more than the matmuls, and bf16 is for the learning step."""
        obs_t = self._flat_obs(torch.as_tensor(obs, dtype=torch.float32, device=self.device))
        mean, log_std = self.actor(obs_t)
        if deterministic:
            return torch.tanh(mean).cpu().numpy()
        # a ~ pi(.|s): sample()'s draw, without the log-density acting does not use
        return torch.tanh(self.actor.draw(mean, log_std)).cpu().numpy()

    @torch.no_grad()
    def mc_policy(self, obs: np.ndarray):
        """(a ~ pi(.|s), -alpha log pi(a|s)) for observations [n, *obs_shape]: the policy whose
        soft value the critics estimate, and its entropy bonus (the Monte-Carlo check)."""
        obs_t = self._flat_obs(torch.as_tensor(obs, dtype=torch.float32, device=self.device))
        action, log_prob = self.actor.sample(obs_t)
        alpha, _ = self._alpha(obs_t)
        return action.cpu().numpy(), (-alpha * log_prob).double().cpu().numpy()

    def _policy_forward_eager(self, obs):
        with self.compute():
            return self.actor.sample(obs)

    def _critic_forward_eager(self, obs, action, next_obs, next_action, next_log_prob, reward, terminated, discount,
                              weights, alpha):
        with self.compute():
            with torch.no_grad():
                next_q = self.q_values(self.critic_target, next_obs, next_action)
                target = sac_losses.soft_target(reward, terminated, discount, next_q, next_log_prob, alpha)
            q = self.q_values(self.critic, obs, action)
        return sac_losses.weighted_bellman_loss(q, target, weights), q, target  # a loss per seed with seeds

    def _actor_forward_eager(self, obs, pi_action, log_prob, alpha):
        # A new autocast region: the critics' weights have just changed.
        with self.compute():
            q_pi = self.q_values(self.critic, obs, pi_action)
        return sac_losses.actor_loss(q_pi, log_prob, alpha)

    def _bind_forwards(self, compile_: bool) -> None:
        """The forward passes of an update, eager or through torch.compile (fused elementwise
        kernels, forward and backward; the first calls compile, ~10-30 s). Three regions, each
        backpropagated once: the policy sample, the critic loss, the actor loss."""
        names = ("_policy_forward", "_critic_forward", "_actor_forward")
        for name in names:
            eager = getattr(self, name + "_eager")
            setattr(self, name, torch.compile(eager, dynamic=False) if compile_ else eager)

    def update(self, batch: Dict[str, torch.Tensor], weights: torch.Tensor, proposal=None) -> Dict[str, torch.Tensor]:
        """``proposal``: (a', log pi(a'|s')) of this batch's s' from propose_next_actions(shared=True)."""
        obs, action, next_obs = self._flat_obs(batch["obs"]), batch["action"], self._flat_obs(batch["next_obs"])
        alpha, log_alpha = self._alpha(obs)  # s' is of the same task as s

        # a ~ pi(.|s) for the policy loss (backpropagated); a' ~ pi(.|s') for the target under
        # no-grad: a separate pass, so the actor's backward runs over B rows, not 2B.
        pi_action, log_prob = self._policy_forward(obs)
        if proposal is not None:
            next_action, next_log_prob = proposal
        else:
            with torch.no_grad():
                next_action, next_log_prob = self._policy_forward(next_obs)
        critic_loss, q, target = self._critic_forward(obs, action, next_obs, next_action, next_log_prob,
                                                      batch["reward"], batch["terminated"], batch["discount"],
                                                      weights, alpha)
        self.critic_opt.zero_grad()
        critic_loss.sum().backward()
        self.critic_opt.step()

        # The policy gradient flows through the critics' inputs, not into their weights.
        self.critic.requires_grad_(False)
        actor_loss = self._actor_forward(obs, pi_action, log_prob, alpha)
        self.critic.requires_grad_(True)
        self.actor_opt.zero_grad()
        actor_loss.sum().backward()
        self.actor_opt.step()

        info = {}
        if self.alpha_opt is not None:
            alpha_loss = sac_losses.alpha_loss(log_alpha, log_prob, self.target_entropy)
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.sum().backward()
            self.alpha_opt.step()
            info["alpha_loss"] = alpha_loss.detach()

        sac_losses.polyak_(*matched_tensors(self.critic_target, self.critic), self.target_update_rate)
        td = (q - target.unsqueeze(-2)).detach()
        mean = self._per_seed_mean
        info.update(
            critic_loss=critic_loss.detach(),
            actor_loss=actor_loss.detach(),
            alpha=mean(alpha),
            entropy=-mean(log_prob.detach()),
            q_mean=mean(q.detach()),
            target_mean=mean(target),
            abs_td_mean=mean(td.abs()),
        )
        # Per-sample outputs for the weighting (PER priorities, DisCor error targets).
        info["td_error"] = td          # [n_critics, B] ([K, n_critics, B] with seeds)
        info["q"] = q.detach()         # predictions before this step's update
        info["target"] = target
        return info

    def state_dict(self) -> dict:
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "alpha_opt": self.alpha_opt.state_dict() if self.alpha_opt else None,
        }

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.critic_target.load_state_dict(state["critic_target"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        if self.alpha_opt is not None:
            self.alpha_opt.load_state_dict(state["alpha_opt"])


def _temperature_optimizer(log_alpha: torch.Tensor, cfg) -> torch.optim.Adam:
    """Adam on the temperature(s). The fused kernel keeps its step count on the device;
    the per-tensor one reads it back to the host every step (a GPU sync per update)."""
    fused_kernel = log_alpha.device.type in ("cpu", "cuda")
    return torch.optim.Adam([log_alpha], lr=cfg.alpha_lr, fused=fused_kernel or None)


def _fused_critic(critics) -> StateActionEnsemble:
    """K single-seed critic ensembles (or error models) as one of K x n members."""
    first = critics[0]
    stacked = copy.copy(first)
    stacked.n_seeds = len(critics)
    stacked._modules = {"net": fused.stack_members([c.net for c in critics])}
    return stacked
