# @package _global_
# Tabular (Fu et al. 2019 / DisCor Sec. 2, 4): 16x16 grid, 5% action noise, dense distance reward, random U[-1,1] 16-dim features (S=256, A=5, T=50).
defaults:
  - tabular_env_schema@env
  - /protocol/tabular
  - _self_
env:
  name: grid16randomobs
  id: grid16randomobs
