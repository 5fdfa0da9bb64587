# @package _global_
# Compass acceptance criteria on the paper's corridor: every gate with every filtering scheme.
defaults:
  - override /scenario: paper_corridor
  - override /sensors: mems_2012
  - override /hydra/launcher: joblib

mc:
  runs: 50
  seed: 2012
filter:
  rate_hz: 10

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/gating_study/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      gating: none,field_strength,inclination,chi2,combined
      scheme: glob(*,exclude=[dead_reckoning,gyrodometry])  # every filtering scheme
