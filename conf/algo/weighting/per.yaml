# Prioritized experience replay (Schaul et al. 2015), proportional: alpha 0.6,
# beta 0.4 -> 1 over the run, new transitions at the running max priority.
defaults:
  - per_schema
  - _self_
