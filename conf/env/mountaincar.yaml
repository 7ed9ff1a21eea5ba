# @package _global_
# Tabular (Fu et al. 2019 / DisCor Sec. 2, 4): MountainCar discretised 56x32, (pos, vel) features (S=1793, A=3, T=100).
defaults:
  - tabular_env_schema@env
  - /protocol/tabular
  - _self_
env:
  name: mountaincar
  id: mountaincar
