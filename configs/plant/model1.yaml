# Model 1 (linear), eq. 58 / Table 1. A3: A's last term is q^-2 as in eq. 58 (Table 1 prints q^-1).
defaults:
  - hammerstein_schema
  - _self_
name: model1
A: [1.0, 0.0220, -0.7991]
B: [[0.0290, 0.0269]]
