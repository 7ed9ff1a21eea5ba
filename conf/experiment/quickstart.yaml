# @package _global_
# The README's first command: SAC trained with uniform replay, PER and DisCor on Pendulum,
# 3 seeds each (9 runs of 6000 env steps, 14 minutes on 2 AMD EPYC cores), then the report:
# results/sweeps/<time>/report/index.html. Pick single runs with e.g. algo=sac seed=0.
defaults:
  - override /env: pendulum
  - override /algo: sac

experiment: quickstart
trainer:
  total_steps: 6000
  warmup_steps: 1000
  eval_every: 1000
  eval_episodes: 5
  checkpoint_every: 2000
  log_every: 500
algo:
  hidden_sizes: [128, 128]

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      algo: sac,per_sac,discor_sac
      seed: 0,1,2
