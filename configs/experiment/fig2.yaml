# @package _global_
# Adaptive GPC on linear process model 1.
defaults:
  - override /plant: model1
  - override /controller: gpc

name: fig2
