# @package _global_
# Adaptive GPC on nonlinear process model 2.
defaults:
  - override /plant: model2
  - override /controller: gpc

name: fig4
