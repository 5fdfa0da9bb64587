# @package _global_
# Sensor grade against architecture: ideal, 2012-era and modern MEMS on both UMBmark squares.
defaults:
  - override /gating: field_strength
  - override /hydra/launcher: joblib

mc:
  runs: 50
  seed: 2012
filter:
  rate_hz: 10

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/grade_study/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      sensors: ideal,mems_2012,mems_modern
      scenario: umbmark_cw,umbmark_ccw
      scheme: glob(*)  # every conf/scheme/*.yaml: a new scheme joins the study
