# Kalman filter iteration rate and kernel backend (shared by every scheme).
# rate_hz: how often the filter predicts/updates [Hz], 1 Hz up to the sensor rate; sensors keep
#   their own rates.
# backend: numpy (batched over the Monte Carlo axis, default) or filterpy (the reference; loops
#   over runs).
# sequential_update: process the (independent) scalar measurements one at a time. On by default:
#   it equals the joint update in exact arithmetic, and stays accurate when some readings are far
#   more precise than the prior (ideal grade, direct filter at 1 Hz: the joint innovation covariance
#   reaches a condition number of ~6e13 and the joint update loses 0.04° of heading, 2° with
#   smaller noise floors; see tests/schemes/test_scheme_backends.py).
rate_hz: 10.0
backend: numpy
sequential_update: true
# record_every: keep every N-th sample of the output track and of the per-update records (and
#   always the last one), so a long log's Estimate stays small; 1 keeps everything (default).
#   Metrics are then computed on the kept samples.
record_every: 1
