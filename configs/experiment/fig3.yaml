# @package _global_
# Adaptive NLGPC on nonlinear process model 2.
defaults:
  - override /plant: model2
  - override /controller: nlgpc

name: fig3
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model2
  controller: nlgpc
