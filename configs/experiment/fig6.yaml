# @package _global_
# Adaptive GPC on nonlinear process model 3.
defaults:
  - override /plant: model3
  - override /controller: gpc

name: fig6
