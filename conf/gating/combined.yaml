# Field strength AND inclination AND χ² gate, and 1 s of clean field before re-accepting.
_target_: fusion_arch.gating.CompassGate
name: combined
field_strength_tolerance: 0.05
inclination_tolerance_deg: 2.0
chi2_probability: 0.99
min_healthy_s: 1.0
start_window_s: 1.0
residual_heading_std_deg: 0.5   # heading disturbance left in accepted readings [deg]
# A compass whose heading stops following the magnetometer's field direction (stuck, jumped)
# by more than this is rejected, though the field strength looks healthy (fusion_arch/gating.py).
stuck_compass_tolerance_deg: 10.0
# a log without a magnetometer (an AHRS heading only): the innovation chi2 test at this probability
without_magnetometer_chi2_probability: 0.99
