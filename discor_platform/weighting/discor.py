"""DisCor (Kumar, Gupta, Levine 2020, Algorithm 3), one implementation for SAC and DQN.

Per learning step, for each critic i and its own error model Delta_i:
  weights   w_i = softmax_batch( -(1-d) gamma Delta_bar_i(s', a'') / tau_i )       (no grad)
  target    t_i = |Q_i(s, a) - y| + (1-d) gamma Delta_bar_i(s', a''')  with Q_i before the step
  loss      mean_b (Delta_i(s, a) - t_i)^2, Adam at the Q learning rate
  tau_i  <- (1 - eta) tau_i + eta mean_b Delta_i(s, a)                  (before the optimiser step)
  Delta_bar_i follows Delta_i by the agent's own target rule (Polyak for SAC, hard copy for DQN).
The agent supplies the next actions (a policy sample for SAC, argmax of the target Q for DQN),
the error model's architecture and the target rule; nothing here knows which agent it serves.
"""
from __future__ import annotations

import copy
from typing import Dict

import numpy as np
import torch
import torch.nn.functional as F

_OUTPUT = {"linear": lambda x: x, "softplus": F.softplus, "relu": F.relu}


class DisCor:
    def __init__(self, cfg, agent, device: torch.device):
        self.cfg = cfg
        self.error_model = agent.make_error_model().to(device)
        self.error_target = copy.deepcopy(self.error_model).requires_grad_(False)
        self.optimizer = torch.optim.Adam(self.error_model.parameters(), lr=cfg.lr or agent.q_lr, foreach=True)
        self.tau = torch.full((agent.n_critics,), float(cfg.tau_init), device=device)
        self.output = _OUTPUT[cfg.output]
        self.learning_steps = 0
        self._next_action = None

    def on_add(self, idx: np.ndarray) -> None:
        """The training distribution is a re-weighting of uniform replay: nothing to track."""

    def sample(self, replay, batch_size: int, rng: np.random.Generator, step: int) -> np.ndarray:
        return rng.integers(0, len(replay), size=batch_size)

    def _delta(self, model, obs, action) -> torch.Tensor:
        return self.output(model(obs, action))  # [n_critics, B]

    def _bootstrap(self, batch, agent) -> torch.Tensor:
        """(1 - d) gamma, with gamma^n for n-step returns unless nstep_discount=plain."""
        discount = batch["discount"] if self.cfg.nstep_discount == "power" else agent.gamma
        return (1.0 - batch["terminated"]) * discount

    @torch.no_grad()
    def weights(self, idx, batch, agent) -> torch.Tensor:
        self._next_action = agent.propose_next_actions(batch["next_obs"])
        n = batch["reward"].shape[0]
        if self.learning_steps < self.cfg.uniform_warmup_updates:
            return torch.full((len(self.tau), n), 1.0 / n, device=self.tau.device)
        model = self.error_model if self.cfg.use_online_error_model else self.error_target
        delta_next = self._delta(model, batch["next_obs"], self._next_action)
        exponent = -self._bootstrap(batch, agent) * delta_next / self.tau[:, None]
        return torch.softmax(exponent, dim=1)  # over the batch, one distribution per critic

    def observe(self, idx, batch, info, agent) -> Dict[str, torch.Tensor]:
        with torch.no_grad():
            next_action = agent.propose_next_actions(batch["next_obs"]) if agent.resample_error_actions \
                else self._next_action
            delta_next = self._delta(self.error_target, batch["next_obs"], next_action)
            bellman_error = (info["q"] - info["target"][None]).abs()  # Q_i before this step's update
            error_target = bellman_error + self._bootstrap(batch, agent) * delta_next
        delta = self._delta(self.error_model, batch["obs"], batch["action"])
        per_critic_loss = ((delta - error_target) ** 2).mean(1)
        self.optimizer.zero_grad(set_to_none=True)
        per_critic_loss.sum().backward()
        self.optimizer.step()
        delta_mean = delta.detach().mean(1)
        if not self.cfg.fixed_tau:
            self.tau.lerp_(delta_mean, self.cfg.tau_rate)
        agent.update_error_target(self.error_target, self.error_model)
        self.learning_steps += 1
        out = {}
        for i in range(len(self.tau)):
            out[f"discor_tau{i + 1}"] = self.tau[i].clone()
            out[f"discor_delta_mean{i + 1}"] = delta_mean[i]
            out[f"discor_target_error_mean{i + 1}"] = error_target[i].mean()
            out[f"discor_error_loss{i + 1}"] = per_critic_loss[i].detach()
        return out

    def state_dict(self) -> dict:
        return {"error_model": self.error_model.state_dict(), "error_target": self.error_target.state_dict(),
                "optimizer": self.optimizer.state_dict(), "tau": self.tau.clone(),
                "learning_steps": self.learning_steps}

    def load_state_dict(self, state: dict) -> None:
        self.error_model.load_state_dict(state["error_model"])
        self.error_target.load_state_dict(state["error_target"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.tau.copy_(state["tau"])
        self.learning_steps = int(state["learning_steps"])
