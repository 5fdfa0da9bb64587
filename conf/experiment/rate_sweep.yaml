# @package _global_
# Accuracy and cost against filter rate on longer, curvier paths: all schemes × rates on
# figure_eight and waypoint_tour (≈ 345 s; use a modest mc.runs).
defaults:
  - override /sensors: mems_2012
  - override /gating: field_strength
  - override /hydra/launcher: joblib

mc:
  runs: 20
  seed: 2012

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/rate_sweep/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      scenario: figure_eight,waypoint_tour
      scheme: glob(*)  # every conf/scheme/*.yaml: a new scheme joins the study
      filter.rate_hz: 1,2,5,10,20,50,100
