# Clarke's adaptive GPC with the same tuning as NLGPC (method §8); lam weights delta-u.
defaults:
  - gpc_schema
  - _self_
