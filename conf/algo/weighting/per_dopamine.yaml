# PER as Dopamine configures it: alpha 0.5, fixed beta 0.5.
defaults:
  - per_schema
  - _self_
alpha: 0.5
beta0: 0.5
anneal_beta: false
