# @package _global_
# The protocol of the tabular suite (tabular.md sections 6 and 9), applied by every tabular
# env: gamma 0.95, entropy weight 0.01 (the paper's Fig. 3; sweep 0.01 and 0.1), a (256, 256)
# network, Adam 5e-3, squared loss. Sampled mode (DQN through the online trainer): 32 new
# transitions per FQI iteration and 200 gradient steps per iteration (updates_per_step 6.25),
# 300 iterations, an exact evaluation every iteration; with DQN also set algo.batch_size=128
# and algo.target_update_period=200 (batch 128, one target copy per iteration;
# experiment=tabular_sampled does: exact FQI has no batch). trainer=exact replaces the
# trainer part for exact FQI.
algo:
  gamma: 0.95
  alpha: 0.01
  hidden_sizes: [256, 256]
  lr: 0.005
  optimizer: adam
  huber: false
trainer:
  total_steps: 9600
  warmup_steps: 0
  updates_per_step: 6.25
  eval_every: 32
  eval_episodes: 1
  checkpoint_every: 3200
  log_every: 320
