# @package _global_
# DisCor Sec. 4 / Fig. 5, 9 (exact), with the protocol of tabular.md section 9: exact-mode
# FQI (every (s, a), exact backups) on the 8 MDPs x 6 distributions x entropy 0.01 and 0.1
# x 4 seeds = 384 runs of 300 iterations, (256, 256) MLP, Adam 5e-3.
# Cost (2-core CPU, this machine): 1 h 56 min for the 384 runs with both cores (commit
# 666f550); exact PER is most of it (its fit never stops early: the weights move every 5 steps).
# Add hydra/launcher=local_parallel to use both cores. No GPU needed.
# `+debug=smoke` is not needed here: `experiment=tabular_exact trainer.total_steps=3` is a
# smoke run of the whole sweep.
defaults:
  - override /algo: fqi
  - override /trainer: exact
  - override /env: grid16randomobs

experiment: tabular_exact
threads: 1
trainer:
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      env: grid16randomobs,grid16onehot,grid16smoothobs,grid16smoothsparse,grid16randomsparse,cliffwalk,sparsegraph,mountaincar
      algo/weighting: onpolicy,replay,uniform,per,discor,discor_oracle
      algo.alpha: 0.01,0.1
      seed: 0,1,2,3
