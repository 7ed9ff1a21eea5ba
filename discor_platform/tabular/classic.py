"""CliffWalk, SparseGraph and MountainCar of Fu et al. (2019), each behind the
AbsorbingStateWrapper(absorb_reward=10): any (s, a) with a non-zero base reward moves to
one extra zero-reward self-looping state and pays 10 (tabular.md section 3)."""
from __future__ import annotations

import numpy as np

from discor_platform.tabular.grids import random_obs
from discor_platform.tabular.mdp import TabularMDP, from_next_state

ABSORB_REWARD = 10.0


def absorbing(name, next_state, base_reward, features, start: int, horizon: int) -> TabularMDP:
    """Adds the absorbing state (index S); it shares the wrapped env's observations."""
    S, A = next_state.shape
    nxt = np.vstack([next_state, np.full((1, A), S)])
    R = np.zeros((S + 1, A))
    hit = base_reward != 0
    nxt[:S][hit] = S
    R[:S][hit] = np.where(base_reward[hit] > 0, ABSORB_REWARD, 0.0)
    rho0 = np.zeros(S + 1)
    rho0[start] = 1.0
    return from_next_state(name, nxt, R, features, rho0, horizon)


def cliffwalk(n: int = 25) -> TabularMDP:
    """A chain: action 1 moves right, action 0 falls back to state 0; leaving the last state
    to the right pays."""
    s = np.arange(n)
    nxt = np.stack([np.zeros(n, int), np.where(s < n - 1, s + 1, 0)], axis=1)
    r = np.zeros((n, 2))
    r[n - 1, 1] = 1.0
    return absorbing("cliffwalk", nxt, r, random_obs(n + 1, 16), start=0, horizon=50)


def sparsegraph(n: int = 500, n_actions: int = 3) -> TabularMDP:
    """RandomTabularEnv(500, 3, transitions_per_action=1, self_loop=True, seed=0): a random
    deterministic graph, action 0 a self-loop, one rewarding state."""
    rs = np.random.RandomState(0)
    reward_state = rs.randint(1, n)
    r = np.zeros((n, n_actions))
    r[reward_state, :] = 1.0
    scores = rs.rand(n, n_actions, n)
    scores[:, :, reward_state] *= 0.999
    nxt = scores.argmax(2)
    nxt[:, 0] = np.arange(n)
    return absorbing("sparsegraph", nxt, r, random_obs(n + 1, 4), start=0, horizon=10)


POS_BINS, VEL_BINS = 56, 32
POS_MIN, POS_MAX, VEL_MIN, VEL_MAX = -1.2, 0.55, -0.06, 0.06


def _mc_state(pos, vel):
    pi = np.floor((pos - POS_MIN) / ((POS_MAX - POS_MIN) / POS_BINS)).astype(int)
    vi = np.floor((vel - VEL_MIN) / ((VEL_MAX - VEL_MIN) / VEL_BINS)).astype(int)
    return pi + POS_BINS * vi


def mountaincar() -> TabularMDP:
    """MountainCar(posdisc=56, veldisc=32): each state is the lower-left corner of its cell;
    3 deterministic physics sub-steps per action, then floor re-discretisation."""
    S = POS_BINS * VEL_BINS
    s = np.arange(S)
    pos0 = POS_MIN + (s % POS_BINS) * ((POS_MAX - POS_MIN) / POS_BINS)
    vel0 = VEL_MIN + (s // POS_BINS) * ((VEL_MAX - VEL_MIN) / VEL_BINS)
    nxt = np.empty((S, 3), int)
    for a in range(3):  # vectorised over states
        p, v = pos0.copy(), vel0.copy()
        for _ in range(3):
            v = np.clip(v + (a - 1) * 0.001 - 0.0025 * np.cos(3 * p), VEL_MIN, VEL_MAX - 1e-8)
            p = np.clip(p + v, POS_MIN, POS_MAX - 1e-8)
            v = np.where((p == POS_MIN) & (v < 0), 0.0, v)
        nxt[:, a] = _mc_state(p, v)
    r = np.repeat((pos0 >= 0.5).astype(float)[:, None], 3, axis=1)
    features = np.vstack([np.stack([pos0, vel0], 1), [[POS_MIN, VEL_MAX]]]).astype(np.float32)
    start = int(_mc_state(np.array(-0.5), np.array(0.0)))
    return absorbing("mountaincar", nxt, r, features, start=start, horizon=100)
