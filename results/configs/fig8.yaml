plant:
  kind: cstr
  name: cstr
  u_bounds:
  - 10000.0
  - 50000.0
  envelope:
  - 300.0
  - 600.0
  gain_sign: -1.0
  setpoints:
  - 473.0
  - 463.0
  Ti: 456.0
  Ts_min: 1.0
  n_sub: 20
  To0: null
  noise_std: 0.0
  Ti_step: null
  model_nA: 1
  model_nB:
  - 0
  - 0
  scaling: deviation
  y_offset: 473.0
  y_scale: 1.0
  u_offset: 10000.0
  u_scale: 10000.0
controller:
  kind: nlgpc
  N1: 2
  N2: 3
  Nu: 1
  lam: 0.0001
  P:
  - 1.0
  T:
  - 1.0
  preview: true
  memory: null
  du_max: null
  model:
    nA: 1
    nB:
    - 0
    - 0
    nBbl: null
    bilinear: null
    lag: null
    d: null
  predictor: finite_memory
  future_x: held
  root_rule: gain_sign
  newton_tol: 1.0e-10
  newton_maxiter: 50
estimator:
  kind: rls
  P0: 10000.0
  forgetting: 1.0
  dead_zone: 0.001
  regressors: positional
  theta0_b: 1.0
  theta0_small: 0.001
  b_sign: gain
  start: paper
experiment: null
preset:
  plant: cstr
  controller: nlgpc
  estimator: null
name: fig8
seed: 0
samples: 200
period: 50
setpoints: null
max_trajectory_mb: 512.0
n_seeds: 1
all_trajectories: false
plot: false
