# @package _global_
# GPC on model2 heavily penalised (lambda = 1, the best post-start-up IAE of the lambda sweep of
# claims C2/C3, results/sweeps/gpc_tuning_summary.csv; tests/experiments/test_paper.py checks they agree).
# Not a figure of the paper: fig4 with Table 1's
# lambda = 1e-4 leaves the |y| <= 100 envelope within a few samples.
defaults:
  - override /plant: model2
  - override /controller: gpc

name: model2_gpc_lam1
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: model2
  controller: gpc
controller:
  lam: 1.0
