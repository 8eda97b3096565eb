# A van de Vusse CSTR as a user's own plant (docs/online.md): y = c_B (mol/L), u = F/V (1/h).
# hydra.searchpath=[pkg://nlgpc_experiments.examples.configs] plant=vandevusse (installed), or
# hydra.searchpath=[file://experiments/examples/configs] plant=vandevusse (a checkout).
defaults:
  - user_schema
  - _self_
name: vandevusse
_target_: ${nlgpc_app:}.examples.vandevusse.VanDeVussePlant
args:
  u_rest: 130.0     # 1/h: c_B = 1.201 mol/L at rest
  Ts: 0.005         # h (18 s); the reactor's time constants are about 0.004 h here
  noise_std: 0.002  # mol/L on c_B
# right of the maximum of c_B (77.5 1/h): the gain dc_B/du is < 0 over the whole range and
# the first-sample response has the same sign (left of it the reactor answers the other way
# first: an inverse response, docs/online.md)
u_bounds: [85.0, 250.0]
setpoints: [1.15, 1.2]  # mol/L
gain_sign: -1.0         # from the identification (docs/online.md)
# the controller's model, as the identification picks it (python -m examples.vandevusse_tuning):
# y + a1 y(t-1) = B1 u(t-1) + B2 u²(t-1) + B3 u³(t-1), each B_j of degree 1
model_nA: 1
model_nB: [1, 1, 1]
# deviation variables around the rest (as the CSTR's, A12): c = (value - offset) / scale
y_offset: 1.2013
y_scale: 0.1
u_offset: 130.0
u_scale: 10.0
