# Plausibility of the raw readings, per stream (fusion_arch/plausibility.py): a reading outside
# [min, max], one that changes faster than max_rate_per_s (plus step_margin, the noise allowance)
# since the run's last accepted reading, or one bit-identical to its predecessors for longer than
# stuck_s (only on streams whose log declares white noise) is removed (NaN, like a dropout) and
# counted in the results (implausible_<stream>). The rate limits are physical (a robot's angular
# acceleration, not the noise: that is the step margin), so a spike lasting a few samples stays
# rejected until the allowance max_rate_per_s · Δt has grown past it.
# Limits from the parts' full-scale ranges (mems_2012.yaml comments) and a wheeled indoor robot's
# physics, with margin: the largest values and changes of every shipped scenario, grade and real
# log stay well inside (encoders ≤ 2.2 m/s and 22 m/s², gyro ≤ 1.4 rad/s and 35 rad/s²,
# accelerometer ≤ 11 m/s², magnetometer ≤ 49 µT and 28 µT/s, compass ≤ 2.1 rad/s; identical
# consecutive gyro/accelerometer readings ≤ 0.06 s, magnetometer ≤ 0.07 s).
_target_: fusion_arch.plausibility.PlausibilityCheck
name: default
limits:
  encoders:            # wheel rim speed [m/s]
    min: -5.0
    max: 5.0
    max_rate_per_s: 10.0     # [m/s²]
    step_margin: 0.5         # [m/s] tick quantisation, slip
  gyro:                # yaw rate [rad/s]; ±300 °/s full scale
    min: -5.236
    max: 5.236
    max_rate_per_s: 10.0     # [rad/s²]
    step_margin: 0.6         # [rad/s]
    stuck_s: 0.5
  accelerometer:       # specific force [m/s²]; ±1.7 g full scale
    min: -16.7
    max: 16.7
    max_rate_per_s: 1000.0   # [m/s³] velocity steps and wheel slip jerk the body
    step_margin: 10.0        # [m/s²]
    stuck_s: 0.5
  magnetometer:        # field [T]; ±1.3 G full scale
    min: -1.3e-4
    max: 1.3e-4
    max_rate_per_s: 2.0e-4   # [T/s] passing a radiator at 0.3 m/s
    step_margin: 5.0e-6      # [T]
    stuck_s: 1.0
  compass:             # heading [rad]; wrapped, so no range check
    max_rate_per_s: 2.0      # [rad/s] turning plus the deflection near iron
    step_margin: 0.35        # [rad] 20°: noise, quantisation, disturbances
