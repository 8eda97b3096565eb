# @package _global_
# Adaptive NLGPC on bilinear process model 4.
defaults:
  - override /plant: model4
  - override /controller: nlgpc

name: fig7
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model4
  controller: nlgpc
