# @package _global_
# Adaptive NLGPC on linear process model 1.
defaults:
  - override /plant: model1
  - override /controller: nlgpc

name: fig1
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model1
  controller: nlgpc
