# @package _global_
# Atari pong with the paper's DQN protocol (Fig. 8); the same as env=atari env.game=pong.
defaults:
  - atari_env_schema@env
  - /protocol/atari
  - _self_
env:
  name: pong
  game: pong
