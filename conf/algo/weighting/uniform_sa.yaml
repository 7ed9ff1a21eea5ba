# Tabular sampled mode: Unif(s, a), batch weights 1 / mu(s, a) of the buffer.
defaults:
  - uniform_sa_schema
  - _self_
