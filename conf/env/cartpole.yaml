# Gymnasium CartPole-v1: discrete actions (for DQN; SAC refuses it).
defaults:
  - env_schema
  - _self_
name: cartpole
suite: classic
id: CartPole-v1
action_type: discrete
