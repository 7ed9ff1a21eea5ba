# DQN trained on the per distribution (same as algo=dqn algo/weighting=per).
defaults:
  - dqn
  - override weighting: per
  - _self_
