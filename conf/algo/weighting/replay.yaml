# Tabular exact mode: an infinite replay buffer, the mean of all past d^{pi_j}, j <= k.
defaults:
  - replay_schema
  - _self_
