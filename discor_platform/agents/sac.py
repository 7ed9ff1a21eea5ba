"""Soft Actor-Critic: tanh-Gaussian policy, twin critics with Polyak targets, automatic
entropy tuning. ``update(batch, weights)`` knows nothing of how the weights were chosen."""
from __future__ import annotations

import copy
import math
from typing import Dict

import numpy as np
import torch
from torch import nn

from discor_platform.agents import sac_losses as L
from discor_platform.agents.networks import StateActionEnsemble, mlp


class TanhGaussianActor(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, hidden, log_std_min: float, log_std_max: float):
        super().__init__()
        self.net = mlp(obs_dim, hidden, 2 * act_dim)
        self.log_std_min, self.log_std_max = log_std_min, log_std_max

    def forward(self, obs: torch.Tensor):
        mean, log_std = self.net(obs).chunk(2, dim=-1)
        return mean, log_std.clamp(self.log_std_min, self.log_std_max)

    def sample(self, obs: torch.Tensor):
        mean, log_std = self(obs)
        u = mean + log_std.exp() * torch.randn_like(mean)
        return torch.tanh(u), L.tanh_gaussian_log_prob(u, mean, log_std)


class SAC:
    n_critics = 2
    # DisCor's error target bootstraps from a fresh policy sample a''' ~ pi(.|s').
    resample_error_actions = True

    def __init__(self, cfg, spec, device: torch.device):
        obs_dim, act_dim = int(np.prod(spec.obs_shape)), spec.action_dim
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.cfg, self.device = cfg, device
        self.gamma, self.tau, self.q_lr = float(cfg.gamma), float(cfg.tau), float(cfg.critic_lr)
        hidden = list(cfg.hidden_sizes)
        self.actor = TanhGaussianActor(obs_dim, act_dim, hidden, cfg.log_std_min, cfg.log_std_max).to(device)
        self.critic = StateActionEnsemble(self.n_critics, obs_dim, act_dim, hidden).to(device)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        # MT-SAC: one temperature per task (the task read from the observation's one-hot),
        # else a scalar.
        self.n_tasks = int(spec.num_tasks) if cfg.per_task_alpha and spec.num_tasks > 1 else 1
        shape = (self.n_tasks,) if self.n_tasks > 1 else ()
        self.log_alpha = torch.full(shape, math.log(cfg.init_alpha), device=device, requires_grad=bool(cfg.learn_alpha))
        self.target_entropy = float(-act_dim if cfg.target_entropy is None else cfg.target_entropy)
        # foreach kernels: one launch per step for all parameters, not one per tensor.
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.actor_lr, foreach=True)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.critic_lr, foreach=True)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=cfg.alpha_lr) if cfg.learn_alpha else None

    def _alpha(self, obs: torch.Tensor):
        """(alpha per sample [B] or a scalar, log alpha per sample or the scalar)."""
        if self.n_tasks == 1:
            return self.log_alpha.detach().exp(), self.log_alpha
        log_alpha = self.log_alpha[obs[:, -self.n_tasks:].argmax(1)]
        return log_alpha.detach().exp(), log_alpha

    def q_values(self, critic: nn.Module, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return critic(obs, action)  # [n_critics, B]

    # ---- what DisCor asks of an agent ----
    def make_error_model(self) -> nn.Module:
        """One error model per critic: the critic's architecture plus one hidden layer."""
        hidden = list(self.cfg.hidden_sizes)
        return StateActionEnsemble(self.n_critics, self.obs_dim, self.act_dim, hidden + hidden[-1:])

    @torch.no_grad()
    def propose_next_actions(self, next_obs: torch.Tensor) -> torch.Tensor:
        return self.actor.sample(next_obs.flatten(1))[0]

    def update_error_target(self, target: nn.Module, online: nn.Module) -> None:
        L.polyak_(target.parameters(), online.parameters(), self.tau)

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool, step: int = 0) -> np.ndarray:
        obs_t = torch.as_tensor(obs, dtype=torch.float32, device=self.device).flatten(1)
        if deterministic:
            action = torch.tanh(self.actor(obs_t)[0])
        else:
            action = self.actor.sample(obs_t)[0]
        return action.cpu().numpy()

    def update(self, batch: Dict[str, torch.Tensor], weights: torch.Tensor) -> Dict[str, torch.Tensor]:
        obs, action, next_obs = batch["obs"].flatten(1), batch["action"], batch["next_obs"].flatten(1)
        B = obs.shape[0]
        alpha, log_alpha = self._alpha(obs)  # s' is of the same task as s

        # One actor pass serves the target (s', under no-grad use) and the policy loss (s).
        pi_action, log_prob = self.actor.sample(torch.cat([obs, next_obs]))
        with torch.no_grad():
            next_q = self.q_values(self.critic_target, next_obs, pi_action[B:].detach())
            target = L.soft_target(batch["reward"], batch["terminated"], batch["discount"], next_q,
                                   log_prob[B:].detach(), alpha)

        q = self.q_values(self.critic, obs, action)
        critic_loss = L.weighted_bellman_loss(q, target, weights)
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()

        # The policy gradient flows through the critics' inputs, not into their weights.
        self.critic.requires_grad_(False)
        q_pi = self.q_values(self.critic, obs, pi_action[:B])
        self.critic.requires_grad_(True)
        actor_loss = L.actor_loss(q_pi, log_prob[:B], alpha)
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_opt.step()

        info = {}
        if self.alpha_opt is not None:
            alpha_loss = L.alpha_loss(log_alpha, log_prob[:B], self.target_entropy)
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_opt.step()
            info["alpha_loss"] = alpha_loss.detach()

        L.polyak_(self.critic_target.parameters(), self.critic.parameters(), self.tau)
        td = (q - target).detach()
        info.update(
            critic_loss=critic_loss.detach(),
            actor_loss=actor_loss.detach(),
            alpha=alpha.mean(),
            entropy=-log_prob[:B].detach().mean(),
            q_mean=q.detach().mean(),
            target_mean=target.mean(),
            abs_td_mean=td.abs().mean(),
        )
        # Per-sample outputs for the weighting (PER priorities, DisCor error targets).
        info["td_error"] = td          # [n_critics, B]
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
