# @package _global_
# Paper Fig. 17: multi-task SAC, PER and DisCor on MT50 (MT-SAC protocol), 4 seeds drawn
# from [10, 10000], 10M env steps summed over the fifty tasks (the paper: SAC plateaus at
# 4M-7M, DisCor keeps improving). Runs: 3 x 4 = 12. Cost: 200k updates of batch 6400 per run:
# ~10 GPU-hours per run, ~120 GPU-hours in all; on a 2-core CPU (batch 5x MT10's: ~1 update/s)
# ~2-3 days per run, so only +debug=smoke there.
# GPU-hours are estimates from typical GPU update rates (no GPU was measured here); CPU
# figures are measured on this 2-core machine.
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
