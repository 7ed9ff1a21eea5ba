# One MetaWorld v3 task (MT1: the task's 50 goal variations, one drawn per episode).
# env.task=<name>-v3 picks the task. v3 episodes are 500 steps (the paper's v1: 150);
# env.max_episode_steps changes it.
defaults:
  - env_schema
  - _self_
name: mt1
suite: metaworld
id: Meta-World/MT1
task: reach-v3
