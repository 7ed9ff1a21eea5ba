seed: 0
seeds: 0
device: cpu
replay_device: auto
precision: fp32
compile: false
threads: 1
deterministic: true
experiment: tabular_tree
algo:
  name: fqi
  gamma: 0.95
  hidden_sizes:
  - 256
  - 256
  weighting:
    name: discor
    tau_init: 10.0
    tau_rate: 0.005
    fixed_tau: false
    use_online_error_model: false
    uniform_warmup_updates: 0
    output: linear
    lr: null
    nstep_discount: power
    exact_base: uniform
    tau_rule: mean_exponent
  network: mlp
  lr: 0.005
  optimizer: adam
  huber: false
  alpha: 0.01
  max_project_steps: 300
  min_project_steps: 10
  atol: 1.0e-08
  rtol: 1.0e-05
  legacy_rtol_latch: true
  weight_refresh_every: 5
env:
  name: tree
  suite: tabular
  id: tree
  task: null
  action_type: discrete
  num_envs: 1
  max_episode_steps: null
  reward_noise_std: 0.0
  legacy_rollouts: true
  depth: 8
  mc_eval_episodes: 0
trainer:
  source: exact
  total_steps: 300
  warmup_steps: 0
  updates_per_step: 1.0
  eval_every: 1
  eval_episodes: 1
  checkpoint_every: 50
  keep_checkpoints: 2
  log_every: 1
  mc_value_error: true
  progress_bar: false
logger:
  name: csv
  wandb: false
  wandb_project: discor_platform
  wandb_entity: null
  wandb_mode: offline
