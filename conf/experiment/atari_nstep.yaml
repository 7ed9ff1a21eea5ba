# @package _global_
# Paper Table 1: 3-step DQN, DisCor and 3-step DisCor on Pong and Breakout at 60M frames
# (15M agent steps), 3 seeds drawn from [10, 10000] (paper: Pong 17 / 17 / 19, Breakout
# 37 / 175 / 47). The three variants are conf/variant/*.yaml. Runs: 2 x 3 x 3 = 18; cost per run
# as experiment=atari.
# GPU-hours: not measured (no GPU has been lent to this project; benchmarks/gpu_accept.py is
# the script to run when one is); CPU rates only where benchmarks/README.md has them.
defaults:
  - override /env: pong
  - override /algo: dqn

experiment: atari_nstep
trainer:
  progress_bar: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      env: pong,breakout
      +variant: dqn_3step,discor_dqn,discor_dqn_3step
      seed: 402,4688,7215
