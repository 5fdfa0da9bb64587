# Kalman filter iteration rate and kernel backend (shared by every scheme).
# rate_hz: how often the filter predicts/updates [Hz], 1 Hz up to the sensor rate; sensors keep
#   their own rates.
# backend: numpy (batched over the Monte Carlo axis, default) or filterpy (the reference; loops
#   over runs).
# sequential_update: process the (independent) scalar measurements one at a time. On by default:
#   it equals the joint update in exact arithmetic, and stays accurate when some readings are far
#   more precise than the prior (ideal grade, direct filter at 1 Hz: the joint innovation covariance
#   reaches a condition number of ~6e13; a joint update that inverts it, filterpy's, loses 0.03° of
#   heading, while the numpy backend's joint update, which solves by elimination, keeps it like
#   the sequential one; see tests/schemes/test_scheme_backends.py).
rate_hz: 10.0
backend: numpy
sequential_update: true
# record_every: keep every N-th sample of the output track and of the per-update records (and
#   always the last one), so a long log's Estimate stays small; 1 keeps everything (default).
#   Metrics are then computed on the kept samples.
record_every: 1
# compiled_loop: run the whole filtering loop as one compiled (numba) call where the scheme has
#   one (indirect_feedback, invariant_ekf, indirect_feedforward and direct_filter, with the numpy backend and the
#   sequential update; see fusion_arch/schemes/compiled.py); false runs the Python loop, its
#   reference. Same results to round-off either way.
compiled_loop: true
# parameter_bounds: the physical interval of each sensor-parameter estimate, correction form
#   (corrected = (1 + s)·raw + b; track (1 + s_track)·b_nominal). After every update each
#   estimate outside its interval is clipped onto it and counted (results: parameter_bound_hits);
#   the intervals are far outside any calibration error (fusion_arch/nav/parameter_bounds.py says
#   why each is what it is). [low, high] or null (unbounded); b_compass is an angle: unbounded.
parameter_bounds:
  s_left: [-0.5, 1.0]
  s_right: [-0.5, 1.0]
  s_track: [-0.5, 4.0]
  s_gyro: [-0.5, 0.5]
  b_gyro: [-0.5, 0.5]      # rad/s
  s_acc_x: [-0.5, 0.5]
  b_acc_x: [-3.5, 3.5]     # m/s²
  s_acc_y: [-0.5, 0.5]
  b_acc_y: [-3.5, 3.5]     # m/s²
  b_compass: null          # rad
