# @package _global_
# Paper Table 1: 3-step DisCor (experiment=atari_nstep sweeps the three variants).
defaults:
  - override /algo: discor_dqn
algo:
  n_step: 3
