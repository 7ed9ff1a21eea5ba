# @package _global_
# A few hundred steps of anything: `experiment=smoke env=hammer` checks a suite end to end.
experiment: smoke
trainer:
  total_steps: 300
  warmup_steps: 100
  eval_every: 150
  eval_episodes: 1
  checkpoint_every: 150
  log_every: 100
algo:
  hidden_sizes: [32, 32]
