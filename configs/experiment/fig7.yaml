# @package _global_
# Adaptive NLGPC on bilinear process model 4.
defaults:
  - override /plant: model4
  - override /controller: nlgpc

name: fig7
