# @package _global_
# Paper Fig. 6 / 14: SAC, PER and DisCor on the six hard MetaWorld tasks (v3 names; the
# paper used v1 tasks with 150-step episodes, v3 has 500), 4 seeds drawn from [10, 10000]
# (numpy default_rng(2020)), Q and policy [256, 256, 256], batch 128, 1000 random warm-up
# steps, 1M env steps each.
# Runs: 6 tasks x 3 algorithms x 4 seeds = 72. Cost: one run is 1M env steps and 1M SAC updates;
# a DisCor-SAC update costs 1.7-2.0x a SAC update (benchmarks/README.md, discor_cost.py).
# This preset's networks ([256] x 3, batch 128) have no CPU rate in benchmarks/README.md yet.
# GPU-hours: not measured (no GPU has been lent to this project; benchmarks/gpu_accept.py is
# the script to run when one is); CPU rates only where benchmarks/README.md has them.
defaults:
  - override /env: hammer
  - override /algo: sac

experiment: metaworld_hard6
algo:
  hidden_sizes: [256, 256, 256]
  batch_size: 128
trainer:
  total_steps: 1000000
  warmup_steps: 1000
  eval_every: 25000
  eval_episodes: 10
  checkpoint_every: 50000
  log_every: 5000
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      env: stick_pull,push_wall,stick_push,dial_turn,hammer,peg_insert_side
      algo: sac,per_sac,discor_sac
      seed: 402,4688,7215,5148
