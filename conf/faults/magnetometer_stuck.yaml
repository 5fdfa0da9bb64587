# The magnetometer freezes at its last reading for 5 s, t = 10–15 s: the field-strength gate then
# sees the same (healthy) field throughout, whatever the iron nearby does.
_target_: fusion_arch.faults.FaultInjection
name: magnetometer_stuck
events:
  - {stream: magnetometer, kind: stuck, start_s: 10.0, duration_s: 5.0}
