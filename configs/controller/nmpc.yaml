# Nonlinear MPC on the plant's true model (a yardstick, not the paper's): u optimised directly
# with SLSQP (scipy) inside the input bounds, same N1, N2, Nu as Table 1; lam weights delta-u.
# Needs estimator=fixed and a difference-equation plant.
defaults:
  - nmpc_schema
  - _self_
