# NLGPC, Table 1 tuning: N1=2, N2=3, Nu=1, P=1, T=1, lambda=1e-4.
defaults:
  - nlgpc_schema
  - _self_
