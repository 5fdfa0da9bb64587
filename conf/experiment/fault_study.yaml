# @package _global_
# Injected sensor faults (conf/faults/): a stuck and a spiking version of every sensor, and none,
# on paper_corridor, every scheme at the paper's 10 Hz. 11 faults × 7 schemes = 77 jobs. The
# plausibility checks (conf/plausibility/default.yaml) and the field-strength gate with its
# stuck-compass test stay on, as on a robot; add plausibility=default,none to see what they catch.
# Scenario-level faults (wheel slip, sensor outages) are the outage_study.
defaults:
  - override /scenario: paper_corridor
  - override /sensors: mems_2012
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
    dir: multirun/fault_study/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      faults: none,encoders_stuck,encoders_spike,gyro_stuck,gyro_spike,accelerometer_stuck,accelerometer_spike,magnetometer_stuck,magnetometer_spike,compass_stuck,compass_spike
      scheme: glob(*)  # every conf/scheme/*.yaml: a new scheme joins the study
