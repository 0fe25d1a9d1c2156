# A simple pendulum: a slender rod (1 kg, 0.5 m) hinged at its top end to the ground about the
# world y axis, released from rest 0.5 rad from the vertical. Format: config/models/README.md.
#
# Initial pose: rotation 0.5 rad about +y; the CoM hangs 0.25 m from the pivot along -z_body, so
# r0 = R_y(0.5) (0, 0, -0.25) = (-0.25 sin 0.5, 0, -0.25 cos 0.5), and the pivot (0, 0, 0.25) in
# the rod frame lands on the world origin.
model:
  name: pendulum
  gravity: [0, 0, -9.81]
  baumgarte: {alpha: 10, beta: 10}
  regularization: 1e-10
  drift_warn: 1e-3

integrator:
  table: zonneveld_5_3_4
  stages: auto
  dt: 0.001
  substeps: auto
  safety: 0.8
  rtol: 1e-8
  atol: 1e-10

bodies:
  - name: rod
    mass: 1.0
    inertia: [0.0208333, 0.0208333, 5.0e-5]   # m L^2 / 12 about x and y; thin about z
    position: [-0.11985638, 0, -0.21939564]
    orientation: {axis: [0, 1, 0], angle: 0.5}

joints:
  - name: pivot
    type: revolute
    bodies: [ground, rod]
    point_i: [0, 0, 0]          # world
    point_j: [0, 0, 0.25]       # top end of the rod, rod frame
    axis_i: [0, 1, 0]
    axis_j: [0, 1, 0]
