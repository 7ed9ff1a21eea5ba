"""DQN (Mnih et al. 2015) with Dopamine's defaults; options: double DQN, n-step returns
(through the replay's per-sample discount), soft (entropy-regularised) targets.
``update(batch, weights, proposal)`` knows nothing of how the weights were chosen."""
from __future__ import annotations

import copy
import functools
from typing import Dict

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from discor_platform.agents import fused
from discor_platform.agents.flat import FlatOptimizer, flatten_, hard_update_
from discor_platform.agents.networks import ActionIndexed, PerActionNet
from discor_platform.agents.precision import compute
from discor_platform.agents.rmsprop import DopamineRMSprop


def dqn_target(reward, terminated, discount, next_q_target, temperature: float = 0.0, next_q_online=None):
    """y = r + gamma^k (1 - d) V(s'): V = max_a Qbar (or Qbar at argmax_a Q for double DQN,
    or the soft value T logsumexp(Qbar / T) for temperature T > 0). Q values [..., B, A]."""
    if temperature > 0:
        value = temperature * torch.logsumexp(next_q_target / temperature, dim=-1)
    elif next_q_online is not None:
        value = next_q_target.gather(-1, next_q_online.argmax(-1, keepdim=True)).squeeze(-1)
    else:
        value = next_q_target.max(-1).values
    return reward + discount * (1.0 - terminated) * value


def weighted_td_loss(q, target, weights, huber: bool):
    """sum_b w_b l(Q(s_b, a_b) - y_b), l = Huber (delta 1) or the squared error (one per seed
    for inputs [K, B])."""
    per_sample = F.smooth_l1_loss(q, target, reduction="none", beta=1.0) if huber else (q - target) ** 2
    return (weights * per_sample).sum(-1)


class DQN(fused.Fusable):
    # what it supports (config/validate.py reads these before any compute)
    action_types = ("discrete",)
    fusable = True
    compilable = False  # its update runs eager
    mixed_precision = True
    n_critics = 1
    # DisCor's weights and error target both take E_{a'~pi(.|s')} Delta_bar(s', a') exactly:
    # the agent proposes pi(.|s') (one-hot greedy, or Boltzmann with a soft temperature).
    resample_error_actions = False
    next_action_distribution = True

    @classmethod
    def build(cls, cfg, spec, device, *, trainer_cfg, precision, **parts):
        return cls(cfg, spec, device, warmup_steps=trainer_cfg.warmup_steps, precision=precision)

    def __init__(self, cfg, spec, device: torch.device, warmup_steps: int = 0, precision: str = "fp32"):
        self.cfg, self.device, self.spec = cfg, device, spec
        self.compute = functools.partial(compute, device, precision)  # the hidden layers' arithmetic
        self.gamma, self.q_lr = float(cfg.gamma), float(cfg.lr)
        self.temperature = float(cfg.alpha)
        # Read every env step or update: plain numbers, not OmegaConf reads (benchmarks/README.md).
        self.eps_start, self.eps_end = float(cfg.eps_start), float(cfg.eps_end)
        self.eps_decay_steps = int(cfg.eps_decay_steps)
        self.eval_eps, self.double, self.huber = float(cfg.eval_eps), bool(cfg.double), bool(cfg.huber)
        self.target_update_period = int(cfg.target_update_period)
        self.error_policy_online = cfg.error_next_action == "online"
        self.n_actions = spec.action_dim
        self.warmup_steps = int(warmup_steps)
        self.q = PerActionNet(spec.obs_shape, self.n_actions, list(cfg.hidden_sizes)).to(device)
        self.q_target = flatten_(copy.deepcopy(self.q).requires_grad_(False))
        self.opt = self._optimizer(self.q)
        self.updates = 0
        self._copied = False

    def _optimizer(self, module: nn.Module, n_seeds: int = 0) -> FlatOptimizer:
        """One flat buffer: one optimiser kernel per step, not one per tensor (over K seeds'
        stacked networks when n_seeds > 0)."""
        cfg = self.cfg
        opt, kwargs = (fused.FusedFlatOptimizer, {"n_seeds": n_seeds}) if n_seeds else (FlatOptimizer, {})
        if cfg.optimizer in ("rmsprop", "rmsprop_torch"):  # Dopamine's (TF1) or torch's semantics
            cls = DopamineRMSprop if cfg.optimizer == "rmsprop" else torch.optim.RMSprop
            return opt(module, optimizer=cls, lr=cfg.lr, alpha=cfg.rms_decay, eps=cfg.rms_eps, centered=True,
                       **kwargs)
        return opt(module, lr=cfg.lr, eps=cfg.adam_eps, **kwargs)

    def epsilon(self, step: int) -> float:
        """1 during the warm-up, then linear to eps_end over eps_decay_steps (Dopamine)."""
        frac = min(1.0, max(0.0, (step - self.warmup_steps) / max(1, self.eps_decay_steps)))
        return self.eps_start + frac * (self.eps_end - self.eps_start)

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool, step: int = 0) -> np.ndarray:
        """Actions for observations [n_envs, *obs_shape] ([K, n_envs, ...] for K fused seeds:
        one stacked forward), in fp32 whatever ``precision`` (as SAC.act)."""
        obs = np.asarray(obs)
        obs_t = torch.as_tensor(obs if obs.dtype == np.uint8 else obs.astype(np.float32), device=self.device)
        q = self.q(obs_t)
        temperature = self.temperature
        if temperature > 0 and not deterministic:
            return torch.distributions.Categorical(logits=q / temperature).sample().cpu().numpy()
        greedy = q.argmax(-1)
        eps = self.eval_eps if deterministic else self.epsilon(step)
        explore = torch.rand(greedy.shape, device=self.device) < eps
        random = torch.randint(0, self.n_actions, greedy.shape, device=self.device)
        return torch.where(explore, random, greedy).cpu().numpy()

    @torch.no_grad()
    def mc_policy(self, obs: np.ndarray):
        """(action, bonus) for observations [n, *obs_shape]: the policy whose value Q estimates
        (the Monte-Carlo check): greedy with no bonus (Q*), or Boltzmann at the soft temperature T
        with -T log pi(a|s) (the soft value T logsumexp(Q / T) the target bootstraps from)."""
        obs = np.asarray(obs)
        obs_t = torch.as_tensor(obs if obs.dtype == np.uint8 else obs.astype(np.float32), device=self.device)
        q = self.q(obs_t).double()
        if self.temperature > 0:
            log_pi = torch.log_softmax(q / self.temperature, dim=-1)
            action = torch.distributions.Categorical(logits=log_pi).sample()
            bonus = -self.temperature * log_pi.gather(-1, action.unsqueeze(-1)).squeeze(-1)
            return action.cpu().numpy(), bonus.cpu().numpy()
        return q.argmax(-1).cpu().numpy(), np.zeros(len(obs))

    @torch.no_grad()
    def q_table(self, features: np.ndarray, target: bool = False) -> np.ndarray:
        """Q(s, .) (or Qbar) for every state of a tabular MDP, from its feature matrix."""
        net = self.q_target if target else self.q
        return net(torch.as_tensor(features, device=self.device)).double().cpu().numpy()

    @torch.no_grad()
    def critic_values(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Q(s, a), [1, B] (the Monte-Carlo error check)."""
        return self.q(obs).gather(-1, action.long().unsqueeze(-1)).squeeze(-1).unsqueeze(-2)

    @property
    def target_version(self) -> int:
        """Changes exactly when the target network is copied: Qbar is Q_k of sampled FQI."""
        return self.updates // self.target_update_period

    # ---- what DisCor asks of an agent ----
    def make_error_model(self) -> nn.Module:
        """Delta(s, .) per action with its own torso: the Q network plus one hidden layer."""
        hidden = list(self.cfg.hidden_sizes)
        return ActionIndexed(PerActionNet(self.spec.obs_shape, self.n_actions, hidden + hidden[-1:]))

    @torch.no_grad()
    def propose_next_actions(self, next_obs: torch.Tensor, shared: bool = False):
        """(pi(.|s') for DisCor's next-state error [..., B, A], the proposal for update): the policy
        of the online Q (error_next_action=online) or of the target Qbar (target); greedy, or
        Boltzmann at alpha (config/algo_schema.py cites both readings of the paper). The proposal
        is Q(s', .) where double DQN's target needs that same forward pass, else None."""
        with self.compute():
            q = (self.q if self.error_policy_online else self.q_target)(next_obs)
        return self.policy_probs(q.float()), q if self.error_policy_online and self.double else None

    def policy_probs(self, q: torch.Tensor) -> torch.Tensor:
        if self.temperature > 0:
            return torch.softmax(q / self.temperature, dim=-1)
        return F.one_hot(q.argmax(-1), q.shape[-1]).to(q.dtype)

    def update_error_target(self, target: nn.Module, online: nn.Module) -> None:
        if self._copied:  # the error target is copied together with the Q target
            hard_update_(target, online)

    def update(self, batch: Dict[str, torch.Tensor], weights: torch.Tensor, proposal=None) -> Dict[str, torch.Tensor]:
        """``proposal``: the online Q(s', .) of this batch from propose_next_actions (double DQN)."""
        obs, action, next_obs = batch["obs"], batch["action"].long(), batch["next_obs"]
        with self.compute():
            with torch.no_grad():
                next_online = None
                if self.double:
                    next_online = proposal if proposal is not None else self.q(next_obs)
                target = dqn_target(batch["reward"], batch["terminated"], batch["discount"], self.q_target(next_obs),
                                    self.temperature, next_online)
            q = self.q(obs).gather(-1, action.unsqueeze(-1)).squeeze(-1)  # [B] ([K, B] with seeds)
        loss = weighted_td_loss(q, target, weights.reshape(q.shape), self.huber)
        self.opt.zero_grad()
        loss.sum().backward()  # the seeds share no parameters: each learns its own loss
        self.opt.step()
        self.updates += 1
        self._copied = self.updates % self.target_update_period == 0
        if self._copied:
            hard_update_(self.q_target, self.q)
        for single in self.singles:  # fused: each seed's own agent counts as its single run would
            single.updates, single._copied = self.updates, self._copied
        td = (q - target).detach()
        # [n_critics = 1, B] per-sample outputs ([K, 1, B] with seeds); scalars (or one per seed)
        return {"q_loss": loss.detach(), "q_mean": q.detach().mean(-1), "target_mean": target.mean(-1),
                "abs_td_mean": td.abs().mean(-1), "td_error": td.unsqueeze(-2), "q": q.detach().unsqueeze(-2),
                "target": target}

    # K seeds trained together (agents/fused.py's Fusable.fuse): what is stacked, and its optimiser
    fused_networks = {"q": "opt", "q_target": None}
    fused_counters = ("updates",)

    def stack(self, name: str, modules):
        return fused.StackedPerActionNet(modules)

    def fused_optimizer(self, name: str, stacked, n_seeds: int):
        return self._optimizer(stacked, n_seeds)

    def after_seed_load(self) -> None:
        self._copied = False

    def fuse_error_models(self, models) -> nn.Module:
        """The single-seed error models of ``make_error_model`` as one module of this fused agent."""
        return ActionIndexed(fused.StackedPerActionNet([m.net for m in models]))

    def state_dict(self) -> dict:
        return {"q": self.q.state_dict(), "q_target": self.q_target.state_dict(), "opt": self.opt.state_dict(),
                "updates": self.updates}

    def load_state_dict(self, state: dict) -> None:
        self.q.load_state_dict(state["q"])
        self.q_target.load_state_dict(state["q_target"])
        self.opt.load_state_dict(state["opt"])
        self.updates = int(state["updates"])
        self._copied = False
