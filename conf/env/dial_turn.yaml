# MetaWorld dial-turn-v3, one of the paper's six hard tasks (Fig. 6/14).
defaults:
  - mt1
  - _self_
name: dial_turn
task: dial-turn-v3
