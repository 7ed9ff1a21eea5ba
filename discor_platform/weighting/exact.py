"""The training distributions of exact-mode FQI (tabular.md section 7): weights over every
(s, a) of the MDP (row s * A + a), normalised to sum 1, chosen before each iteration's fit.
Protocol (exact_fqi.py calls them in this order each iteration k):
  ``distribution(y_k) -> [S * A]``   the weights for fitting Q_k's targets y_k = T Q_k
  ``refit``                          None, or (f, y_k) -> weights recomputed during the fit (PER)
  ``observe(fit_info) -> metrics``   after the fit (DisCor's Delta recursion)
  ``state_dict()`` / ``load_state_dict()``

  uniform        Unif(s, a)
  onpolicy       d^{pi_k}(s, a), the T-step state-action visitation of Boltzmann(Q_k)
  replay         the mean of d^{pi_j} over j <= k (all past iterations, or the last `window`)
  per            |f(s, a) - y_k(s, a)|, exponent 1, no importance correction, recomputed from
                 the current fit every few projection steps (Fu et al.'s robust_prioritized)
  discor         b(s, a) exp(-gamma [P^{pi_k} Delta_k](s, a) / tau_k), with the exact error
                 recursion Delta_{k+1} = |Q_{k+1} - T Q_k| + gamma P^{pi_k} Delta_k, Delta_0 = 0
                 (DisCor Algorithm 1; delta_init=true_error starts from |Q_0 - Q*| instead,
                 delta_init=reward_bound from a bound on it that needs only R, gamma and alpha);
                 b = Unif(s, a) or the replay mixture (exact_base)
  discor_oracle  the same with Delta_k replaced by the true error |Q_k - Q*|
tau_k follows the paper's rule (App. H.2, weighting/temperature.py): tau_{k+1} = (1 - eta) tau_k
+ eta E_b[Delta_k] from tau_0 = tau_init, one FQI iteration counting as one update (eta = tau_rate);
tau_rule=mean_exponent is the earlier tabular rule tau_k = E_b[gamma P^{pi_k} Delta_k] + 1e-6, and
fixed_tau keeps tau_init.
"""
from __future__ import annotations

from collections import deque
from types import SimpleNamespace
from typing import Dict

import numpy as np
import torch

from discor_platform.evaluation.error_tracking import total_variation
from discor_platform.metrics import DISCOR_DELTA_TABLE_MEAN, DISCOR_TAU1
from discor_platform.tabular.mdp import boltzmann, p_pi, visitation
from discor_platform.weighting import implementation, temperature


def _normalised(w: np.ndarray, device) -> torch.Tensor:
    w = np.asarray(w, np.float64).ravel()
    total = w.sum()
    w = w / total if total > 0 else np.full_like(w, 1.0 / w.size)
    return torch.as_tensor(w, dtype=torch.float32, device=device)


class ExactWeighting:
    """Weights over the whole table; subclasses choose them. Stateless and learning nothing
    from the fit unless a subclass says otherwise."""
    # What it needs and supports, read by config/validate.py (weighting/base.py's Weighting says
    # the same of the online ones). Exact mode has no replay and one seed a run: no exact class
    # can do either, so on_device and fusable stay False (inherited or not, no claim is made).
    sources = ("exact",)   # trainer.source it runs under (a plug-in's; the package's: its schema's)
    needs_model = False    # beyond what every exact-mode fit reads (R, P): Q* or d^pi
    on_device = False
    fusable = False
    keys = None             # the keys its yaml may hold besides _target_ and name (None: not checked)
    equal_weights = False  # the weights vary over (s, a): the loop computes their statistics
    refit = None           # weights that do not depend on the fit in progress
    error_estimate = None  # () -> its estimate of |Q_k - Q*| over (s, a), for the evaluator (DisCor)
    weights_tv_oracle = None  # () -> TV between its weights and the oracle's (DisCor)

    def __init__(self, cfg, agent, mdp, device):
        self.cfg, self.agent, self.mdp, self.device = cfg, agent, mdp, device

    @classmethod
    def check(cls, w, source: str) -> None:
        """Its own keys' ranges: ConfigError in one line (config/validate.py calls it before any compute)."""

    @classmethod
    def build(cls, cfg, agent, mdp, device):
        return cls(cfg, agent, mdp, device)

    def policy(self) -> np.ndarray:
        return boltzmann(self.agent.q_table(), self.agent.temperature)

    def observe(self, info) -> Dict[str, torch.Tensor]:
        return {}

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass


class ExactUniform(ExactWeighting):
    equal_weights = True  # the loop logs the statistics of equal weights, uncomputed

    def distribution(self, target) -> torch.Tensor:
        return _normalised(np.ones(self.mdp.n_states * self.mdp.n_actions), self.device)


def _states_only(d: np.ndarray) -> np.ndarray:
    """w(s, a) = d(s) for every a (Fu et al.'s weight_states_only)."""
    return np.repeat(d.sum(1, keepdims=True), d.shape[1], axis=1)


class OnPolicy(ExactWeighting):
    needs_model = True  # d^pi, from the MDP's dynamics

    def distribution(self, target) -> torch.Tensor:
        d = visitation(self.mdp, self.policy())
        return _normalised(_states_only(d) if self.cfg.states_only else d, self.device)


class ReplayMixture(ExactWeighting):
    """An infinite (or `window`-long) replay of all past on-policy data, exactly."""
    needs_model = True  # the past d^pi_j, from the MDP's dynamics

    def __init__(self, cfg, agent, mdp, device):
        super().__init__(cfg, agent, mdp, device)
        self.history = deque(maxlen=cfg.window)
        self.total = np.zeros((mdp.n_states, mdp.n_actions))
        self.count = 0

    def distribution(self, target) -> torch.Tensor:
        d = visitation(self.mdp, self.policy())
        if self.cfg.window is None:
            self.total += d
            self.count += 1
            mix = self.total / self.count
        else:
            self.history.append(d)
            mix = np.mean(self.history, axis=0)
        return _normalised(_states_only(mix) if self.cfg.states_only else mix, self.device)

    def state_dict(self) -> dict:
        return {"total": torch.from_numpy(self.total.copy()), "count": self.count,
                "history": [torch.from_numpy(h.copy()) for h in self.history]}

    def load_state_dict(self, state: dict) -> None:
        self.total, self.count = state["total"].numpy().copy(), int(state["count"])
        self.history = deque((h.numpy().copy() for h in state["history"]), maxlen=self.cfg.window)


class ExactPER(ExactWeighting):
    """|f - y_k| of the fit in progress: from Q_k's network before the fit, then refitted
    every few projection steps."""

    def distribution(self, target: torch.Tensor) -> torch.Tensor:
        return self.refit(self.agent.predict(), target)

    @staticmethod
    def refit(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        err = (pred - target).abs()
        total = err.sum()
        return err / total if total > 0 else torch.full_like(err, 1.0 / err.numel())


class ExactDisCor(ExactWeighting):
    """b(s, a) exp(-x / tau_k), x = gamma [P^{pi_k} Delta_k](s, a), tau_k by the temperature rule.
    b is Unif(s, a) or the replay mixture (``exact_base``)."""
    oracle = False  # ExactOracle: the true error in place of Delta

    def __init__(self, cfg, agent, mdp, device):
        super().__init__(cfg, agent, mdp, device)
        self._next_error = None
        self.tau = float(cfg.tau_init)  # the temperature of the next weights
        self._mean_error = None           # E_b[Delta_k] of the last weights: tau's next step
        self.temperature = temperature.Temperature(cfg)
        self.replay = ReplayMixture(_mixture_cfg(), agent, mdp, device) if cfg.exact_base == "replay" else None
        self._base = np.full((mdp.n_states, mdp.n_actions), 1.0 / (mdp.n_states * mdp.n_actions))
        # Delta_0: Algorithm 1's zero, the true initial error (a diagnostic) or its Q*-free
        # bound; the oracle reads the true error throughout
        start = "zero" if self.oracle else str(cfg.delta_init)
        self.delta = {"zero": lambda: np.zeros_like(self._base), "true_error": self._true_error,
                      "reward_bound": self._error_bound}[start]()

    def _true_error(self) -> np.ndarray:
        return np.abs(self.agent.q_table() - self.mdp.q_star(self.agent.gamma, self.agent.temperature))

    def _error_bound(self) -> np.ndarray:
        """max(hi - Q_0, Q_0 - lo) >= |Q_0 - Q*|, with Q*(s, a) = R(s, a) + gamma E V*(s') in
        [R(s, a) + gamma R_min / (1 - gamma), R(s, a) + gamma (R_max + alpha log A) / (1 - gamma)]
        (the soft V lies between max_a Q and max_a Q + alpha log A)."""
        R, gamma, alpha = self.mdp.R, self.agent.gamma, self.agent.temperature
        lo = R + gamma * R.min() / (1 - gamma)
        hi = R + gamma * (R.max() + alpha * np.log(self.mdp.n_actions)) / (1 - gamma)
        q0 = self.agent.q_table()
        return np.maximum(hi - q0, q0 - lo)

    def error_estimate(self) -> np.ndarray:
        """Delta for the current Q_k (the oracle's is the true error)."""
        return self._true_error() if self.oracle else self.delta

    def _weights_of(self, error: np.ndarray, base: np.ndarray, pi: np.ndarray):
        """(weights [S, A] summing to 1, gamma P^pi error, tau) for an error table."""
        next_error = self.agent.gamma * p_pi(self.mdp, pi, error)  # the error the target inherits
        tau = self.temperature.for_weights(self.tau, (base * next_error).sum())
        exponent = -next_error / tau
        w = base * np.exp(exponent - exponent.max())  # stable: max subtracted
        return w / w.sum(), next_error, tau

    def distribution(self, target) -> torch.Tensor:
        if self.replay is not None:
            self._base = self.replay.distribution(target).double().cpu().numpy().reshape(self.delta.shape)
        error = self.error_estimate()
        w, self._next_error, self.tau = self._weights_of(error, self._base, self.policy())
        self._mean_error = float((self._base * error).sum())
        return _normalised(w, self.device)

    def weights_tv_oracle(self) -> float:
        """How far the next weights are from the oracle's on the same Q_k and base."""
        pi = self.policy()
        return total_variation(self._weights_of(self.error_estimate(), self._base, pi)[0],
                               self._weights_of(self._true_error(), self._base, pi)[0])

    def observe(self, info) -> Dict[str, torch.Tensor]:
        if not self.oracle:
            shape = self.delta.shape
            bellman_after = (info["q"][0] - info["target"]).abs().double().cpu().numpy().reshape(shape)
            self.delta = bellman_after + self._next_error
        logged = {DISCOR_TAU1: torch.tensor(self.tau), DISCOR_DELTA_TABLE_MEAN: torch.tensor(float(self.delta.mean()))}
        self.tau = self.temperature.after_weights(self.tau, self._mean_error)  # after the weights that used tau_k
        return logged

    def state_dict(self) -> dict:
        state = {"delta": torch.from_numpy(self.delta.copy()), "tau": self.tau}
        if self.replay is not None:
            state.update(replay=self.replay.state_dict(), base=torch.from_numpy(self._base.copy()))
        return state

    def load_state_dict(self, state: dict) -> None:
        self.delta, self.tau = state["delta"].numpy().copy(), float(state["tau"])
        if self.replay is not None:
            self.replay.load_state_dict(state["replay"])
            self._base = state["base"].numpy().copy()


class ExactOracle(ExactDisCor):
    """DisCor's weights with Delta_k replaced by the true error |Q_k - Q*|."""
    needs_model = True  # Q*
    oracle = True


def _mixture_cfg():
    """The replay mixture DisCor re-weights: all past iterations, (s, a) weights."""
    return SimpleNamespace(window=None, states_only=False)


def make_exact_weighting(cfg, agent, mdp, device):
    """The distribution its schema (or, from outside the package, its yaml's ``_target_``) names,
    built by its ``build``."""
    return implementation(cfg, "exact").build(cfg, agent, mdp, device)
