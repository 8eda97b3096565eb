# @package _global_
# Adaptive GPC on bilinear process model 4 (no figure in the paper; completes the comparison).
defaults:
  - override /plant: model4
  - override /controller: gpc

name: model4_gpc
