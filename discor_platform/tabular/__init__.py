"""The tabular suite of the paper's analysis (Fu et al. 2019's MDPs plus the tree MDP of
Theorem 2.1): exact models, exact operators and the named registry."""
from __future__ import annotations

from functools import lru_cache

from discor_platform.tabular.mdp import TabularMDP

GRID_NAMES = ("grid16randomobs", "grid16onehot", "grid16smoothobs", "grid16smoothsparse", "grid16randomsparse")
MDP_NAMES = GRID_NAMES + ("cliffwalk", "sparsegraph", "mountaincar", "tree")


@lru_cache(maxsize=16)
def build_mdp(name: str, depth: int = 5) -> TabularMDP:
    """Built once per process (and cached: Q* is cached on the object too)."""
    if name in GRID_NAMES:
        from discor_platform.tabular.grids import make_grid

        return make_grid(name)
    if name == "tree":
        from discor_platform.tabular.tree import tree

        return tree(depth)
    from discor_platform.tabular import classic

    if name in ("cliffwalk", "sparsegraph", "mountaincar"):
        return getattr(classic, name)()
    raise KeyError(name)
