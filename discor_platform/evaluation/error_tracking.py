"""Does DisCor's error estimate Delta track the true error? (Its whole mechanism: Delta is
meant to upper-bound |Q_k - Q*| and to rank transitions by it.)

Exact (tabular MDPs, where Q* is known), per evaluation of Q_k with pi_k = Boltzmann(Q_k):
  delta_value_error   sum_{s,a} d^{pi_k} Delta_k: the estimate of value_error (sum d^{pi_k} |Q_k - Q*|)
  delta_covers_frac   sum_{s,a} d^{pi_k} 1[Delta_k >= |Q_k - Q*|]: the upper-bound claim, under d^{pi_k}
  delta_spearman      Spearman rank correlation of Delta_k with |Q_k - Q*| over every (s, a)
  weights_tv_oracle   (exact DisCor) 1/2 sum |w - w_oracle|: DisCor's next weights against the
                      oracle's (Delta := |Q_k - Q*|) on the same Q_k and base distribution
Monte Carlo (any single-task online env; evaluation/monte_carlo.py runs the episodes), over
the (s, a) of episodes of the policy whose value the critics estimate (SAC: a ~ pi, soft;
DQN: greedy), continued past the time limit so the pairs kept miss at most gamma^H <= 1e-3 of
their tail, with G the return the critic's target sums (soft_returns_to_go):
  mc_return_to_go_mean, mc_q_abs_error (mean |Q - G|), and with an error model
  mc_delta_mean, mc_delta_covers_frac (fraction Delta >= |Q - G|), mc_delta_spearman.
With several critics (SAC's twins) each critic is compared with its own error model and the
statistics are averaged over critics.
"""
from __future__ import annotations

import warnings

import numpy as np

from discor_platform import metrics as m


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Rank correlation (ties averaged); NaN when either side is constant (e.g. Delta_0 = 0)."""
    x, y = np.asarray(x, np.float64).ravel(), np.asarray(y, np.float64).ravel()
    if x.size < 2 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan")
    from scipy.stats import spearmanr  # here: scipy.stats costs every run's start ~0.6 s

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(spearmanr(x, y).statistic)


def exact_error_stats(delta: np.ndarray, error: np.ndarray, d: np.ndarray) -> dict:
    """delta, error (|Q_k - Q*|) and d (d^{pi_k}, sums to 1): [S, A] tables."""
    return {"delta_value_error": float((d * delta).sum()),
            "delta_covers_frac": float((d * (delta >= error)).sum() / d.sum()),
            "delta_spearman": spearman(delta, error)}


def total_variation(p: np.ndarray, q: np.ndarray) -> float:
    return 0.5 * float(np.abs(np.asarray(p, np.float64) - np.asarray(q, np.float64)).sum())


def discounted_returns_to_go(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """G_t = sum_{j >= t} gamma^(j - t) r_j of one episode."""
    out, g = np.empty(len(rewards)), 0.0
    for t in range(len(rewards) - 1, -1, -1):
        g = float(rewards[t]) + gamma * g
        out[t] = g
    return out


def soft_returns_to_go(rewards: np.ndarray, bonus: np.ndarray, gamma: float) -> np.ndarray:
    """G_t = r_t + sum_{j >= 1} gamma^j (r_{t+j} + b_{t+j}): the fixed point of y = r + gamma (Q(s', a') + b'),
    the entropy bonus b = -alpha log pi(a|s) from the next step on (SAC's soft Q; b = 0: the plain return)."""
    bonus = np.asarray(bonus, np.float64)
    return discounted_returns_to_go(np.asarray(rewards, np.float64) + bonus, gamma) - bonus


def tail_steps(gamma: float, tail_weight: float = 1e-3) -> int:
    """H, the fewest steps with gamma^H <= tail_weight: an episode run H steps past a pair misses at
    most tail_weight of the pair's discounted weight beyond them."""
    return 0 if gamma <= 0 else int(np.ceil(np.log(tail_weight) / np.log(gamma)))


def mc_error_stats(q: np.ndarray, returns: np.ndarray, delta: np.ndarray | None) -> dict:
    """q, delta: [n_critics, N]; returns: [N], the discounted returns-to-go at the same (s, a)."""
    if returns.size == 0:
        return {}
    err = np.abs(q - returns[None])
    out = {m.MC_RETURN_TO_GO_MEAN: float(returns.mean()), m.MC_Q_ABS_ERROR: float(err.mean())}
    if delta is not None:
        rho = np.array([spearman(dl, e) for dl, e in zip(delta, err)])
        out.update({m.MC_DELTA_MEAN: float(delta.mean()), m.MC_DELTA_COVERS_FRAC: float((delta >= err).mean()),
                    m.MC_DELTA_SPEARMAN: float(rho[np.isfinite(rho)].mean()) if np.isfinite(rho).any()
                    else float("nan")})
    return out
