# @package _global_
# The README's first command: a short SAC run on Pendulum (about two minutes on 2 CPU cores).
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
