# @package _global_
# Adaptive NLGPC on nonlinear process model 2.
defaults:
  - override /plant: model2
  - override /controller: nlgpc

name: fig3
