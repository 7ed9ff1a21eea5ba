# DisCor (oracle), tabular: weights exp(-gamma [P^pi |Q_k - Q*|] / tau), tau the mean exponent.
defaults:
  - discor_oracle_schema
  - _self_
