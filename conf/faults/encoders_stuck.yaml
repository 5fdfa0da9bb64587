# The wheel encoders freeze at their last reading for 5 s (the MCU's counter bus hangs) while the
# robot drives on paper_corridor (t = 10–15 s from the log start).
_target_: fusion_arch.faults.FaultInjection
name: encoders_stuck
events:
  - {stream: encoders, kind: stuck, start_s: 10.0, duration_s: 5.0}
