# MetaWorld stick-push-v3, one of the paper's six hard tasks (Fig. 6/14).
defaults:
  - mt1
  - _self_
name: stick_push
task: stick-push-v3
