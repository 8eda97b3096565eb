# Model 3 (Hammerstein, second order in B_j), eq. 60 / Table 1.
defaults:
  - hammerstein_schema
  - _self_
name: model3
A: [1.0, 0.0220, -0.7991]
B: [[0.0290, 0.0269, 0.0156], [0.0210, 0.0030, 0.0023]]
