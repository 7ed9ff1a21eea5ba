# eval.csv and train.csv in the run directory.
defaults:
  - logger_schema
  - _self_
name: csv
