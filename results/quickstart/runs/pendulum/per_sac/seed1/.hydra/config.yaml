seed: 1
seeds: 0
device: cpu
replay_device: auto
precision: fp32
compile: false
threads: 0
deterministic: true
experiment: quickstart
algo:
  name: sac
  gamma: 0.99
  hidden_sizes:
  - 128
  - 128
  weighting:
    name: per
    alpha: 0.6
    beta0: 0.4
    anneal_beta: true
    beta_anneal_steps: null
    eps: 1.0e-06
    critic_reduce: mean
  batch_size: 256
  replay_size: 1000000
  n_step: 1
  task_balanced: false
  frame_slack: 0.0625
  actor_lr: 0.0003
  critic_lr: 0.0003
  alpha_lr: 0.0003
  target_update_rate: 0.005
  init_alpha: 1.0
  learn_alpha: true
  target_entropy: null
  log_std_min: -20.0
  log_std_max: 2.0
  per_task_alpha: true
env:
  name: pendulum
  suite: classic
  id: Pendulum-v1
  task: null
  action_type: continuous
  num_envs: 1
  max_episode_steps: null
  reward_noise_std: 0.0
trainer:
  source: online
  total_steps: 6000
  warmup_steps: 1000
  updates_per_step: 1.0
  eval_every: 1000
  eval_episodes: 5
  checkpoint_every: 2000
  keep_checkpoints: 2
  log_every: 500
  mc_value_error: true
  progress_bar: true
logger:
  name: csv
  wandb: false
  wandb_project: discor_platform
  wandb_entity: null
  wandb_mode: offline
