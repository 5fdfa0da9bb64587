# @package _global_
# Real robots (issue 9): every scheme on the two shipped logs at the filter rates {1, 10, 50} Hz
# each log allows, with the tuning identified from the log itself (tuning=identified, never its
# reference). jackal_test2 (encoders, gyro, accelerometer at 50 Hz): 1, 10, 50 Hz;
# librsf_indoor_uwb (wheel speeds at 7.8 Hz only): 1 Hz. 4 cases × 7 schemes = 28 jobs, one run
# each (a recorded log is one run). The matched tuning for comparison: tuning=matched.
# Report: fusion-arch-report <sweep dir> --out reports/real_logs
defaults:
  - override /tuning: identified
  - override /hydra/launcher: joblib

mc:
  runs: 1
  seed: 2012

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/real_logs/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      real_log: glob(*)  # every conf/real_log/*.yaml case: (dataset, filter rate)
      scheme: glob(*)    # every conf/scheme/*.yaml: a new scheme joins the study
