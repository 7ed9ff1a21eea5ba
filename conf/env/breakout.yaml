# @package _global_
# Atari breakout with the paper's DQN protocol (Fig. 8); the same as env=atari env.game=breakout.
defaults:
  - atari_env_schema@env
  - /protocol/atari
  - _self_
env:
  name: breakout
  game: breakout
