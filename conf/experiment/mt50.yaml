# @package _global_
# Paper Fig. 17: multi-task SAC, PER and DisCor on MT50 (MT-SAC protocol), 4 seeds drawn
# from [10, 10000], 10M env steps summed over the fifty tasks (the paper: SAC plateaus at
# 4M-7M, DisCor keeps improving). Runs: 3 x 4 = 12. Cost: 200k updates of batch 6400 and 10M env
# steps per run; five times MT10's batch per update (no rate measured: +debug=smoke on a CPU).
# GPU-hours: not measured (no GPU has been lent to this project; benchmarks/gpu_accept.py is
# the script to run when one is); CPU rates only where benchmarks/README.md has them.
defaults:
  - override /env: mt50
  - override /algo: sac

experiment: mt50
trainer:
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      algo: sac,per_sac,discor_sac
      seed: 402,4688,7215,5148
