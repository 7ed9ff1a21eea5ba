# @package _global_
# Paper Table 1: 3-step DQN (experiment=atari_nstep sweeps the three variants).
defaults:
  - override /algo: dqn
algo:
  n_step: 3
