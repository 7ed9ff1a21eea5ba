# @package _global_
# Tabular (Fu et al. 2019 / DisCor Sec. 2, 4): 16x16 grid, dense reward, smooth 16-dim features (neighbouring cells alike).
defaults:
  - tabular_env_schema@env
  - /protocol/tabular
  - _self_
env:
  name: grid16smoothobs
  id: grid16smoothobs
