# @package _global_
# Adaptive GPC on nonlinear process model 2.
defaults:
  - override /plant: model2
  - override /controller: gpc

name: fig4
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model2
  controller: gpc
