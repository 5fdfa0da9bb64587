# The compass module hangs at a constant 1.2 rad (69°) from t = 21.5 s to the end of
# paper_corridor, where the field is clean again and the field-strength test alone accepts every
# such reading (earlier the radiators make it reject the compass anyway).
_target_: fusion_arch.faults.FaultInjection
name: compass_stuck
events:
  - {stream: compass, kind: stuck, start_s: 21.5, duration_s: 6.0, value: 1.2}
