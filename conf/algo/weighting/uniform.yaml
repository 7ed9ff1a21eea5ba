# Standard replay: uniform over the buffer, every sample weighted 1/B.
defaults:
  - uniform_schema
  - _self_
