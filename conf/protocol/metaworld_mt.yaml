# @package _global_
# The MT-SAC protocol (Yu et al. 2019) that the paper follows for MT10 / MT50, applied by
# env=mt10 and env=mt50: one policy and twin critics of [160] x 8 (the paper's MT10 size;
# DisCor's error model adds one layer), a batch of 128 transitions per task balanced across
# the tasks' replay rings, one gradient step per step of all T envs (updates_per_step 1/T:
# trainer steps are summed over the T envs), 1000 random warm-up steps per task. The
# per-task entropy temperature is algo.per_task_alpha (on by default). MetaWorld v3
# episodes are 500 steps (the paper's v1: 150); env.max_episode_steps changes that.
algo:
  hidden_sizes: [160, 160, 160, 160, 160, 160, 160, 160]
  task_balanced: true
trainer:
  total_steps: 1000000
  eval_every: 50000
  eval_episodes: 5
  checkpoint_every: 50000
  log_every: 10000
