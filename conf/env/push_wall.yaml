# MetaWorld push-wall-v3, one of the paper's six hard tasks (Fig. 6/14).
defaults:
  - mt1
  - _self_
name: push_wall
task: push-wall-v3
