# @package _global_
# Paper Fig. 15: SAC, PER and DisCor on HalfCheetah, Walker2d and Ant (v5), training reward r + N(0, 1), evaluated on the clean reward;
# 4 seeds drawn from [10, 10000], SAC's MuJoCo protocol ([256, 256], batch 256, 10k random
# warm-up steps), 1M env steps. (AFM, the paper's fourth method here, is a later issue.)
# Runs: 3 x 3 x 4 = 36. Cost: 1M env steps and 1M updates per run; SAC runs 106-148 env steps/s
# end to end on HalfCheetah on 2 cores (benchmarks/README.md, sac_throughput.py: ~2-2.6 h per 1M
# steps), and a DisCor-SAC update costs 1.7-2.0x a SAC update (benchmarks/README.md, discor_cost.py).
# GPU-hours: not measured (no GPU has been lent to this project; benchmarks/gpu_accept.py is
# the script to run when one is); CPU rates only where benchmarks/README.md has them.
defaults:
  - override /env: halfcheetah
  - override /algo: sac

experiment: gym_noisy
env:
  reward_noise_std: 1.0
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
