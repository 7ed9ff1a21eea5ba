# CSV plus Weights & Biases. Offline by default (no account needed); the run id is kept
# in run.json so a resumed run continues the same wandb run. logger.wandb_mode=online to sync.
defaults:
  - logger_schema
  - _self_
name: wandb
wandb: true
