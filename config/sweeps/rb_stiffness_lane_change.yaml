# How stiff do RB1-RB3 and the top mounts have to be? The paper's 90 km/h lane change with the
# bushings' laws scaled from a quarter to four times the paper's, at three damping levels
# (docs/sweeps.md). 15 points, about 1 s each.
sweep:
  name: rb_stiffness_lane_change
  scenario: ../scenarios/lane_change_90.yaml
  design: grid
  parameters:
    bushing_stiffness_scale: {min: 0.25, max: 4, n: 5, spacing: log}
    damping_scale: [0.5, 1, 2]
    variant: bushing
  outputs:
    - peaks.lateral_acceleration
    - peaks.roll
    - peaks.roll_acceleration
    - peaks.yaw_rate
    - bushings.rb1_l.radial
    - bushings.rb3_l.angular
    - warnings
