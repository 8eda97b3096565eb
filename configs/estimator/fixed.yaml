# No estimation: the controller uses the plant's true parameters (needs matching structures).
defaults:
  - fixed_schema
  - _self_
