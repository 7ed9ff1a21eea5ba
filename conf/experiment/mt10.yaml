# @package _global_
# Paper Fig. 7 / 16: multi-task SAC, PER and DisCor on MT10 (MT-SAC protocol: the env's
# conf/protocol/metaworld_mt.yaml), 4 seeds drawn from [10, 10000], 1M env steps summed over
# the ten tasks (100k per task; raise trainer.total_steps for longer curves). The results
# stage counts tasks with non-trivial return (the paper: 7/10 for DisCor vs 3/10 for SAC).
# Runs: 3 x 4 = 12. Cost: 100k updates of batch 1280 with [160] x 8 networks per run, and 1M env
# steps; benchmarks/suites_throughput.py measures MT10 DisCor-SAC (its figure is not yet in
# benchmarks/README.md).
# GPU-hours: not measured (no GPU has been lent to this project; benchmarks/gpu_accept.py is
# the script to run when one is); CPU rates only where benchmarks/README.md has them.
defaults:
  - override /env: mt10
  - override /algo: sac

experiment: mt10
trainer:
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      algo: sac,per_sac,discor_sac
      seed: 402,4688,7215,5148
