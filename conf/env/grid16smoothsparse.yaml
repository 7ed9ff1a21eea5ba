# @package _global_
# Tabular (Fu et al. 2019 / DisCor Sec. 2, 4): 16x16 grid, sparse reward (1 per step at the goal), smooth 16-dim features.
defaults:
  - tabular_env_schema@env
  - /protocol/tabular
  - _self_
env:
  name: grid16smoothsparse
  id: grid16smoothsparse
