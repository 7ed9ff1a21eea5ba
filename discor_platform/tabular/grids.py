"""Fu et al.'s 16x16 gridworlds (``random_grid_env(16, 16, wall_ratio=0.2, seed=0)``):
one shared layout, 5% action noise, dense or sparse reward, three observation functions.
Every random draw reproduces the original's seed-0 streams (tabular.md section 2)."""
from __future__ import annotations

import itertools
import random
from functools import lru_cache

import numpy as np

from discor_platform.tabular.mdp import TabularMDP, from_dense

SIZE, START, HORIZON, WALL_RATIO, NOISE = 16, (8, 8), 50, 0.2, 0.05
# 0 NOOP, 1 UP (y-1), 2 DOWN (y+1), 3 LEFT (x-1), 4 RIGHT (x+1)
MOVES = ((0, 0), (0, -1), (0, 1), (-1, 0), (1, 0))


def state_of(x: int, y: int) -> int:
    return x + SIZE * y


@lru_cache(maxsize=1)
def layout():
    """(walls, goal) as sets/tuples of (x, y); python ``random`` seeded with 0."""
    locations = list(itertools.product(range(SIZE), range(SIZE)))
    locations.remove(START)
    rnd = random.Random(0)
    walls = rnd.sample(locations, int(SIZE * SIZE * WALL_RATIO))
    for w in walls:
        locations.remove(w)
    candidates = rnd.sample(locations, int(0.25 * SIZE * SIZE))
    dist = [np.linalg.norm(np.subtract(c, START)) for c in candidates]
    return frozenset(walls), candidates[int(np.argmax(dist))]


@lru_cache(maxsize=1)
def dynamics():
    """(P0, P): the noise-free dynamics and P = 0.95 P0 + 0.01 sum_a' P0(.|s, a')."""
    walls, _ = layout()
    S, A = SIZE * SIZE, len(MOVES)
    P0 = np.zeros((S, A, S))
    for x, y in itertools.product(range(SIZE), range(SIZE)):
        s = state_of(x, y)
        for a, (dx, dy) in enumerate(MOVES):
            nx, ny = min(max(x + dx, 0), SIZE - 1), min(max(y + dy, 0), SIZE - 1)
            # Walls are never entered, and (unreachable) wall states self-loop.
            stay = (x, y) in walls or (nx, ny) in walls
            P0[s, a, s if stay else state_of(nx, ny)] = 1.0
    P = (1 - NOISE) * P0 + (NOISE / A) * P0.sum(1, keepdims=True)
    return P0, P


def rewards(dense: bool) -> np.ndarray:
    _, goal = layout()
    S, A = SIZE * SIZE, len(MOVES)
    xs, ys = np.arange(S) % SIZE, np.arange(S) // SIZE
    if dense:  # DistanceRewardGridEnv: 1 at the goal, falling by 1/L1(start, goal) per cell
        l1 = np.abs(xs - goal[0]) + np.abs(ys - goal[1])
        r = np.maximum(0.0, 1.0 - l1 / (abs(START[0] - goal[0]) + abs(START[1] - goal[1])))
    else:      # GridEnv: 1 for being in the goal, any action
        r = ((xs == goal[0]) & (ys == goal[1])).astype(float)
    return np.repeat(r[:, None], A, axis=1)


def random_obs(n_states: int, dim: int) -> np.ndarray:
    """RandomObsWrapper: U[-1, 1] features from a fresh numpy seed-0 stream."""
    return np.random.RandomState(0).random_sample((n_states, dim)).astype(np.float32) * 2 - 1


def onehot_obs() -> np.ndarray:
    """OneHotObsWrapper: one-hot x || one-hot y, 32-dim (not a 256-dim one-hot)."""
    s = np.arange(SIZE * SIZE)
    eye = np.eye(SIZE, dtype=np.float32)
    return np.concatenate([eye[s % SIZE], eye[s // SIZE]], axis=1)


def smooth_obs(P: np.ndarray, dim: int = 16, sweeps: int = 10) -> np.ndarray:
    """LocalObsWrapper: N(0, 1) features smoothed by 10 in-place (Gauss-Seidel) sweeps of
    the uniform policy's mean transition matrix. The row order matters: rows updated earlier
    in a sweep are already new, as in the original (a Jacobi step would differ)."""
    Tbar = P.sum(1) / P.shape[1]
    features = np.random.RandomState(0).randn(P.shape[0], dim).astype(np.float32)
    for _ in range(sweeps):
        for s in range(P.shape[0]):  # construction only, once per process
            features[s] = Tbar[s] @ features
    return features


GRIDS = {  # name: (observation, dense reward)
    "grid16randomobs": ("random", True),
    "grid16onehot": ("onehot", True),
    "grid16smoothobs": ("smooth", True),
    "grid16smoothsparse": ("smooth", False),
    "grid16randomsparse": ("random", False),
}


def make_grid(name: str) -> TabularMDP:
    obs_kind, dense = GRIDS[name]
    P0, P = dynamics()
    S = SIZE * SIZE
    features = {"random": lambda: random_obs(S, 16), "onehot": onehot_obs, "smooth": lambda: smooth_obs(P)}[obs_kind]()
    rho0 = np.zeros(S)
    rho0[state_of(*START)] = 1.0
    return from_dense(name, P, rewards(dense), features, rho0, HORIZON, P_rollout=P0)
