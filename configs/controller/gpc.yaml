# Clarke's adaptive GPC with the same tuning as NLGPC (SPEC §8); lam weights delta-u.
defaults:
  - gpc_schema
  - _self_
