# MetaWorld peg-insert-side-v3, one of the paper's six hard tasks (Fig. 6/14).
defaults:
  - mt1
  - _self_
name: peg_insert_side
task: peg-insert-side-v3
