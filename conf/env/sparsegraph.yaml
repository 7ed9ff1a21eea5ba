# @package _global_
# Tabular (Fu et al. 2019 / DisCor Sec. 2, 4): a random deterministic 500-state graph, one rewarding state 9 steps away (S=501, A=3, T=10).
defaults:
  - tabular_env_schema@env
  - /protocol/tabular
  - _self_
env:
  name: sparsegraph
  id: sparsegraph
