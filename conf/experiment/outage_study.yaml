# @package _global_
# Wheel slip and sensor outages (scenario-level faults), every scheme at a low and a high filter
# rate. Injected sensor faults (stuck, spike) are the fault_study.
defaults:
  - override /sensors: mems_2012
  - override /gating: field_strength
  - override /hydra/launcher: joblib

mc:
  runs: 50
  seed: 2012

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/outage_study/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      scenario: slip_patch,sensor_outage
      scheme: glob(*)  # every conf/scheme/*.yaml: a new scheme joins the study
      filter.rate_hz: 1,10
