# @package _global_
# Any Atari 2600 game: env=atari env.game=<ALE rom id> (e.g. space_invaders). Sticky
# actions 0.25, frame-skip 4, 84x84 grey, 4-frame stacks, minimal action set, life loss not
# terminal, rewards clipped for training only (discor_platform/envs/atari.py).
defaults:
  - atari_env_schema@env
  - /protocol/atari
  - _self_
env:
  name: atari
