# @package _global_
# Paper Fig. 15: SAC, PER and DisCor on HalfCheetah, Walker2d and Ant (v5), clean rewards;
# 4 seeds drawn from [10, 10000], SAC's MuJoCo protocol ([256, 256], batch 256, 10k random
# warm-up steps), 1M env steps. (AFM, the paper's fourth method here, is a later issue.)
# Runs: 3 x 3 x 4 = 36. Cost: ~1-2 GPU-hours per run, ~50 GPU-hours in all; this 2-core
# CPU does ~75 SAC updates/s (benchmarks/sac_throughput.py): ~4 h per run (DisCor ~1.3x),
# ~7 days for the sweep.
# GPU-hours are estimates from typical GPU update rates (no GPU was measured here); CPU
# figures are measured on this 2-core machine.
defaults:
  - override /env: halfcheetah
  - override /algo: sac

experiment: gym
env:
  reward_noise_std: 0.0
trainer:
  total_steps: 1000000
  warmup_steps: 10000
  eval_every: 10000
  eval_episodes: 10
  checkpoint_every: 50000
  log_every: 5000
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      env: halfcheetah,walker2d,ant
      algo: sac,per_sac,discor_sac
      seed: 402,4688,7215,5148
