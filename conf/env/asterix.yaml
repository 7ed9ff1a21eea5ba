# @package _global_
# Atari asterix with the paper's DQN protocol (Fig. 8); the same as env=atari env.game=asterix.
defaults:
  - atari_env_schema@env
  - /protocol/atari
  - _self_
env:
  name: asterix
  game: asterix
