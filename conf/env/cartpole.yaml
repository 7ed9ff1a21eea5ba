# Gymnasium CartPole-v1: discrete actions (for DQN; SAC refuses it), with the DQN settings of
# a tuned public zoo for DQN (conf/protocol/env_algo/cartpole_dqn.yaml, applied by config.yaml).
defaults:
  - env_schema
  - _self_
name: cartpole
suite: classic
id: CartPole-v1
action_type: discrete
