# Tabular exact mode: d^{pi_k}, the T-step visitation of the current Boltzmann policy.
defaults:
  - onpolicy_schema
  - _self_
