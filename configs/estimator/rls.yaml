# UD-RLS (Bierman), SPEC §4: P0 = 1e4 I, no forgetting, dead zone 1e-3.
defaults:
  - estimator_schema
  - _self_
kind: rls
