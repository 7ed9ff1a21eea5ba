"""DisCor (Kumar, Gupta, Levine 2020, Algorithm 3), one implementation for SAC and DQN.

Per learning step, for each critic i and its own error model Delta_i:
  weights   w_i = softmax_batch( -(1-d) gamma Delta_bar_i(s', a'') / tau_i )       (no grad)
  target    t_i = |Q_i(s, a) - y| + (1-d) gamma Delta_bar_i(s', a3)   with Q_i before the step
  loss      mean_b (Delta_i(s, a) - t_i)^2, Adam at the Q learning rate
  tau_i  <- (1 - eta) tau_i + eta mean_b Delta_i(s, a)                  (before the optimiser step)
  Delta_bar_i follows Delta_i by the agent's own target rule (Polyak for SAC, hard copy for DQN).
a'' and a3 are next actions proposed by the agent: for SAC one policy sample a' ~ pi(.|s'),
which the critic target then bootstraps from too (``next_actions=shared``: the agent's proposal
goes to its update in the step's Weighed), or two samples of their own (``independent``); for
discrete actions (``next_action_distribution``) the policy pi(.|s') itself, and then
Delta_bar(s', a'') = Delta_bar(s', a3) = sum_a' pi(a'|s') Delta_bar(s', a') exactly (the paper's
E_{a'~pi}; greedy pi is one-hot). The agent also supplies the error model's architecture; nothing
here knows which agent it serves.
"""
from __future__ import annotations

import copy
from typing import Dict

import numpy as np
import torch
import torch.nn.functional as F

from discor_platform import metrics
from discor_platform.agents import fused
from discor_platform.agents.flat import FlatOptimizer, flatten_
from discor_platform.protocols import Weighed
from discor_platform.weighting import temperature
from discor_platform.weighting.base import Weighting


def _compute(agent):
    """The agent's arithmetic (fp32, or bf16 hidden layers: agents/precision.py)."""
    return agent.compute()


_OUTPUT = {"linear": lambda x: x, "softplus": F.softplus, "relu": F.relu}


class DisCor(fused.Fusable, Weighting):
    on_device = True  # the error model trains beside the agent, on its device and its batches
    fusable = True    # the seeds' error models stack like the agents' networks (fused_networks)

    def __init__(self, cfg, agent, device: torch.device):
        self.cfg = cfg
        self.error_model = agent.make_error_model().to(device)
        self.error_target = flatten_(copy.deepcopy(self.error_model).requires_grad_(False))
        self.optimizer = FlatOptimizer(self.error_model, lr=cfg.lr or agent.q_lr)
        self.tau = torch.full((agent.n_critics,), float(cfg.tau_init), device=device)
        self.output = _OUTPUT[cfg.output]
        # Read every update: plain values, not OmegaConf reads (benchmarks/README.md).
        self.uniform_warmup_updates = int(cfg.uniform_warmup_updates)
        self.use_online_error_model = bool(cfg.use_online_error_model)
        self.power_discount, self.temperature = cfg.nstep_discount == "power", temperature.Temperature(cfg)
        self.shared_next_actions = cfg.next_actions == "shared"
        self.learning_steps = 0

    @classmethod
    def build(cls, cfg, *, agent, device, **parts):
        return cls(cfg, agent, device)

    # K seeds' error models trained together (agents/fused.py's Fusable.fuse, given the fused agent)
    fused_networks = {"error_model": "optimizer", "error_target": None}
    fused_tensors = {"tau": None}  # [K, n_critics]
    fused_counters = ("learning_steps",)

    def stack(self, name: str, modules, agent):
        return agent.fuse_error_models(modules)

    def fused_optimizer(self, name: str, stacked, n_seeds: int, agent):
        return fused.FusedFlatOptimizer(stacked, n_seeds, lr=self.cfg.lr or agent.q_lr)

    def on_add(self, idx: np.ndarray) -> None:
        """The training distribution is a re-weighting of uniform replay: nothing to track."""

    def _delta(self, model, obs, action) -> torch.Tensor:
        return self.output(model(obs, action))  # [n_critics, B]

    def _next_delta(self, model, next_obs, proposal, agent) -> torch.Tensor:
        """Delta at the agent's next actions, or its expectation under the agent's policy."""
        if agent.next_action_distribution:
            per_action = self.output(model.per_action(next_obs))  # [n_critics, B, A] ([K, ...])
            return (per_action * proposal.unsqueeze(-3)).sum(-1)
        return self._delta(model, next_obs, proposal)

    def _bootstrap(self, batch, agent) -> torch.Tensor:
        """(1 - d) gamma, with gamma^n for n-step returns unless nstep_discount=plain."""
        discount = batch["discount"] if self.power_discount else agent.gamma
        return (1.0 - batch["terminated"]) * discount

    @torch.no_grad()
    def weights(self, idx, batch, agent) -> Weighed:
        """The weights, the agent's proposal for its update, and Delta_bar(s', a3) for observe()."""
        with _compute(agent):
            return self._weights(batch, agent)

    def _weights(self, batch, agent) -> Weighed:
        # Shapes: [n_critics, B], or [K, n_critics, B] for K seeds trained together.
        next_obs, n = batch["next_obs"], batch["reward"].shape[-1]
        # Delta_bar at (s', a'') for the weights and at (s', a3) for the error target, in one
        # batched pass. Delta_bar does not change before observe() uses it, so this is exact.
        if agent.resample_error_actions and not self.shared_next_actions:
            both = torch.cat([next_obs, next_obs], dim=batch["reward"].dim() - 1)
            actions, _ = agent.propose_next_actions(both)  # 2B rows: nothing the update could reuse
            proposal = None
            deltas = self._delta(self.error_target, both, actions)
            delta_weights, delta_next_target = deltas[..., :n], deltas[..., n:]
            actions = actions[..., :n, :]
        else:  # one proposal; a sampling agent's update bootstraps from it too (shared)
            actions, proposal = agent.propose_next_actions(next_obs, shared=agent.resample_error_actions)
            delta_weights = delta_next_target = self._next_delta(self.error_target, next_obs, actions, agent)
        if self.learning_steps < self.uniform_warmup_updates:
            return Weighed(torch.full((*self.tau.shape, n), 1.0 / n, device=self.tau.device), proposal,
                           delta_next_target)
        if self.use_online_error_model:
            delta_weights = self._next_delta(self.error_model, next_obs, actions, agent)
        exponent = -self._bootstrap(batch, agent).unsqueeze(-2) * delta_weights / self.tau[..., None]
        # over the batch, one distribution per critic
        return Weighed(torch.softmax(exponent, dim=-1), proposal, delta_next_target)

    @torch.no_grad()
    def error_values(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Delta_i(s, a) of the online error models, [n_critics, B]."""
        return self._delta(self.error_model, obs, action)

    @torch.no_grad()
    def error_table(self, features) -> np.ndarray:
        """Delta(s, .) of every state of a tabular MDP: per-action error models (DQN) only."""
        obs = torch.as_tensor(features, device=self.tau.device)
        return self.output(self.error_model.per_action(obs))[0].double().cpu().numpy()

    def observe(self, idx, batch, info, agent, carry) -> Dict[str, torch.Tensor]:
        """``carry``: Delta_bar(s', a3) from this step's weights()."""
        with torch.no_grad():
            bellman_error = (info["q"] - info["target"].unsqueeze(-2)).abs()  # Q_i before this step's update
            error_target = bellman_error + self._bootstrap(batch, agent).unsqueeze(-2) * carry
        with _compute(agent):
            delta = self._delta(self.error_model, batch["obs"], batch["action"])
        per_critic_loss = ((delta - error_target) ** 2).mean(-1)
        self.optimizer.zero_grad()
        per_critic_loss.sum().backward()  # the models share no parameters: each learns its own loss
        self.optimizer.step()
        delta_mean = delta.detach().mean(-1)
        self.temperature.after_weights(self.tau, delta_mean)  # in place: tau is [n_critics] (or [K, n_critics])
        agent.update_error_target(self.error_target, self.error_model)
        self.learning_steps += 1
        stats = {"tau": self.tau.clone(), "delta_mean": delta_mean, "target_error_mean": error_target.mean(-1),
                 "error_loss": per_critic_loss.detach()}
        return {metrics.discor(k, i): v[..., i] for k, v in stats.items() for i in range(self.tau.shape[-1])}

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
