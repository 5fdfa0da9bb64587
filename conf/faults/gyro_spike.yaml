# A 50 ms glitch of +3 rad/s on the yaw rate (within the ±5.2 rad/s full scale) at t = 12 s.
_target_: fusion_arch.faults.FaultInjection
name: gyro_spike
events:
  - {stream: gyro, kind: spike, start_s: 12.0, duration_s: 0.05, magnitude: 3.0}
