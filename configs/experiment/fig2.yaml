# @package _global_
# Adaptive GPC on linear process model 1.
defaults:
  - override /plant: model1
  - override /controller: gpc

name: fig2
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model1
  controller: gpc
