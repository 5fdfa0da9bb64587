# Real log: Clearpath Jackal, robot_localization test/test2.bag (BSD 3-clause), 61.2 s,
# wheel odometry + IMU at 50 Hz, no reference. The path is relative to the project's data root (${data:…},
# fusion_arch/paths.py); give your own bag as an absolute path or relative to where you stand.
# track_width_m: the Clearpath Jackal's wheel separation 0.37559 m as stated in Clearpath's
# jackal_description package; a nominal value, not calibrated on this robot.
# The encoders stream is the controller's odometry twist mapped to wheel speeds, not raw ticks.
# The same keys as conf/dataset/rosbag.yaml (fusion_arch/io/rosbag.py documents them).
name: jackal_test2   # the results' scenario key
_target_: fusion_arch.io.load_rosbag
path: ${data:real/jackal_test2/jackal_test2.bag}
odometry_topic: /jackal_velocity_controller/odom
imu_topic: /imu/data
magnetometer_topic: null   # the bag has none
navsat_topic: null         # the bag has no reference
reference_topic: null
reference_file: null
reference_file_format: null
reference_frame: external
track_width_m: 0.37559
imu_mount_yaw_pitch_roll_deg: [0.0, 0.0, 0.0]  # /imu/data is in frame base_link
magnetometer_mount_yaw_pitch_roll_deg: null
compass_from_imu_orientation: false  # /imu/data carries an orientation, but nothing says it is magnetometer-aided
initial_heading_from_imu_orientation: true  # start at the IMU orientation's yaw (its world frame, REP 145); false: at 0
gravity_m_per_s2: 9.80665
start_s: null
end_s: null
