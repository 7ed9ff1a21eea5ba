# @package _global_
# Paper Fig. 8: DQN vs DisCor-DQN on Pong, Breakout and Asterix with sticky actions, the
# Dopamine protocol (conf/protocol/atari.yaml), 3 seeds drawn from [10, 10000], 15M agent
# steps = 60M frames each. Runs: 3 x 2 x 3 = 18. Cost: 3.75M updates per run at ~300-500/s
# on a GPU: ~3-5 GPU-hours per run (DisCor ~1.5x), ~100 GPU-hours in all; this 2-core CPU
# does 9.5 DisCor-DQN updates/s (benchmarks/suites_throughput.py; DQN ~39/s): ~4.5 days per
# DisCor run, so CPU is for +debug=smoke only. Replay: 1M transitions,
# ~7.1 GB of memory per run (frames stored once).
# GPU-hours are estimates from typical GPU update rates (no GPU was measured here); CPU
# figures are measured on this 2-core machine.
defaults:
  - override /env: pong
  - override /algo: dqn

experiment: atari
trainer:
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      env: pong,breakout,asterix
      algo: dqn,discor_dqn
      seed: 402,4688,7215
