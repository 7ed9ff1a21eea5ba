"""Sampled-mode tabular distributions (tabular.md section 7, "Sampled mode"): per-transition
weights on a uniformly drawn replay batch, for a Q-learning agent (DQN with soft targets)
trained online on a tabular MDP whose exact model is known.

  uniform_sa     Unif(s, a):  w_i proportional to 1 / (mu(s_i, a_i) + 1e-6)
  onpolicy       w_i proportional to d^{pi_k}(s_i, a_i) / (mu(s_i, a_i) + 1e-6)
  discor_oracle  w_i = softmax_batch(-gamma^k (1 - d_i) sum_a' pi_k(a'|s'_i) |Q_k - Q*|(s'_i, a') / tau)
mu is the buffer's empirical state-action distribution; Q_k and pi_k = Boltzmann(Q_k) come
from the agent's target network (Q_k of the current sampled-FQI iteration) and are
recomputed when it changes. tau follows the paper's rule (weighting/temperature.py): after each
batch's weights, tau <- (1 - tau_rate) tau + tau_rate * the batch mean of |Q_k - Q*|(s_i, a_i), from
tau_init; tau_rule=mean_exponent is the earlier batch mean of the exponent's argument (+1e-6), and
fixed_tau keeps tau_init. Weights are normalised over the batch. The plain replay buffer
(w = 1) is ``uniform``, PER and DisCor (with the learned error model) are the deep ones.
"""
from __future__ import annotations

from typing import Dict

import numpy as np
import torch

from discor_platform.config.errors import ConfigError
from discor_platform.metrics import DISCOR_TAU1
from discor_platform.tabular.mdp import boltzmann, visitation
from discor_platform.weighting import temperature
from discor_platform.weighting.base import Weighting

MU_EPS = 1e-6


class StateIndex:
    """Observation row -> state id; the features of a tabular MDP are distinct per state."""

    def __init__(self, features: np.ndarray):
        rows = np.ascontiguousarray(features, np.float32)
        self.index = {row.tobytes(): s for s, row in enumerate(rows)}
        if len(self.index) != len(rows):
            raise ConfigError("this MDP gives several states the same observation; sampled-mode onpolicy, "
                              "uniform_sa and discor_oracle need to recognise states from observations")

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        rows = np.ascontiguousarray(obs, np.float32).reshape(len(obs), -1)
        return np.fromiter((self.index[r.tobytes()] for r in rows), np.int64, len(rows))


class TabularSampled(Weighting):
    """What the three share: the buffer's state-action counts mu, uniform draws, and (Q_k, pi_k,
    d^{pi_k}) from the agent's target network. Each subclass is one distribution's weights."""
    needs_model = True        # Q*, d^pi and the states' features: a tabular MDP's exact model
    needs_visitation = False  # its weights need d^{pi_k} (a T-step rollout per target copy)

    @classmethod
    def build(cls, cfg, *, agent, mdp, replay, device, **parts):
        return cls(cfg, agent, mdp, replay, device)

    def __init__(self, cfg, agent, mdp, replay, device):
        self.cfg, self.agent, self.mdp, self.replay, self.device = cfg, agent, mdp, replay, device
        self.states = StateIndex(mdp.features)
        S, A = mdp.n_states, mdp.n_actions
        self.counts = np.zeros(S * A, np.int64)                 # N(s, a) in the buffer
        self.slot_sa = np.full(replay.capacity, -1, np.int64)   # which (s, a) each slot holds
        self._version, self._cache = None, None
        self.tau = 1.0  # the oracle's temperature (kept by all: one checkpoint format)

    def on_add(self, idx: np.ndarray) -> None:
        old = self.slot_sa[idx]
        np.subtract.at(self.counts, old[old >= 0], 1)  # ring-buffer overwrites leave the buffer
        sa = self.states(self.replay.obs[idx]) * self.mdp.n_actions + self.replay.action[idx].astype(np.int64)
        self.slot_sa[idx] = sa
        np.add.at(self.counts, sa, 1)

    def _tables(self):
        """(Q_k, pi_k, d^{pi_k}) from the agent's target network, recomputed when it is copied."""
        version = self.agent.target_version
        if version != self._version:
            Q = self.agent.q_table(self.mdp.features, target=True)
            pi = boltzmann(Q, self.agent.temperature)
            d = visitation(self.mdp, pi).ravel() if self.needs_visitation else None
            self._version, self._cache = version, (Q, pi, d)
        return self._cache

    def _mu(self, idx: np.ndarray) -> np.ndarray:
        return self.counts[self.slot_sa[idx]] / max(1, len(self.replay))

    def _normalised(self, w: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(w / w.sum(), dtype=torch.float32, device=self.device)

    def state_dict(self) -> dict:
        return {"counts": torch.from_numpy(self.counts.copy()), "slot_sa": torch.from_numpy(self.slot_sa.copy()),
                "tau": self.tau}

    def load_state_dict(self, state: dict) -> None:
        self.counts, self.slot_sa = state["counts"].numpy().copy(), state["slot_sa"].numpy().copy()
        self.tau, self._version, self._cache = float(state["tau"]), None, None


class UniformSASampled(TabularSampled):
    """uniform_sa: Unif(s, a), w_i proportional to 1 / mu(s_i, a_i)."""

    def weights(self, idx, batch, agent) -> torch.Tensor:
        return self._normalised(1.0 / (self._mu(idx) + MU_EPS))


class OnPolicySampled(TabularSampled):
    """onpolicy: w_i proportional to d^{pi_k}(s_i, a_i) / mu(s_i, a_i)."""
    needs_visitation = True

    def weights(self, idx, batch, agent) -> torch.Tensor:
        d = self._tables()[2]
        return self._normalised(d[self.slot_sa[idx]] / (self._mu(idx) + MU_EPS))


class OracleSampled(TabularSampled):
    """discor_oracle: DisCor's weights with the true error |Q_k - Q*| for Delta_bar."""

    def __init__(self, cfg, agent, mdp, replay, device):
        super().__init__(cfg, agent, mdp, replay, device)
        self.tau = float(cfg.tau_init)  # the temperature of the next weights
        self.temperature = temperature.Temperature(cfg)
        self.logged_tau = self.tau

    def weights(self, idx, batch, agent) -> torch.Tensor:
        Q, pi, _ = self._tables()
        error = np.abs(Q - self.mdp.q_star(agent.gamma, agent.temperature))
        next_states = self.states(batch["next_obs"].cpu().numpy())
        bootstrap = ((1.0 - batch["terminated"]) * batch["discount"]).cpu().numpy()
        x = bootstrap * (pi[next_states] * error[next_states]).sum(1)
        self.tau = self.temperature.for_weights(self.tau, x.mean())
        weights = torch.softmax(torch.as_tensor(-x / self.tau, dtype=torch.float32, device=self.device), dim=0)
        self.logged_tau = self.tau
        # Algorithm 3 line 11: the batch mean of the error at (s_i, a_i), after the weights
        self.tau = self.temperature.after_weights(self.tau, error.ravel()[self.slot_sa[idx]].mean())
        return weights

    def observe(self, idx, batch, info, agent, carry=None) -> Dict[str, torch.Tensor]:
        return {DISCOR_TAU1: torch.tensor(self.logged_tau)}
