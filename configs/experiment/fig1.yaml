# @package _global_
# Adaptive NLGPC on linear process model 1.
defaults:
  - override /plant: model1
  - override /controller: nlgpc

name: fig1
