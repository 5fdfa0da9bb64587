# The gyroscope freezes at its last reading for 5 s (its ADC hangs), t = 10–15 s.
_target_: fusion_arch.faults.FaultInjection
name: gyro_stuck
events:
  - {stream: gyro, kind: stuck, start_s: 10.0, duration_s: 5.0}
