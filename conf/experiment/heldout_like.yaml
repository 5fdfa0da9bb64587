# @package _global_
# The held-out-like study (issue 9): a simulated outdoor log like the held-out Husky recording —
# a 10 min car-park tour (scenario parking_lot_tour), wheel-controller odometry at 10 Hz, an IMU at
# 30 Hz whose orientation (an AHRS, deflected for a minute beside a van) is the compass, and GPS
# at 2.5 Hz as the only reference. Every run is identified from its own streams
# (tuning=identified), as a user identifies a recorded log, and scored against its own simulated
# GPS, SE(2)-aligned. No magnetometer: the field-strength gate gives way to its chi2 fallback.
# Two gyros: the datasheet one (sensors=ugv_wheel_controller_ahrs) and one drifting as much as the
# held-out log's odometry + gyro figure says its gyro does (sensors=ugv_heldout_drift: 3.0 m ATE
# against GPS there; the only figure matched to that log, and only in the simulator).
# 8 schemes × 2 gyros × 20 runs; each run's identification and scheme at K = 1 (≈ 5–35 s per run).
#   fusion-arch -m experiment=heldout_like
#   fusion-arch-report multirun/heldout_like/<stamp> --out reports/heldout_like
defaults:
  - override /scenario: parking_lot_tour
  - override /sensors: ugv_wheel_controller_ahrs
  - override /tuning: identified
  - override /hydra/launcher: joblib

filter:
  rate_hz: 10.0    # the odometry's own rate: the navigation grid is its timetable

metrics:
  against: reference

mc:
  runs: 20

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/heldout_like/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      sensors: ugv_wheel_controller_ahrs,ugv_heldout_drift
      scheme: glob(*)
