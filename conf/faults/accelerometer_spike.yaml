# A 50 ms glitch of +30 m/s² on both axes (beyond the ±16.7 m/s² full scale) at t = 12 s.
_target_: fusion_arch.faults.FaultInjection
name: accelerometer_spike
events:
  - {stream: accelerometer, kind: spike, start_s: 12.0, duration_s: 0.05, magnitude: 30.0}
