# The accelerometer freezes at its last reading for 5 s, t = 10–15 s.
_target_: fusion_arch.faults.FaultInjection
name: accelerometer_stuck
events:
  - {stream: accelerometer, kind: stuck, start_s: 10.0, duration_s: 5.0}
