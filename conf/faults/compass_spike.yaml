# A 0.3 s glitch of +1.5 rad (86°) on the compass heading at t = 23 s (clean field there).
_target_: fusion_arch.faults.FaultInjection
name: compass_spike
events:
  - {stream: compass, kind: spike, start_s: 23.0, duration_s: 0.3, magnitude: 1.5}
