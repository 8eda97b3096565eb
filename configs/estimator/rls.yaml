# UD-RLS (Bierman), method §4: P0 = 1e4 I, no forgetting, dead zone 1e-3, started from
# b_0j = 1 and 1e-3 (A10; estimator.start=identified: the §8 identification's fit, A19).
defaults:
  - rls_schema
  - _self_
