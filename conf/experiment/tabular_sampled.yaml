# @package _global_
# DisCor Sec. 4 / Fig. 5, 10 (sampled): soft Q-learning (DQN with soft targets, entropy
# weight 0.01 or 0.1, the Boltzmann behaviour policy) trained online on the 8 MDPs through
# the generic trainer, 32 new transitions and 200 Adam steps of batch 128 per FQI iteration,
# a target copy per iteration, 300 iterations (9600 env steps), x 6 distributions x 4 seeds
# = 384 runs. Distributions: onpolicy (d^pi / mu), uniform (the replay buffer), uniform_sa
# (1 / mu), per (prioritized replay), discor (the learned error model) and discor_oracle.
# Cost (2-core CPU, this machine): about 4 minutes per run (60k updates), ~13 hours for the
# sweep with both cores (hydra/launcher=local_parallel); no GPU needed.
defaults:
  - override /algo: dqn
  - override /env: grid16randomobs

experiment: tabular_sampled
threads: 1
algo:
  batch_size: 128
  target_update_period: 200
  # DisCor's next action from the target network's Boltzmann policy pi_k: Algorithm 1 (the
  # tabular/generic version) and the sampled oracle's Q_k are both the target network.
  error_next_action: target
trainer:
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      env: grid16randomobs,grid16onehot,grid16smoothobs,grid16smoothsparse,grid16randomsparse,cliffwalk,sparsegraph,mountaincar
      algo/weighting: onpolicy,uniform,uniform_sa,per,discor,discor_oracle
      algo.alpha: 0.01,0.1
      seed: 0,1,2,3
