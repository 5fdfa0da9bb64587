# A 0.2 s glitch of +3e-4 T on every axis (beyond the ±1.3e-4 T full scale) at t = 12 s.
_target_: fusion_arch.faults.FaultInjection
name: magnetometer_spike
events:
  - {stream: magnetometer, kind: spike, start_s: 12.0, duration_s: 0.2, magnitude: 3.0e-4}
