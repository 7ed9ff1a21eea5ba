# DQN trained on the discor distribution (same as algo=dqn algo/weighting=discor).
defaults:
  - dqn
  - override weighting: discor
  - _self_
