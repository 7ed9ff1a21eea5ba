defaults:
  - trainer_schema
  - _self_
