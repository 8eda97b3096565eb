# @package _global_
# Adaptive GPC on nonlinear process model 3.
defaults:
  - override /plant: model3
  - override /controller: gpc

name: fig6
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model3
  controller: gpc
