# DisCor (oracle), tabular: weights exp(-gamma [P^pi |Q_k - Q*|] / tau), tau the paper's moving average
# of the mean error (tau_0 = 10, rate 0.005 per update; one FQI iteration is one update in exact mode).
defaults:
  - discor_oracle_schema
  - _self_
