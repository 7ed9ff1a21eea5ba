# SAC trained on the per distribution (same as algo=sac algo/weighting=per).
defaults:
  - sac
  - override weighting: per
  - _self_
