# Exact-mode FQI (algo=fqi): every (s, a) of a tabular MDP, one step = one FQI iteration,
# an exact evaluation after each (tabular.md section 5: 300 iterations).
defaults:
  - trainer_schema
  - _self_
source: exact
total_steps: 300
warmup_steps: 0
updates_per_step: 1.0
eval_every: 1
eval_episodes: 1
checkpoint_every: 50
log_every: 1
