"""Exact evaluation of a Q-function on a tabular MDP (tabular.md section 8).

Per evaluation of Q_k (a table from ``agent.q_table(features)``), with pi_k = Boltzmann(Q_k, alpha):
  return_mean                 exact expected T-step return (or the mean of Monte-Carlo rollouts)
  normalized_return           (R - R_rand) / (R_exp - R_rand), R_exp: pi(Q*), R_rand: uniform
  normalized_return_smoothed  mean of the last 50 evaluations, the window zero-padded (Fu et al.)
  value_error                 E_k = sum_{s,a} d^{pi_k}(s, a) |Q_k - Q*|(s, a)
  tq_qstar_diff_abs_mean/max  |T Q_k - Q*| over all (s, a)
  corr_visitation_bellman_error, corr_visitation_value_error_change
      the Section-2 analysis: across (s, a), the correlation of d^{pi_{k-1}} with the Bellman
      error after the update |Q_k - T Q_{k-1}| and with E_k(s, a) - E_{k-1}(s, a),
      where E(s, a) = |Q - Q*|(s, a) (against the previous evaluation).
With an error estimate (DisCor, exact or sampled; its oracle), the Delta-versus-true-error
statistics of evaluation/error_tracking.py: delta_value_error, delta_covers_frac,
delta_spearman, and weights_tv_oracle for exact DisCor.
"""
from __future__ import annotations

from collections import deque
from typing import List

import numpy as np
import torch

from discor_platform.envs import make_env
from discor_platform.streams import EVAL_STREAM, episode_seed
from discor_platform.evaluation.error_tracking import exact_error_stats
from discor_platform.tabular.mdp import backup, boltzmann, expected_return, visitation

SMOOTH_WINDOW = 50


def _corr(x: np.ndarray, y: np.ndarray) -> float:
    x, y = x.ravel() - x.mean(), y.ravel() - y.mean()
    denom = np.linalg.norm(x) * np.linalg.norm(y)
    return float(x @ y / denom) if denom > 1e-12 else 0.0


class TabularEvaluator:
    def __init__(self, mdp, task: str, gamma: float, alpha: float, legacy_rollouts: bool,
                 mc_episodes: int = 0, make_env=None, seed: int = 0, error_table=None, weights_tv=None):
        """error_table() -> Delta [S, A] for the current Q, weights_tv() -> float: the
        weighting's error estimate and its distance to the oracle's weights, when it has them."""
        self.mdp, self.task, self.gamma, self.alpha = mdp, task, gamma, alpha
        self.error_table, self.weights_tv = error_table, weights_tv
        self.legacy, self.mc_episodes, self.make_env, self.seed = legacy_rollouts, mc_episodes, make_env, seed
        self.q_star = mdp.q_star(gamma, alpha)
        S, A = mdp.n_states, mdp.n_actions
        self.expert_return = expected_return(mdp, boltzmann(self.q_star, alpha), legacy_rollouts)
        self.random_return = expected_return(mdp, np.full((S, A), 1.0 / A), legacy_rollouts)
        self.window = deque([0.0] * SMOOTH_WINDOW, maxlen=SMOOTH_WINDOW)
        self.prev = None  # (|Q - Q*|, d^pi, T Q) of the previous evaluation
        self.last_return = float("nan")

    @classmethod
    def of_run(cls, cfg, mdp, task: str, alpha: float, error_table=None, weights_tv=None) -> "TabularEvaluator":
        """The evaluator of a run on a tabular MDP, sampled or exact mode: its Monte-Carlo rollouts
        in evaluation envs of the run's seed."""
        def eval_env(index=0):
            return make_env(cfg.env, cfg.seed, train=False, index=index)

        return cls(mdp, task, cfg.algo.gamma, alpha, cfg.env.legacy_rollouts, cfg.env.mc_eval_episodes, eval_env,
                   cfg.seed, error_table, weights_tv)

    def _monte_carlo(self, pi: np.ndarray) -> List[float]:
        """Mean of rollouts of pi in the env, each exactly T steps (as the exact return)."""
        env, returns = self.make_env(), []
        for j in range(self.mc_episodes):
            seed = episode_seed(self.seed, EVAL_STREAM, j)
            _, info = env.reset(seed=seed)
            rng, ret = np.random.default_rng(seed), 0.0
            for _ in range(self.mdp.horizon):
                _, r, _, _, info = env.step(int(rng.choice(pi.shape[1], p=pi[info["state"]])))
                ret += r
            returns.append(ret)
        return returns

    def evaluate(self, agent, step: int) -> List[dict]:
        Q = np.minimum(np.asarray(agent.q_table(self.mdp.features), np.float64), 1e5)
        pi = boltzmann(Q, self.alpha)
        if self.mc_episodes:
            rets = self._monte_carlo(pi)
            ret, std, n = float(np.mean(rets)), float(np.std(rets)), len(rets)
        else:
            ret, std, n = expected_return(self.mdp, pi, self.legacy), 0.0, 0
        norm = (ret - self.random_return) / (self.expert_return - self.random_return)
        if step > 0:  # the window averages the iterates after updates, as Fu et al. log them
            self.window.append(norm)
        d = visitation(self.mdp, pi)
        err = np.abs(Q - self.q_star)
        tq = backup(self.mdp, Q, self.gamma, self.alpha)
        tq_err = np.abs(tq - self.q_star)
        row = {"step": step, "task": self.task, "episodes": n, "return_mean": ret, "return_std": std,
               "success_rate": "", "normalized_return": norm,
               "normalized_return_smoothed": float(np.mean(self.window)),
               "value_error": float((d * err).sum()),
               "tq_qstar_diff_abs_mean": float(tq_err.mean()), "tq_qstar_diff_abs_max": float(tq_err.max())}
        if self.prev is not None:
            prev_err, prev_d, prev_tq = self.prev
            row["corr_visitation_bellman_error"] = _corr(prev_d, np.abs(Q - prev_tq))
            row["corr_visitation_value_error_change"] = _corr(prev_d, err - prev_err)
        if self.error_table is not None:
            row.update(exact_error_stats(self.error_table(), err, d))
        if self.weights_tv is not None:
            row["weights_tv_oracle"] = self.weights_tv()
        self.prev = (err, d, tq)  # what the next evaluation compares against
        self.last_return = ret
        return [row]

    def close(self) -> None:
        """Exact evaluation holds nothing to close (its Monte-Carlo envs are made per evaluation)."""

    def state_dict(self) -> dict:
        return {"last_return": self.last_return, "window": list(self.window),
                "prev": None if self.prev is None else [torch.from_numpy(x.copy()) for x in self.prev]}

    def load_state_dict(self, state: dict) -> None:
        self.last_return = float(state["last_return"])
        self.window = deque(state["window"], maxlen=SMOOTH_WINDOW)
        self.prev = None if state["prev"] is None else tuple(x.numpy() for x in state["prev"])
