# Baseline: odometry + gyro — encoder speed, heading integrated from the gyro on every step (the
# gyrodometry scheme with threshold 0); gyro bias from the still steps of the first seconds.
# What wheel odometry fused with an IMU yaw rate gives a ROS user, and issue 9's baseline.
_target_: fusion_arch.schemes.gyrodometry.Gyrodometry
name: odometry_gyro
threshold_deg_per_s: 0.0   # 0: the gyro heading on every step
calibration_s: 10.0        # still steps within the first 10 s give the gyro bias [s]
