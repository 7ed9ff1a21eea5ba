# @package _global_
# MetaWorld v3 MT10 (paper Fig. 7/16): ten tasks, one env each, stepped together; the
# task one-hot is appended (39 + 10 = 49 observation values). Evaluation runs every task
# and logs return and success per task plus their mean (task "mean" in eval.csv).
defaults:
  - env_schema@env
  - /protocol/metaworld_mt
  - _self_
env:
  name: mt10
  suite: metaworld_mt
  id: MT10
  num_envs: 10
algo:
  batch_size: 1280
trainer:
  updates_per_step: 0.1
  warmup_steps: 10000
