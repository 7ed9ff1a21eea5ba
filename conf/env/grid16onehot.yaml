# @package _global_
# Tabular (Fu et al. 2019 / DisCor Sec. 2, 4): 16x16 grid, dense reward, one-hot x || one-hot y features (32-dim; not a 256-dim one-hot).
defaults:
  - tabular_env_schema@env
  - /protocol/tabular
  - _self_
env:
  name: grid16onehot
  id: grid16onehot
