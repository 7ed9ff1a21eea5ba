# Soft Actor-Critic (Haarnoja et al. 2018) with twin critics and automatic entropy tuning.
# Defaults: the SAC values of the DisCor paper (App. H): Adam 3e-4, gamma 0.99, Polyak rate (their tau) 0.005.
defaults:
  - sac_schema
  - weighting: uniform
  - _self_

batch_size: 256
hidden_sizes: [256, 256]
