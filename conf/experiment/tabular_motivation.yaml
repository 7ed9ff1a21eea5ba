# @package _global_
# DisCor Fig. 3 (Section 2): on grid16randomobs with entropy 0.01, exact FQI with on-policy
# and replay data stalls or oscillates in value error E_k while Unif(s, a) and a tabular
# representation (no function approximation) reduce it smoothly: on-policy, replay and
# Unif(s, a), each with the (256, 256) MLP and with the tabular control, x 4 seeds (24 runs).
defaults:
  - override /algo: fqi
  - override /trainer: exact
  - override /env: grid16randomobs

experiment: tabular_motivation
threads: 1
trainer:
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      algo/weighting: onpolicy,replay,uniform
      algo.network: mlp,tabular
      seed: 0,1,2,3
