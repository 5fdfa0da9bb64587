# Any ROS 1 (.bag) or ROS 2 (bag folder, .db3, .mcap) recording, configured from the command line:
#   fusion-arch dataset=rosbag dataset.path=~/bags/run3.bag dataset.odometry_topic=/odom \
#     dataset.imu_topic=/imu/data dataset.track_width_m=0.55 dataset.navsat_topic=/fix \
#     dataset.compass_from_imu_orientation=true dataset.imu_mount_yaw_pitch_roll_deg=[90,0,180] \
#     scheme=indirect_feedback metrics.align=se2 output.trajectories=tum
# Every field below can be set that way. Nothing here describes a particular robot: path,
# odometry_topic and track_width_m have no default and must be given. Topics that are null are
# not read. fusion_arch/io/rosbag.py documents what each role reads and in which frame.
name: rosbag   # the results' scenario key; name your log: dataset.name=husky_run3
_target_: fusion_arch.io.load_rosbag
path: null                       # required: the bag file or ROS 2 bag folder
odometry_topic: null             # required: nav_msgs/Odometry (wheel/controller odometry twist)
imu_topic: null                  # sensor_msgs/Imu: gyro z and accelerometer x, y
magnetometer_topic: null         # sensor_msgs/MagneticField [T]
navsat_topic: null               # sensor_msgs/NavSatFix: reference, east/north at the first valid fix
reference_topic: null            # nav_msgs/Odometry, geometry_msgs/PoseStamped or PoseWithCovarianceStamped
reference_file: null             # TUM (t x y z qx qy qz qw) or CSV (t, x, y[, yaw, cov_xx, cov_xy, cov_yy]) file
reference_file_format: null      # tum | csv; null: from the extension (.tum/.txt, .csv)
reference_frame: external        # external | odometry (the reference starts at the log's initial pose)
track_width_m: null              # required: nominal wheel separation [m]
imu_mount_yaw_pitch_roll_deg: [0.0, 0.0, 0.0]   # static transform base -> imu [deg]
magnetometer_mount_yaw_pitch_roll_deg: null     # base -> magnetometer [deg]; null: the IMU's mount
compass_from_imu_orientation: false  # true: the IMU's orientation yaw is the compass stream (an AHRS yaw, not a raw compass)
initial_heading_from_imu_orientation: true  # start at the IMU orientation's yaw (its world frame, REP 145); false: at 0
gravity_m_per_s2: 9.80665
start_s: null                    # crop [s] relative to the first sensor stamp
end_s: null
