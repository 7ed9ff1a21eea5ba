# @package _global_
# experiment=smoke under the online trainer (trainer=default): batches of 32.
# Exact FQI (trainer=exact) has no batch, and no file here.
algo:
  batch_size: 32
