# @package _global_
# Control experiment of the rate sweep: every scheme at 1, 10 and 100 Hz on paper_corridor and
# figure_eight, with mems_2012's quantised encoders and with the white-noise control grade of the
# same per-sample std (conf/sensors/mems_2012_white_encoders.yaml). A rate effect present with
# both grades is architectural; one present with the quantised grade only comes from the tick
# correlation of the sensor model.
#   fusion-arch -m experiment=rate_control mc.runs=20 hydra.sweep.dir=multirun/rate_control
#   fusion-arch-report multirun/rate_control --out reports/rate_control
defaults:
  - override /gating: field_strength
  - override /hydra/launcher: joblib

mc:
  runs: 20
  seed: 2012

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/rate_control/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      scenario: paper_corridor,figure_eight
      sensors: mems_2012,mems_2012_white_encoders
      scheme: glob(*)  # every conf/scheme/*.yaml: a new scheme joins the study
      filter.rate_hz: 1,10,100
