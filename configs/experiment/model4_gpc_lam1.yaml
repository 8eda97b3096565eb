# @package _global_
# GPC on model4 heavily penalised (lambda = 1, the best post-start-up IAE of the GPC lambda sweep
# behind claim C4, results/sweeps/gpc_tuning_summary.csv; tests/experiments/test_paper.py checks the two
# agree). Not a figure of the paper: model4_gpc with Table 1's lambda = 1e-4 leaves the
# |y| <= 100 envelope within a few samples.
defaults:
  - override /plant: model4
  - override /controller: gpc

name: model4_gpc_lam1
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model4
  controller: gpc
controller:
  lam: 1.0
