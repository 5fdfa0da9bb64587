# The noise a recorded log shows itself (fusion_arch/identification.py documents every method):
# gyro / accelerometer bias and random walks from stationary segments (Allan deviation, IEEE Std
# 952), encoder speed noise (white and gyro-consistent), effective track width from the gyro /
# encoder yaw-rate ratio, compass noise and its Gauss–Markov disturbance from its disagreement with
# the integrated gyro (told apart from the gyro's own drift, which raises the gyro's bias walk).
# Uses only the log's sensors, never its truth or reference. On a simulation:
# every Monte Carlo run is identified from its own streams without truth or reference (each run is
# a log of its own robot, as a user identifies their own log); the job's run-0 tuning is the one
# its meta.json records.
# To inspect or edit the figures: fusion-arch task=identify dataset=… output.tuning=F.yaml, then
# tuning=file tuning.path=F.yaml.
_target_: fusion_arch.tuning.TuningChoice
kind: identified
noise_factor: 1.0
# Assumptions about robots in general, not about one log (IdentificationSettings documents them):
identification:
  stationary_speed_m_per_s: 0.01   # slower than this on every wheel = standing still
  stationary_window_s: 0.5         # ... in the mean over this window [s]
  min_stationary_s: 2.0            # shortest stationary segment used [s]
  stationary_margin_s: 0.25        # cut from both ends of a stationary segment [s]
  allan_tau_max_s: 1.0             # angle / velocity random walk read for tau <= this [s]
  turning_rate_rad_per_s: 0.1      # windows used for the track-width ratio turn faster [rad/s]
  consistency_window_s: 0.5        # encoder-vs-gyro comparison window [s] ...
  consistency_max_window_s: 8.0    # ... doubled up to this: the noise covers every scale [s]
  wheel_scale_std: 0.03            # prior std of each wheel's scale (tyres, load), dimensionless
  track_scale_std_min: 0.05        # smallest prior std of the effective track scale
  track_scale_std_relative: 0.25   # ... or this fraction of its identified offset (skid steer)
  gyro_scale_std: 0.02             # MEMS gyro sensitivity tolerance
  accel_scale_std: 0.02            # MEMS accelerometer scale tolerance
  compass_bias_window_s: 10.0      # compass offset from the first seconds [s]
  compass_bias_std_min_rad: 0.035  # 2 deg
