"""A finite MDP with its exact model, and the exact operators the tabular suite needs.

P is a sparse (S*A, S) matrix (row s*A + a holds P(.|s, a)): every MDP here except the
noisy grids is deterministic, and the grids have at most 5 next states, so every operator
below is a sparse mat-vec, never a Python loop over states (Fu et al. 2019, tabular.md).
Reward is a function of (s, a) only. There are no terminal states: episodes last exactly
``horizon`` steps and absorbing states model the end of a task.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import numpy as np
import scipy.sparse as sp
from scipy.special import logsumexp, softmax


@dataclass(eq=False)
class TabularMDP:
    name: str
    P: sp.csr_matrix                 # (S*A, S), the dynamics of Q*, targets and d^pi
    R: np.ndarray                    # (S, A) float64
    features: np.ndarray             # (S, d) float32: what a network sees
    rho0: np.ndarray                 # (S,) start distribution
    horizon: int                     # T: every episode lasts exactly T steps
    # Dynamics of rollouts when they differ from P (the grids' legacy quirk: the original
    # code steps with the noise-free P0); None: the same as P.
    P_rollout: Optional[sp.csr_matrix] = None
    _cache: Dict[Tuple, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def n_states(self) -> int:
        return self.R.shape[0]

    @property
    def n_actions(self) -> int:
        return self.R.shape[1]

    def dynamics(self, legacy_rollouts: bool) -> sp.csr_matrix:
        """The P that rollouts and returns use."""
        return self.P_rollout if (legacy_rollouts and self.P_rollout is not None) else self.P

    def dense_P(self) -> np.ndarray:
        return self.P.toarray().reshape(self.n_states, self.n_actions, self.n_states)

    def q_star(self, gamma: float, alpha: float) -> np.ndarray:
        """Soft Q* with entropy weight alpha, cached: the reference of every value error."""
        key = ("q_star", float(gamma), float(alpha))
        if key not in self._cache:
            self._cache[key] = soft_q_iteration(self, gamma, alpha)
        return self._cache[key]


def from_dense(name, P: np.ndarray, R, features, rho0, horizon, P_rollout: Optional[np.ndarray] = None) -> TabularMDP:
    S, A, _ = P.shape

    def to_csr(m):
        return sp.csr_matrix(m.reshape(S * A, S))

    return TabularMDP(name, to_csr(P), np.asarray(R, np.float64), np.asarray(features, np.float32),
                      np.asarray(rho0, np.float64), int(horizon), None if P_rollout is None else to_csr(P_rollout))


def from_next_state(name, next_state: np.ndarray, R, features, rho0, horizon) -> TabularMDP:
    """A deterministic MDP from its (S, A) table of next states."""
    S, A = next_state.shape
    P = sp.csr_matrix((np.ones(S * A), (np.arange(S * A), next_state.ravel())), shape=(S * A, S))
    return TabularMDP(name, P, np.asarray(R, np.float64), np.asarray(features, np.float32),
                      np.asarray(rho0, np.float64), int(horizon))


# ---- operators ------------------------------------------------------------------------
def soft_value(Q: np.ndarray, alpha: float) -> np.ndarray:
    """V(s) = alpha logsumexp(Q(s, .) / alpha); the hard max for alpha = 0."""
    if alpha == 0:
        return Q.max(1)
    return alpha * logsumexp(Q / alpha, axis=1)


def boltzmann(Q: np.ndarray, alpha: float) -> np.ndarray:
    """pi(a|s) = exp((Q(s,a) - V(s)) / alpha); greedy with ties sharing the mass for alpha = 0."""
    if alpha == 0:
        best = Q == Q.max(1, keepdims=True)
        return best / best.sum(1, keepdims=True)
    return softmax(Q / alpha, axis=1)


def expect_next(mdp: TabularMDP, v: np.ndarray, P: Optional[sp.csr_matrix] = None) -> np.ndarray:
    """[P v](s, a) = sum_s' P(s'|s, a) v(s')."""
    P = mdp.P if P is None else P
    return (P @ v).reshape(mdp.n_states, mdp.n_actions)


def backup(mdp: TabularMDP, Q: np.ndarray, gamma: float, alpha: float) -> np.ndarray:
    """The soft Bellman operator (T Q)(s, a) = R(s, a) + gamma sum_s' P(s'|s, a) V_alpha(Q)(s')."""
    return mdp.R + gamma * expect_next(mdp, soft_value(Q, alpha))


def p_pi(mdp: TabularMDP, pi: np.ndarray, X: np.ndarray) -> np.ndarray:
    """[P^pi X](s, a) = sum_s' P(s'|s, a) sum_a' pi(a'|s') X(s', a')."""
    return expect_next(mdp, (pi * X).sum(1))


def soft_q_iteration(mdp: TabularMDP, gamma: float, alpha: float, atol: float = 1e-8,
                     max_iters: Optional[int] = None) -> np.ndarray:
    """Q* by soft value iteration from Q = 0 (Fu et al.: max(2S, 1000) iterations, atol 1e-8)."""
    Q = np.zeros((mdp.n_states, mdp.n_actions))
    for _ in range(max_iters or max(2 * mdp.n_states, 1000)):
        new = backup(mdp, Q, gamma, alpha)
        done = np.abs(new - Q).max() < atol
        Q = new
        if done:
            break
    return Q


def state_marginals(mdp: TabularMDP, pi: np.ndarray, P: Optional[sp.csr_matrix] = None) -> np.ndarray:
    """Pr(s_t = s) for t = 0..T-1 under pi from rho0: (T, S)."""
    P = mdp.P if P is None else P
    key = ("P^T", "rollout" if P is mdp.P_rollout else "model")
    if key not in mdp._cache:  # built once: every evaluation and on-policy weighting needs it
        mdp._cache[key] = P.T.tocsr()
    PT = mdp._cache[key]
    d = np.empty((mdp.horizon, mdp.n_states))
    d[0] = mdp.rho0
    for t in range(1, mdp.horizon):  # a loop over time steps only, each a sparse mat-vec
        d[t] = PT @ (d[t - 1][:, None] * pi).ravel()
    return d


def visitation(mdp: TabularMDP, pi: np.ndarray) -> np.ndarray:
    """d^pi(s, a) = (1/T) sum_{t<T} Pr(s_t = s) pi(a|s), undiscounted, with the model's P
    (Fu et al.'s ``compute_visitation``: the discount is ignored there too)."""
    return state_marginals(mdp, pi).mean(0)[:, None] * pi


def expected_return(mdp: TabularMDP, pi: np.ndarray, legacy_rollouts: bool = True) -> float:
    """The exact expected undiscounted T-step return of pi from rho0, with the rollout dynamics."""
    d = state_marginals(mdp, pi, mdp.dynamics(legacy_rollouts))
    return float((d.sum(0)[:, None] * pi * mdp.R).sum())


def reachable(mdp: TabularMDP, start: Optional[np.ndarray] = None) -> np.ndarray:
    """Boolean mask of states reachable from the support of rho0 under any actions."""
    A = mdp.n_actions
    adj = mdp.P.tocoo()
    graph = sp.csr_matrix((np.ones_like(adj.data), (adj.row // A, adj.col)), shape=(mdp.n_states, mdp.n_states))
    seen = (mdp.rho0 > 0) if start is None else start.copy()
    frontier = seen.copy()
    while frontier.any():
        nxt = (graph.T @ frontier.astype(float)) > 0
        frontier = nxt & ~seen
        seen |= nxt
    return seen
