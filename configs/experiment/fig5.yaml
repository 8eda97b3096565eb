# @package _global_
# Adaptive NLGPC on nonlinear process model 3.
defaults:
  - override /plant: model3
  - override /controller: nlgpc

name: fig5
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model3
  controller: nlgpc
