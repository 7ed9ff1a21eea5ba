# MetaWorld hammer-v3, one of the paper's six hard tasks (Fig. 6/14).
defaults:
  - mt1
  - _self_
name: hammer
task: hammer-v3
