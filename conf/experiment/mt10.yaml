# @package _global_
# Paper Fig. 7 / 16: multi-task SAC, PER and DisCor on MT10 (MT-SAC protocol: the env's
# conf/protocol/metaworld_mt.yaml), 4 seeds drawn from [10, 10000], 1M env steps summed over
# the ten tasks (100k per task; raise trainer.total_steps for longer curves). The results
# stage counts tasks with non-trivial return (the paper: 7/10 for DisCor vs 3/10 for SAC).
# Runs: 3 x 4 = 12. Cost: 100k updates of batch 1280 with [160] x 8 networks per run:
# ~1-2 GPU-hours per run, ~20 GPU-hours in all; this 2-core CPU does 5.6 DisCor-SAC
# updates/s (benchmarks/suites_throughput.py): ~5 h per run, ~2.5 days for the sweep.
# GPU-hours are estimates from typical GPU update rates (no GPU was measured here); CPU
# figures are measured on this 2-core machine.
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
