# Gymnasium MuJoCo Walker2d-v5 (1000-step episodes). env.reward_noise_std=1 gives the
# paper's noisy-reward variant (Fig. 15).
defaults:
  - env_schema
  - _self_
name: walker2d
suite: mujoco
id: Walker2d-v5
