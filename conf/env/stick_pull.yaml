# MetaWorld stick-pull-v3, one of the paper's six hard tasks (Fig. 6/14).
defaults:
  - mt1
  - _self_
name: stick_pull
task: stick-pull-v3
