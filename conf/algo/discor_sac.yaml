# SAC trained on the discor distribution (same as algo=sac algo/weighting=discor).
defaults:
  - sac
  - override weighting: discor
  - _self_
