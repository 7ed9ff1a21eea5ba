# @package _global_
# MetaWorld v3 MT50 (paper Fig. 17): all fifty tasks, one env each (39 + 50 = 89
# observation values). Building the benchmark samples 50 goals per task (~30 s here); it is
# done once per run and kept in the run directory for resume.
defaults:
  - env_schema@env
  - /protocol/metaworld_mt
  - _self_
env:
  name: mt50
  suite: metaworld_mt
  id: MT50
  num_envs: 50
algo:
  batch_size: 6400
trainer:
  updates_per_step: 0.02
  warmup_steps: 50000
  total_steps: 10000000
  eval_every: 250000
  checkpoint_every: 250000
  log_every: 50000
