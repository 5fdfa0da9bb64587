# A 50 ms glitch of +1e6 m/s on both wheel speeds (a corrupted counter word) at t = 12 s.
_target_: fusion_arch.faults.FaultInjection
name: encoders_spike
events:
  - {stream: encoders, kind: spike, start_s: 12.0, duration_s: 0.05, magnitude: 1.0e6}
