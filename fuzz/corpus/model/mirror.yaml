# Left-side elements mirrored to the right, with shared and inline laws (tests/test_load.c).
# Numbers are loosely the paper's front suspension; only the loader's arithmetic is tested.
mirror: {from: _l, to: _r}
inputs: [rack]

laws:
  - name: radial_rb
    type: linear
    k: 1.5e6
    damping: {b: 0.01}
  - name: tilt_rb
    type: pchip
    table: [[0, 0], [0.01, 2.1], [0.05, 14.0]]
    clearance: 0.001
  - name: stop
    type: polynomial
    coef: [0, 1e5, -2.5e6]
    damping: {c: 120}

bodies:
  - name: chassis
    mass: 1090
    inertia: [1000, 2130, 2200]
    velocity: [25, 0, 0]
  - name: knuckle_l
    mass: 8.897
    inertia: [0.158, 0.155, 0.048, 0.001, 0.002, 0.003]
    position: [1.0092, -0.6138, -0.1071]
    orientation: {e: [-0.0443, -0.0436, -0.0019]}
    velocity: [25, 0.5, -0.2]
    angular_velocity: [0.1, 0.2, 0.3]
    mirror: true
  - name: arm_l
    mass: 1.976
    inertia: [0.022, 0.010, 0.029]
    position: [0.9815, -0.4791, -0.2538]
    mirror: true

joints:
  - name: j5_l
    type: revolute
    model: bushing
    bodies: [chassis, arm_l]
    point_i: [0.8628, -0.3423, -0.2200]
    q_i: [1.0938, -0.3423, -0.2200]
    point_j: [-0.1187, 0.1368, 0.0]
    q_j: [0.1123, 0.1368, 0.0]
    ref_i: [0, 0.2, 1]
    laws:
      radial: radial_rb
      axial: {type: linear, k: 3.0e5, damping: {b: 0.01}}
      tilt: tilt_rb
    mirror: true
  - name: kingpin_l
    type: revolute
    bodies: [chassis, knuckle_l]
    point_i: [0.9955, -0.6380, -0.2845]
    point_j: [-0.0291, -0.0086, -0.1770]
    axis_i: [0, 0, 2]
    axis_j: [0, 0, 1]
    drive: {target: angle, type: sine, value: 0.01, amplitude: 0.1, omega: 5, phase: 0.2}
    mirror: true
  - name: tierod_l
    type: distance
    bodies: [chassis, knuckle_l]
    point_i: [0.858, -0.250, -0.120]
    point_j: [-0.1570, 0.0320, -0.0568]
    drive: {target: point, direction: [0, 3, 0], type: input, input: rack}
    mirror: true

forces:
  - name: spring1_l
    type: tsda
    bodies: [knuckle_l, chassis]
    point_i: [-0.029, 0.071, 0.213]
    point_j: [0.9363, -0.4970, 0.3980]
    k: 59190
    c: 7919
    length0: 0.33
    damper_law: stop
    mirror: true
  - name: bar_l
    type: rsda
    bodies: [chassis, arm_l]
    axis_i: [1, 0, 0]
    axis_j: [1, 0, 0]
    ref_i: [0, 0, 1]
    ref_j: [0, 0, 1]
    k: 2000
    angle0: 0.05
    actuator: 3
    spring_law: {type: pwl, table: [[-0.1, -50], [0, 0], [0.1, 80]]}
    drive: {type: ramp, value: 1, rate: -2}
    mirror: true
  - name: traction_l
    type: point
    bodies: [knuckle_l]
    point_i: [0.01, -0.02, 0.03]
    force: [3, 4, 5]
    torque: [1, 15, 2]
    frame: body
    mirror: true
  - name: chassis_load
    type: point
    bodies: [chassis]
    force: [0, 0, -100]
