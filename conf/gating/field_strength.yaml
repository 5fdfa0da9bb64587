# Nasir & Roth 2012 §5: accept while |‖B‖ − ‖B_start‖| ≤ 5 % of the start field strength
# (≈ 2.5 µT at 49 µT), reference measured while standing still at the start point.
_target_: fusion_arch.gating.CompassGate
name: field_strength
field_strength_tolerance: 0.05
start_window_s: 1.0
residual_heading_std_deg: 0.5   # heading disturbance left in accepted readings [deg]
# A compass whose heading stops following the magnetometer's field direction (stuck, jumped)
# by more than this is rejected, though the field strength looks healthy (fusion_arch/gating.py).
stuck_compass_tolerance_deg: 10.0
# a log without a magnetometer (an AHRS heading only): the innovation chi2 test at this probability
without_magnetometer_chi2_probability: 0.99
