# @package _global_
# The paper's experiment (Nasir & Roth 2012 §5): every scheme on paper_corridor with the 2012-era
# sensor set and the field-strength compass gate, at filter rates from 1 Hz to the 100 Hz sensor
# rate. Every scheme (8 in conf/scheme) × 7 rates = 56 jobs of mc.runs Monte Carlo runs each.
#   fusion-arch -m experiment=paper_reproduction mc.runs=20 hydra.sweep.dir=multirun/paper
#   fusion-arch-report multirun/paper --out reports/paper_reproduction
defaults:
  - override /scenario: paper_corridor
  - override /sensors: mems_2012
  - override /gating: field_strength
  - override /hydra/launcher: joblib

mc:
  runs: 20
  seed: 2012

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/paper_reproduction/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      scheme: glob(*)  # every conf/scheme/*.yaml: a new scheme joins the study
      filter.rate_hz: 1,2,5,10,20,50,100
