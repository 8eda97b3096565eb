# Adiabatic CSTR of Agarwal & Seborg (1987), eq. 75 / Table 2; physical constants in nlgpc.plants.cstr.
defaults:
  - cstr_schema
  - _self_
