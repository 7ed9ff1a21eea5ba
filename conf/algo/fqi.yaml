# Exact fitted Q-iteration (Fu et al. 2019, WeightedExactFQI) for the tabular MDPs: with
# trainer=exact (mode=exact chooses both). (256, 256) MLP on the features, Adam 5e-3 kept
# across iterations, <= 300 projection steps (min 10, atol 1e-8, rtol 1e-5), entropy weight
# 0.01, gamma 0.95.
# Choose the distribution with algo/weighting=onpolicy|replay|uniform|per|discor|discor_oracle.
defaults:
  - fqi_schema
  - weighting: uniform
  - _self_
