# Model 2 (Hammerstein, first order in B_j), eq. 59 / Table 1.
defaults:
  - hammerstein_schema
  - _self_
name: model2
A: [1.0, 0.0220, -0.7991]
B: [[0.0290, 0.0269], [0.0210, 0.0030]]
