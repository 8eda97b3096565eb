# Model 4 (bilinear), eq. 61. A5: bilinear_lag 0 pairs u(t-1) with y(t-1) as in eq. 1.
defaults:
  - hammerstein_schema
  - _self_
name: model4
A: [1.0, 0.0220, -0.7991]
B: [[0.0290, 0.0269], [0.0230, 0.0012]]
B_bl: [0.0210, 0.0030]
