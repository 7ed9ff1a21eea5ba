# @package _global_
# `+debug=smoke`: the same sweep (every algorithm x task x seed of the preset) for a handful
# of steps with tiny networks and buffers, so each preset is exercised end to end in
# minutes on a CPU. Results mean nothing. Multi-task envs step all T envs per trainer step
# (MT50: 50 env steps each), so their budgets below are in summed env steps too.
trainer:
  total_steps: 400
  warmup_steps: 100
  eval_every: 200
  eval_episodes: 1
  checkpoint_every: 200
  log_every: 100
  progress_bar: false
algo:
  hidden_sizes: [32, 32]
env:
  max_episode_steps: 50
threads: 1
