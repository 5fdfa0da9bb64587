# ugv_wheel_controller_ahrs with the one figure issue 9 states about its held-out Husky log
# matched: odometry + integrated gyro there scores 3.0 m ATE against GPS (SE(2)-aligned, 395 s,
# 359 m). With the datasheet gyro (bias random walk 1e-5 rad/s/sqrt(s)) odometry + gyro scores
# 2.09 m on parking_lot_tour against its simulated GPS, so the held-out robot's heading drifts
# more than the datasheet says. Only the gyro's in-run bias random walk is raised, to the round
# value below that figure: 5e-5 rad/s/sqrt(s) gives odometry + gyro 2.92 m (20 runs; 3e-5:
# 2.42 m, 7e-5: 3.50 m). A consumer MEMS gyro outdoors drifts this much with temperature
# (Allan deviation 60 deg/h at 100 s). Nothing else is fitted, and no filter is told the value:
# tuning=identified estimates it from each log's own standstills (Allan deviation).
#   fusion-arch -m experiment=heldout_like scheme=odometry_gyro sensors=ugv_wheel_controller_ahrs \
#     'sensors.gyro.bias_random_walk_rad_per_s_per_sqrt_s=1e-5,3e-5,5e-5,7e-5'   # the figures above
defaults:
  - ugv_wheel_controller_ahrs
  - _self_

name: ugv_heldout_drift

gyro:
  bias_random_walk_rad_per_s_per_sqrt_s: 5.0e-5
