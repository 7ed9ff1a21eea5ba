# Gymnasium Pendulum-v1: 200-step episodes, the small continuous task of the tests.
defaults:
  - env_schema
  - _self_
name: pendulum
suite: classic
id: Pendulum-v1
