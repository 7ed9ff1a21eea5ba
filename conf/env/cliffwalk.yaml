# @package _global_
# Tabular (Fu et al. 2019 / DisCor Sec. 2, 4): a 25-state chain, a wrong step falls back to the start; 10 for the end (S=26, A=2, T=50).
defaults:
  - tabular_env_schema@env
  - /protocol/tabular
  - _self_
env:
  name: cliffwalk
  id: cliffwalk
