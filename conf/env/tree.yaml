# @package _global_
# Tabular (Fu et al. 2019 / DisCor Sec. 2, 4): the tree MDP of Theorem 2.1 / Fig. 1: depth env.depth, two actions, one rewarding leaf, aliased features.
defaults:
  - tabular_env_schema@env
  - /protocol/tabular
  - _self_
env:
  name: tree
  id: tree
  depth: 5
