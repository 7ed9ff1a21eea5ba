# Tabular: d^{pi_k}, the visitation of the current Boltzmann policy (exact: over all (s, a);
# sampled: batch weights d^pi(s, a) / mu(s, a)).
defaults:
  - onpolicy_schema
  - _self_
