# @package _global_
# +debug=smoke under the online trainer (trainer=default): a small replay and batch.
# Exact FQI (trainer=exact) has neither, and no file here.
algo:
  batch_size: 8
  replay_size: 2000
