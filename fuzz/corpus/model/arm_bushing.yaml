# A MacPherson-style lower control arm of the paper's car on its two revolute bushings
# (RB1/RB2 at joint 5, paper-data M10/M12 defaults), carrying a corner mass through a
# spherical ball joint, sprung by a coil spring-damper. The "chassis" is fixed (ground).
# A 1 - cos road bump is applied as a vertical point load on the corner mass.
# This is the stiff sub-problem of the paper's bushing car: a 2 kg arm on 1.5e6 N/m bushings
# with b = 0.01 s damping gives real eigenvalues near -1e4 1/s.
model:
  name: arm_bushing
  gravity: [0, 0, -9.81]
  baumgarte: {alpha: 10, beta: 10}

integrator:
  table: rkc2
  stages: auto
  dt: 0.001
  substeps: 1

laws:
  - name: rb_radial            # finite-length radial stiffness, M10
    type: linear
    k: 1.5e6
    damping: {b: 0.01}
  - name: rb_axial
    type: linear
    k: 3.0e5
    damping: {b: 0.01}
  - name: rb_tilt              # conical (tilt) stiffness, A8/M10
    type: linear
    k: 210
  - name: bump_stop            # progressive: soft first, hard after 20 mm (pchip table)
    type: pchip
    table: [[0.0, 0.0], [0.02, 200.0], [0.04, 2000.0], [0.06, 8000.0]]

bodies:
  - name: arm
    mass: 1.976
    inertia: [0.022, 0.010, 0.029]
    position: [0.9815, -0.4791, -0.2538]
  - name: corner               # knuckle + wheel lumped
    mass: 28.126
    inertia: [0.459, 0.651, 0.349]
    position: [0.9955, -0.6380, -0.2845]

joints:
  - name: rb1                  # front pivot of joint 5 (A3-corrected: on the x axis line)
    type: revolute
    model: bushing
    bodies: [ground, arm]
    point_i: [0.8628, -0.3423, -0.2200]
    point_j: [-0.1187, 0.1368, 0.0338]
    axis_i: [1, 0, 0]
    axis_j: [1, 0, 0]
    laws: {radial: rb_radial, axial: rb_axial, tilt: rb_tilt}
  - name: rb2                  # rear pivot of joint 5
    type: revolute
    model: bushing
    bodies: [ground, arm]
    point_i: [1.0938, -0.3423, -0.2200]
    point_j: [0.1123, 0.1368, 0.0338]
    axis_i: [1, 0, 0]
    axis_j: [1, 0, 0]
    laws: {radial: rb_radial, axial: rb_axial, tilt: rb_tilt}
  - name: ball_joint
    type: spherical
    model: ideal
    bodies: [arm, corner]
    point_i: [0.0140, -0.1589, -0.0307]
    point_j: [0.0000, 0.0000, 0.0000]

forces:
  - name: coil                 # spring 1 of Table 6 (stiffness and damping), vertical here
    type: tsda
    bodies: [ground, corner]
    point_i: [0.9955, -0.6380, 0.0455]
    point_j: [0.0, 0.0, 0.0]
    k: 59190
    c: 7919
    length0: 0.3800
    spring_law: bump_stop
  - name: road                 # tire force: static share + a bump, scaled by the drive
    type: point
    bodies: [corner]
    point_i: [0, 0, 0]
    force: [0, 0, 1]
    frame: world
    drive: {type: sine, value: 2800, amplitude: 1500, omega: 31.4159, phase: -1.5708}
