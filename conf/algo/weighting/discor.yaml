# DisCor (Kumar, Gupta, Levine 2020, Alg. 3): one error model per critic, the critic's
# architecture plus one hidden layer; tau_0 = 10, EMA rate 0.005; error-model Adam at the Q lr.
defaults:
  - discor_schema
  - _self_
