# @package _global_
# Why exact-mode DisCor trails uniform (results/README.md rows 1, 2, 7): tabular_exact's
# protocol on the two sparse grids and cliffwalk at entropy 0.01, n=4. The preset runs
# uniform, DisCor (Algorithm 1, Delta_0 = 0) and the oracle; its variants are narrowed on the
# command line (launch/README.md): algo.weighting.delta_init=true_error (Delta_0 = |Q_0 - Q*|)
# and algo.weighting.fixed_tau=true algo.weighting.tau_init=0.1,1,10. About 30 s per run here.
defaults:
  - override /algo: fqi
  - override /trainer: exact
  - override /env: grid16randomsparse

experiment: tabular_discor_variants
threads: 1
algo:
  alpha: 0.01
trainer:
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      env: grid16randomsparse,grid16smoothsparse,cliffwalk
      algo/weighting: uniform,discor,discor_oracle
      seed: 0,1,2,3
