# @package _global_
# Adaptive GPC on bilinear process model 4 (no figure in the paper; completes the comparison).
defaults:
  - override /plant: model4
  - override /controller: gpc

name: model4_gpc
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model4
  controller: gpc
