# @package _global_
# Mis-tuning study (issue 9 item 4): what each scheme loses when the noise it assumes is wrong.
# Every scheme on paper_corridor with mems_2012 at the paper's 10 Hz, tuned matched (the grade's
# own figures), with every assumed white-noise level ÷3 (over-confident) and ×3 (timid).
# 7 schemes × 3 tunings = 21 jobs.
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
    dir: multirun/tuning_study/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      tuning: matched,scaled_third,scaled_x3
      scheme: glob(*)  # every conf/scheme/*.yaml: a new scheme joins the study
