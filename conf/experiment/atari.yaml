# @package _global_
# Paper Fig. 8: DQN vs DisCor-DQN on Pong, Breakout and Asterix with sticky actions, the
# Dopamine protocol (conf/protocol/atari.yaml), 3 seeds drawn from [10, 10000], 15M agent
# steps = 60M frames each. Runs: 3 x 2 x 3 = 18. Cost per run: 15M agent steps (an emulator step
# and an acting forward pass each) and 3.75M updates; benchmarks/suites_throughput.py measures
# Pong DisCor-DQN (its figure is not yet in benchmarks/README.md), so CPU is for +debug=smoke.
# Replay: 1M transitions, ~7.1 GB of memory per run (frames stored once).
# GPU-hours: not measured (no GPU has been lent to this project; benchmarks/gpu_accept.py is
# the script to run when one is); CPU rates only where benchmarks/README.md has them.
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
