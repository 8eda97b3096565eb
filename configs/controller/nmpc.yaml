# Nonlinear MPC on the plant's true model (a yardstick, not the paper's): u optimised directly
# with IPOPT (CasADi, exact derivatives, warm-started) inside the input bounds, same N1, N2, Nu
# as Table 1; lam weights delta-u. Needs estimator=fixed and a difference-equation plant.
# controller.starts=1 is the local NMPC; starts>=3 the multistart one (shifted previous
# optimum, u(t-1) held, starts-2 random inputs seeded by controller.multistart_seed).
defaults:
  - nmpc_schema
  - _self_
