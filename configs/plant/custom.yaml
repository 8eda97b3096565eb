# Any Hammerstein / bilinear plant: set plant.A, plant.B (one list per input power), plant.d, ...
# e.g. plant=custom plant.A=[1,-1.2,0.35] plant.B=[[0.5,0.2],[0.1],[0.05]] plant.d=1
defaults:
  - hammerstein_schema
  - _self_
name: custom
A: [1.0, -0.5]
B: [[0.5]]
