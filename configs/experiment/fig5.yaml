# @package _global_
# Adaptive NLGPC on nonlinear process model 3.
defaults:
  - override /plant: model3
  - override /controller: nlgpc

name: fig5
