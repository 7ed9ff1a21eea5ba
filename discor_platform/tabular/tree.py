"""The tree MDP of the paper's Theorem 2.1 / Figure 1: a full binary tree of depth H, two
actions (left, right child), one rewarding leaf (the all-right path) that pays 1 and moves
to an absorbing state; every other leaf moves there with 0. Features alias states: a node
sees its depth (one-hot) and a low-dimensional random code, so a function approximator
cannot fit every node independently and the training distribution decides which errors
it keeps - the setting in which on-policy data lacks corrective feedback."""
from __future__ import annotations

import numpy as np

from discor_platform.tabular.mdp import TabularMDP, from_next_state


def tree(depth: int = 5, code_dim: int = 2) -> TabularMDP:
    n_nodes = 2 ** (depth + 1) - 1          # breadth-first: children of i are 2i+1, 2i+2
    absorb = n_nodes
    S = n_nodes + 1
    node = np.arange(n_nodes)
    first_leaf = 2 ** depth - 1
    nxt = np.empty((S, 2), int)
    nxt[:n_nodes, 0] = np.where(node < first_leaf, 2 * node + 1, absorb)
    nxt[:n_nodes, 1] = np.where(node < first_leaf, 2 * node + 2, absorb)
    nxt[absorb] = absorb
    R = np.zeros((S, 2))
    R[n_nodes - 1, :] = 1.0                 # the last leaf is the end of the all-right path
    node_depth = np.floor(np.log2(np.arange(S) + 1)).astype(int)
    node_depth[absorb] = depth + 1
    onehot = np.eye(depth + 2, dtype=np.float32)[node_depth]
    code = np.random.RandomState(0).random_sample((S, code_dim)).astype(np.float32) * 2 - 1
    rho0 = np.zeros(S)
    rho0[0] = 1.0
    return from_next_state(f"tree{depth}", nxt, R, np.concatenate([onehot, code], 1), rho0, horizon=depth + 2)
