# UD-RLS (Bierman), method §4: P0 = 1e4 I, no forgetting, dead zone 1e-3.
defaults:
  - rls_schema
  - _self_
