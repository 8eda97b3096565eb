# No estimation: the controller uses the plant's true parameters (needs matching structures).
defaults:
  - estimator_schema
  - _self_
kind: fixed
