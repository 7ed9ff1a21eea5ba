# @package _global_
# DQN on CartPole-v1, applied by env=cartpole: rl-baselines3-zoo's tuned entry for the env
# (hyperparams/dqn.yml, CartPole-v1: 5e4 steps, Adam 2.3e-3, batch 64, buffer 1e5, 1000
# random steps, gamma 0.99, 128 gradient steps per 256 env steps, epsilon 1 -> 0.04 by step
# 8000 (16% of the steps), a [256, 256] MLP), run on SB3's DQN (Adam at torch's eps 1e-8, Huber
# loss, no double Q). Our trainer spaces the updates out (one per 2 env steps); SB3 bursts
# them, so its target copy every 10 env steps refreshes the target once per burst of 128
# updates: target_update_period 128. Not carried over: SB3's gradient-norm clip at 10; its
# epsilon slope (SB3 decays from step 0, so it is 0.88 at step 1000; ours stays 1 through the
# warm-up, then decays to the same end point); its greedy evaluation (ours: algo.eval_eps 0.001).
# Atari keeps algo=dqn's own defaults, Dopamine's (protocol/atari).
algo:
  optimizer: adam
  lr: 2.3e-3
  adam_eps: 1e-8
  batch_size: 64
  replay_size: 100000
  hidden_sizes: [256, 256]
  target_update_period: 128
  eps_end: 0.04
  eps_decay_steps: 7000   # after the 1000 warm-up steps: epsilon reaches 0.04 at step 8000
trainer:
  total_steps: 50000
  warmup_steps: 1000
  updates_per_step: 0.5
  eval_every: 5000
