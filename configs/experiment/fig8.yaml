# @package _global_
# Temperature control of the CSTR using NLGPC (Figure 8): Hammerstein model
# y + a1 y(t-1) = b1 u(t-1) + b2 u^2(t-1), tuning of Table 1, setpoint 473 <-> 463 K every 50 samples.
defaults:
  - override /plant: cstr
  - override /controller: nlgpc

name: fig8
preset:  # the groups this preset fixes: a command line that overrides them is refused
  plant: cstr
  controller: nlgpc
controller:
  model:
    nA: 1
    nB: [0, 0]
