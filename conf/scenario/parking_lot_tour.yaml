# Parking-lot tour (≈ 10 min, ≈ 330 m): the kind of outdoor log issue 9's held-out Husky recording
# is — a skid-steer robot driving laps of a car park at 0.6 m/s with GPS as the only reference.
# Closed-loop pure pursuit (Coulter 1992) round the lot (60 m × 24 m) twice, the second lap down the
# middle lane between two rows of parked cars, with a 60 s wait beside a van. Parked cars are
# magnetic dipoles (induced plus permanent magnetisation; moments of a few hundred A·m², the order
# vehicle-detection magnetometry measures: Lenz & Edelstein 2006, IEEE Sensors J. 6(3); Cheung &
# Varaiya 2007). Passing them at 1.5–2.5 m deflects the magnetic heading by 10–40°; an AHRS
# heading (sensors=ugv_wheel_controller_ahrs) follows it with its time constant, so the wait
# beside the van deflects it for a minute.
_target_: fusion_arch.scenarios.base.Scenario
_convert_: all
name: parking_lot_tour
description: "two laps of a car park past rows of parked cars, a minute's wait beside a van"
start_x_m: 0.0
start_y_m: 0.0
start_yaw_deg: 0.0
nominal_track_width_m: 0.55
truth_rate_hz: 1000
max_accel_mps2: 0.5
max_angular_accel_radps2: 1.0
primitives:
  - {type: stop, duration_s: 5.0}
  - type: waypoints      # lap 1: the perimeter, cars along the south and north edges
    points: [[60.0, 0.0], [60.0, 24.0], [0.0, 24.0], [0.0, 0.0]]
    speed_mps: 0.6
    lookahead_m: 1.5
    goal_tolerance_m: 0.3
    turn_rate_deg_s: 30.0
  - type: waypoints      # lap 2: down the middle lane, between the two inner rows
    points: [[10.0, 12.0], [38.0, 12.0]]
    speed_mps: 0.6
    lookahead_m: 1.5
    goal_tolerance_m: 0.3
    turn_rate_deg_s: 30.0
  - {type: stop, duration_s: 60.0}   # waiting beside the van at (37.8, 13.4)
  - type: waypoints
    points: [[55.0, 12.0], [55.0, 0.0], [30.0, 0.0], [0.0, 0.0]]
    speed_mps: 0.6
    lookahead_m: 1.5
    goal_tolerance_m: 0.3
    turn_rate_deg_s: 30.0
  - {type: stop, duration_s: 5.0}
magnetic_environment:
  _target_: fusion_arch.scenarios.magnetic.MagneticEnvironment
  field_strength_T: 49.0e-6
  inclination_deg: 66.0
  declination_deg: 2.5
  sensor_height_m: 0.40
  dipoles:
    # south edge, cars nose-in at y = -2.2 (x 12 … 32)
    - {position_m: [12.0, -2.2, 0.5], moment_Am2: [192.0, -128.0, -250.0]}
    - {position_m: [17.0, -2.2, 0.5], moment_Am2: [-144.0, 96.0, -220.0]}
    - {position_m: [22.0, -2.2, 0.5], moment_Am2: [240.0, 64.0, -300.0]}
    - {position_m: [27.0, -2.2, 0.5], moment_Am2: [96.0, -192.0, -200.0]}
    - {position_m: [32.0, -2.2, 0.5], moment_Am2: [-224.0, -96.0, -260.0]}
    # north edge at y = 26.2 (x 40 … 20)
    - {position_m: [40.0, 26.2, 0.5], moment_Am2: [160.0, 144.0, -240.0]}
    - {position_m: [30.0, 26.2, 0.5], moment_Am2: [-176.0, 112.0, -280.0]}
    - {position_m: [20.0, 26.2, 0.5], moment_Am2: [128.0, -160.0, -220.0]}
    # middle lane, rows at y = 10.0 and y = 14.0 (x 14 … 34)
    - {position_m: [14.0, 10.0, 0.5], moment_Am2: [208.0, 80.0, -260.0]}
    - {position_m: [20.0, 14.0, 0.5], moment_Am2: [-192.0, -144.0, -240.0]}
    - {position_m: [26.0, 10.0, 0.5], moment_Am2: [144.0, -208.0, -300.0]}
    - {position_m: [32.0, 14.0, 0.5], moment_Am2: [-128.0, 176.0, -230.0]}
    # the van the robot waits beside: a larger moment 1.4 m from the lane
    - {position_m: [37.8, 13.4, 0.7], moment_Am2: [-700.0, 500.0, -600.0]}
