# @package _global_
# Paper Table 1: DisCor (1-step) (experiment=atari_nstep sweeps the three variants).
defaults:
  - override /algo: discor_dqn
algo:
  n_step: 1
