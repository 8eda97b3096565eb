plant:
  kind: hammerstein
  name: model1
  u_bounds:
  - -100.0
  - 100.0
  envelope:
  - -100.0
  - 100.0
  gain_sign: 1.0
  setpoints:
  - 1.0
  - 0.0
  A:
  - 1.0
  - 0.022
  - -0.7991
  B:
  - - 0.029
    - 0.0269
  B_bl: null
  bilinear_lag: 0
  d: 0
  noise_var: 0.001
  load_step: null
  drift: null
controller:
  kind: gpc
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
    nA: null
    nB: null
    nBbl: null
    bilinear: null
    lag: null
    d: null
  orders: selected
  order_seed: 0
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
  plant: model1
  controller: gpc
  estimator: null
name: fig2
seed: 0
samples: 200
period: 50
setpoints: null
max_trajectory_mb: 512.0
n_seeds: 1
all_trajectories: false
plot: false
