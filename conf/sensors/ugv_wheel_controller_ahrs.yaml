# An outdoor skid-steer UGV as issue 9's held-out log has it (a Husky-class robot): the wheel
# controller reports odometry at 10 Hz, an AHRS-class MEMS IMU gives rates and accelerations at
# 30 Hz and an orientation from its own magnetometer-aided filter (used as the compass), and a
# GPS receiver gives fixes at 2.5 Hz — the reference only, never read by a scheme
# (metrics.against=reference). No magnetometer stream: nothing tells a clean field from a
# disturbed one (use gating=chi2 or none). Datasheet-class figures (rounded):
# MicroStrain 3DM-GX3-25 / CH Robotics UM7-class IMU; u-blox NEO-M8-class GPS without RTK.
# Units: every argument carries its unit in its name; priors are in the parameter's unit.
_target_: fusion_arch.sensors.base.SensorSuite
_convert_: all
name: ugv_wheel_controller_ahrs

encoders:
  # Wheel speeds from the motor controller's own encoder counting (fine ticks: the error left is
  # the controller's speed estimate and the skid of four wheels on tarmac and grass).
  _target_: fusion_arch.sensors.encoders.WheelEncoders
  rate_hz: 10.0
  latency_s: 0.02
  start_offset_s: 0.0
  jitter_s: 0.002
  dropout_probability: 0.002
  tick_length_m: 0.0
  speed_noise_std_m_per_s: 0.01
  still_reads_zero: true            # the controller reports 0 while the wheels stand still
  s_left: {mean: 0.0, std: 0.02}    # tyre pressure and wear, ~2 %
  s_right: {mean: 0.0, std: 0.02}
  # skid steer: the effective track is wider than the wheel spacing (Mandow et al. 2007, IEEE
  # IROS: 1.4–2× for a four-wheel skid-steer robot, depending on the ground)
  s_track: {mean: 0.5, std: 0.15}

gyro:
  _target_: fusion_arch.sensors.gyroscope.Gyroscope
  rate_hz: 30.0
  latency_s: 0.005
  start_offset_s: 0.004
  jitter_s: 0.002
  dropout_probability: 0.002
  angle_random_walk_rad_per_sqrt_s: 3.5e-4          # 0.02 deg/sqrt(s)
  bias_random_walk_rad_per_s_per_sqrt_s: 1.0e-5     # bias instability of tens of deg/h
  bias_correlation_time_s: null
  resolution_rad_per_s: 0.0
  s_gyro: {mean: 0.0, std: 0.01}
  b_gyro: {mean: 0.0, std: 1.745e-3}   # rad/s: 0.1 deg/s turn-on bias residual

accelerometer:
  _target_: fusion_arch.sensors.accelerometer.Accelerometer
  rate_hz: 30.0
  latency_s: 0.005
  start_offset_s: 0.008
  jitter_s: 0.002
  dropout_probability: 0.002
  velocity_random_walk_m_per_s_per_sqrt_s: 1.0e-3   # ~100 ug/sqrt(Hz)
  bias_random_walk_m_per_s2_per_sqrt_s: 1.0e-4
  bias_correlation_time_s: null
  resolution_m_per_s2: 0.0
  floor_slope_x_rad: 0.0
  floor_slope_y_rad: 0.0
  s_acc_x: {mean: 0.0, std: 0.01}
  b_acc_x: {mean: 0.0, std: 0.05}   # m/s^2: includes a tilt of the mount of ~0.3 deg
  s_acc_y: {mean: 0.0, std: 0.01}
  b_acc_y: {mean: 0.0, std: 0.05}

compass:
  # The AHRS's yaw: gyro-smooth, pulled to the magnetic heading with a 5 s time constant, so
  # parked vehicles deflect it smoothly for as long as the robot is near them.
  _target_: fusion_arch.sensors.compass.ElectronicCompass
  rate_hz: 30.0
  latency_s: 0.005
  start_offset_s: 0.012
  jitter_s: 0.002
  dropout_probability: 0.002
  noise_std_deg: 0.5
  resolution_deg: 0.0
  ahrs_time_constant_s: 5.0
  b_compass: {mean: 0.0, std: 0.0524}  # rad: 3 deg mounting / declination residual

magnetometer: null

reference:
  # GPS fixes, east/north in the world frame: 1 m white noise and a 0.8 m Gauss–Markov bias of
  # 60 s correlation (multipath, atmosphere); scored SE(2)-aligned like a recorded log's GPS.
  _target_: fusion_arch.sensors.position_fix.ReferenceFix
  rate_hz: 2.5
  latency_s: 0.0
  start_offset_s: 0.2
  jitter_s: 0.0
  dropout_probability: 0.01
  noise_std_m: 1.0
  bias_std_m: 0.8
  bias_correlation_time_s: 60.0
