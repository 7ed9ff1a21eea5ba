# @package _global_
# algo=per_dqn on env=cartpole: the same zoo settings as algo=dqn (its weighting aside).
defaults:
  - cartpole_dqn
