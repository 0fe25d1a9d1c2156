# The paper's small family car (paper_car.yaml, same bodies, joints, forces and variants) with a
# steering system (issue 15; docs/vehicle.md "Steering system", assumptions S1-S12): the tie rods
# end on a rack body that slides on a translational joint in the chassis, and the `steering:`
# section adds the hand wheel, the torsion bar (a spring of the multibody from the hand-wheel
# angle's driven end to the rack), the EPS assist, friction and damping. The rack force is the
# tie rods' constraint force on the rack. Derived from paper_car.yaml: keep the two in step
# (only the rack body, its joint, the tie rods and the steering section differ).
#
# Variants ideal and bushing (the tie rods are ideal distance joints on the rack) and compliant
# (its TSDA tie rods, steering.rack.tie_rod_springs, carry the rack force).
model:
  name: eps_car
  gravity: [0, 0, -9.81]
  baumgarte: {alpha: 20, beta: 20}  # M18 says 10; 20 keeps the ideal model's drift < 1 mm at 1 ms (rkc2)
  refine: false  # as paper_car.yaml: the ideal variant's solve without its refinement step (PF1)

variants:
  names: [ideal, bushing, compliant]
  default: bushing

integrator:
  table: rkc2
  stages: auto
  # At least 3 stages (only the ideal variant is below: its spectral radius at the start, 1556
  # 1/s, gives 2). With 2 (real stability interval 2.0 at 1 ms) the ideal car drifted 95 mm
  # laterally in 10 s of the 90 km/h lane change from the reference integrator; with 3 (interval
  # 5.2) 2.5 mm, at one right-hand side more per tick (2026-12-13).
  min_stages: 3
  dt: 0.001
  substeps: 1
  # Not the bushing variant on mrkc2, unlike paper_car.yaml (issue 18; docs/performance.md "The
  # bushing variant on mrkc2 by default"): on this car's eps_weave_100 it is 5.7 % fewer
  # instructions a tick than rkc2 over ticks 100-5100 (1124.0k against 1192.3k, callgrind) but
  # 8.7 % more over ticks 100-1100 (a slow-stage raise to 6 in the weave's first second), and
  # 1.80 mm against 1.54 mm of lateral deviation from the reference over 11 s: rkc2 stays.

# Driver inputs: steering-wheel angle (rad, positive turns left), drive torque (N m at the
# differential, split equally by the open differential), brake demand (0..1).
inputs: [steer, drive_torque, brake]

mirror: {from: _l, to: _r}

laws:
  # Revolute bushings RB1, RB2 (M10, M12): finite-length stiffnesses of the default bush
  # (a = 10 mm, b = 25 mm, L = 45 mm, G = 1.05 MPa), b = 0.01 s radial and axial, 0 angular.
  - {name: rb_radial, type: linear, k: 1.5e6, damping: {b: 0.01}}
  - {name: rb_axial, type: linear, k: 3.0e5, damping: {b: 0.01}}
  - {name: rb_tilt, type: linear, k: 210}
  # RB3, the trailing-arm pivot (docs/validation.md V1-V4), is no longer the front arm's small
  # bush: the paper's trailing arm stands alone for half of a twist-beam axle, and its pivot
  # carries the whole arm: about 400 N m of camber moment from the wheel load's 0.16 m lateral
  # offset, and the side force with the damper eye as a fulcrum 0.2 m behind. On the M10 bush
  # (axial 3.0e5 N/m, tilt 210 N m/rad) the rear wheels toed out 2.15 deg each under the car's
  # own weight and straight running was unstable above 40 km/h. RB3 is now a pair of bonded
  # bushes of the trailing-arm size, a = 14 mm, b = 32 mm, L = 70 mm (64 mm outside diameter),
  # on the pivot axis 0.40 m apart, as the equivalent single bushing at their midpoint:
  #   rtbush-bushing --inner 0.014 --outer 0.032 --length 0.070 --pair 0.40 --name rb3
  # K_radial 6.99e6 N/m, K_axial 1.07e6 N/m, K_tilt 2.82e5 N m/rad (the pair's radial rubber at
  # the 0.20 m lever: 2 K_r (S/2)^2), b = 0.01 s on all three (the tilt is radial rubber).
  - name: rb3_radial
    type: pchip
    table: [[0, 0], [0.000225, 1572.96077], [0.00045, 3145.96943], [0.000675, 4719.07386],
            [0.0009, 6292.32192], [0.001125, 7865.76149], [0.00135, 9439.44041], [0.001575, 11013.4065],
            [0.0018, 12587.7076], [0.002025, 14162.3914], [0.00225, 15737.5058], [0.002475, 17313.0984],
            [0.0027, 18889.2169], [0.002925, 20465.909], [0.00315, 22043.2222], [0.003375, 23621.2041],
            [0.0036, 25199.9022], [0.003825, 26779.3639], [0.00405, 28359.6366], [0.004275, 29940.7676],
            [0.0045, 31522.8042], [0.004725, 33105.7936], [0.00495, 34689.7828], [0.005175, 36274.8188],
            [0.0054, 37860.9487], [0.005625, 39448.2192], [0.00585, 41036.6772], [0.006075, 42626.3693],
            [0.0063, 44217.342], [0.006525, 45809.642], [0.00675, 47403.3154], [0.006975, 48998.4087],
            [0.0072, 50594.9679], [0.007425, 52193.0391], [0.00765, 53792.6682], [0.007875, 55393.901],
            [0.0081, 56996.7832], [0.008325, 58601.3603], [0.00855, 60207.6777], [0.008775, 61815.7806],
            [0.009, 63425.7143]]
    damping: {b: 0.01}
  - name: rb3_axial
    type: pchip
    table: [[0, 0], [0.000225, 239.685015], [0.00045, 479.378662], [0.000675, 719.08957],
            [0.0009, 958.826366], [0.001125, 1198.59767], [0.00135, 1438.4121], [0.001575, 1678.27826],
            [0.0018, 1918.20476], [0.002025, 2158.20016], [0.00225, 2398.27305], [0.002475, 2638.43199],
            [0.0027, 2878.68552], [0.002925, 3119.04215], [0.00315, 3359.5104], [0.003375, 3600.09876],
            [0.0036, 3840.81567], [0.003825, 4081.66958], [0.00405, 4322.66891], [0.004275, 4563.82203],
            [0.0045, 4805.13732], [0.004725, 5046.62308], [0.00495, 5288.28763], [0.005175, 5530.13923],
            [0.0054, 5772.1861], [0.005625, 6014.43646], [0.00585, 6256.89845], [0.006075, 6499.58021],
            [0.0063, 6742.48981], [0.006525, 6985.63531], [0.00675, 7229.02471], [0.006975, 7472.66597],
            [0.0072, 7716.56702], [0.007425, 7960.73572], [0.00765, 8205.17992], [0.007875, 8449.9074],
            [0.0081, 8694.9259], [0.008325, 8940.2431], [0.00855, 9185.86666], [0.008775, 9431.80416],
            [0.009, 9678.06315]]
    damping: {b: 0.01}
  - name: rb3_tilt
    type: pchip
    table: [[0, 0], [0.001125, 317.183113], [0.00225, 634.375796], [0.003375, 951.587622],
            [0.0045, 1268.82816], [0.005625, 1586.10697], [0.00675, 1903.43362], [0.007875, 2220.81768],
            [0.009, 2538.26869], [0.010125, 2855.79621], [0.01125, 3173.40978], [0.012375, 3491.11894],
            [0.0135, 3808.93322], [0.014625, 4126.86213], [0.01575, 4444.91521], [0.016875, 4763.10194],
            [0.018, 5081.43182], [0.019125, 5399.91433], [0.02025, 5718.55895], [0.021375, 6037.37512],
            [0.0225, 6356.3723], [0.023625, 6675.55991], [0.02475, 6994.94737], [0.025875, 7314.54407],
            [0.027, 7634.35941], [0.028125, 7954.40274], [0.02925, 8274.68341], [0.030375, 8595.21076],
            [0.0315, 8915.99408], [0.032625, 9237.04268], [0.03375, 9558.36582], [0.034875, 9879.97274],
            [0.036, 10201.8727], [0.037125, 10524.0748], [0.03825, 10846.5884], [0.039375, 11169.4225],
            [0.0405, 11492.5862], [0.041625, 11816.0888], [0.04275, 12139.9391], [0.043875, 12464.1464],
            [0.045, 12788.7196]]
    damping: {b: 0.01}
  # Strut top mount (spherical bushing, M10): 1e6 N/m isotropic, b = 0 (A6).
  - {name: top_mount, type: linear, k: 1.0e6}
  # Stiff laws of the compliant variant: 'ideal' joints made compliant. b = 0.0005 s keeps every
  # mode overdamped (real eigenvalues), which a stabilized explicit step needs.
  - {name: stiff_radial, type: linear, k: 2.0e7, damping: {b: 0.0005}}
  - {name: stiff_axial, type: linear, k: 2.0e7, damping: {b: 0.0005}}
  - {name: stiff_tilt, type: linear, k: 2.0e5, damping: {b: 0.0005}}
  # The rear damper eyes' tilt (joints 9 and 11) in two parts. The bushing's tilt law is
  # isotropic, and its two directions do different things. About the damper body's own axis
  # (body x, I = 0.001 kg m^2) nothing else holds the damper bodies (11, 12): with stiff_tilt
  # their spin was the variant's fastest mode, an overdamped pair at ~ -c/I = -1.08e5 1/s
  # (15 rkc2 stages at 1 ms). About the body's z axis (normal to the damper axis and to the eye
  # axis) the tilt holds the trailing arm's toe (RB3's tilt is 210 N m/rad): a lower isotropic
  # k is no stand-in (1e5 / 2e4 move the lateral peak from 5.61 m to 12.4 / 21.6 m; at 2e4 the
  # reference integrator gives the same 21.6 m). Lower damping alone does not work either: the
  # spin's slow root turns complex and leaves rkc2's thin stability strip (b = 0.00022 s at
  # x1: -4.6e3 +- 1.8e3i; b = 0.00025 s at --stiff-scale 0.1: -3.0e3 +- 3.5e3i, settling
  # fails). So the eyes' tilt law is soft (stiff_tilt_eye: the stiff_tilt law at x0.1; the
  # spin's modes are then real, -3.5e4 1/s and slower), and the rsda forces eye_tilt_z_* give
  # back the rest of stiff_tilt about body z (1.8e5 N m/rad and its b = 0.0005 s damping, also
  # stiff_* laws: --stiff-scale scales them). Spectral radius -1.08e5 -> -4.65e4 1/s (the
  # front arm on RB1/RB2 and the ball joint is then the fastest mode), 15 -> 10 stages; every
  # eigenvalue of the full Jacobian at the settled lane_change_90 state inside the stability
  # region at x0.1, x1 and x10 (2026-12-13); lateral peak at x1 5.6095 -> 5.6102 m.
  - {name: stiff_tilt_eye, type: linear, k: 2.0e4, damping: {b: 0.0005}}
  - {name: stiff_tilt_eye_z, type: linear, k: 1.8e5}
  - {name: stiff_tilt_eye_z_damping, type: linear, k: 90}  # N m s/rad: b = 0.0005 s of 1.8e5

bodies:
  - {name: chassis, mass: 1070, inertia: [1000, 2130, 2200], position: [0, 0, 0]}
  # The steering rack (S6): 20 kg equivalent (the rack 4 kg, the pinion, lower column and the
  # EPS motor reflected), on the chassis rack line between the paper's tie-rod inner points.
  # Its mass is taken from the chassis (1090 - 20 = 1070 kg) so that the car weighs the same.
  - {name: rack, mass: 20, inertia: [0.8, 0.01, 0.8], position: [0.858, 0.0, -0.120]}
  - name: arm_l                     # 2: front lower control arm
    mass: 1.976
    inertia: [0.022, 0.010, 0.029]
    position: [0.9815, -0.4791, -0.2538]
    mirror: true
  - name: knuckle_l                 # 3: knuckle with the lower strut tube
    mass: 8.897
    inertia: [0.158, 0.155, 0.048]
    position: [1.0092, -0.6138, -0.1071]
    orientation: {e: [-0.0443, -0.0436, -0.0019]}
    mirror: true
  - name: strut_l                   # 4: upper strut (piston rod)
    mass: 3.382
    inertia: [0.030, 0.030, 0.008]
    position: [0.9470, -0.5080, 0.2757]
    orientation: {e: [-0.0443, -0.0436, -0.0019]}
    mirror: true
  - name: wheel_front_l             # 5
    mass: 19.229
    inertia: [0.301, 0.496, 0.301]
    position: [0.9879, -0.7042, -0.1974]
    mirror: true
  - name: rear_arm_l                # 10: trailing arm
    mass: 10.286
    inertia: [0.277, 0.155, 0.429]
    position: [-1.2587, -0.4906, -0.1161]
    orientation: {e: [0.0, -0.1736, 0.0]}
    mirror: true
  - name: damper_bottom_l           # 11
    mass: 2.640
    inertia: [0.001, 0.011, 0.011]
    position: [-1.3907, -0.5141, -0.1070]
    orientation: {e: [0.0, -0.4695, 0.0]}
    mirror: true
  - name: damper_top_l              # 12
    mass: 2.174
    inertia: [0.001, 0.016, 0.016]
    position: [-1.2765, -0.5141, 0.0624]
    orientation: {e: [0.0, -0.4695, 0.0]}
    mirror: true
  - name: wheel_rear_l              # 13
    mass: 25.638
    inertia: [0.324, 0.522, 0.324]
    position: [-1.4821, -0.6937, -0.1974]
    mirror: true

joints:
  # 1: strut top mount, chassis - upper strut. A spherical bushing in the bushing variant.
  - name: top_mount_l
    type: spherical
    bodies: [chassis, strut_l]
    point_i: [0.9363, -0.4970, 0.3980]
    point_j: [0.0, 0.0, 0.1233]
    models: {bushing: bushing, compliant: bushing}
    laws: {radial: top_mount}
    mirror: true
  # 3: lower ball joint, arm - knuckle
  - name: ball_joint_l
    type: spherical
    bodies: [arm_l, knuckle_l]
    point_i: [0.0140, -0.1589, -0.0307]
    point_j: [-0.0291, -0.0086, -0.1770]
    models: {compliant: bushing}
    laws: {radial: stiff_radial}
    mirror: true
  # 5: lower-arm pivot axis on the chassis (A3-corrected arm side). Ideal: one revolute.
  - name: arm_pivot_l
    variants: [ideal]
    type: revolute
    bodies: [chassis, arm_l]
    point_i: [0.8628, -0.3423, -0.2200]
    q_i: [1.0938, -0.3423, -0.2200]
    point_j: [-0.1187, 0.1368, 0.0338]
    q_j: [0.1123, 0.1368, 0.0338]
    mirror: true
  # 5 as two revolute bushings RB1 (P, rear pivot: default of A7) and RB2 (Q, front pivot).
  - name: rb1_l
    variants: [bushing, compliant]
    type: revolute
    model: bushing
    bodies: [chassis, arm_l]
    point_i: [0.8628, -0.3423, -0.2200]
    point_j: [-0.1187, 0.1368, 0.0338]
    axis_i: [1, 0, 0]
    axis_j: [1, 0, 0]
    laws: {radial: rb_radial, axial: rb_axial, tilt: rb_tilt}
    mirror: true
  - name: rb2_l
    variants: [bushing, compliant]
    type: revolute
    model: bushing
    bodies: [chassis, arm_l]
    point_i: [1.0938, -0.3423, -0.2200]
    point_j: [0.1123, 0.1368, 0.0338]
    axis_i: [1, 0, 0]
    axis_j: [1, 0, 0]
    laws: {radial: rb_radial, axial: rb_axial, tilt: rb_tilt}
    mirror: true
  # 7: front wheel bearing
  - name: hub_front_l
    type: revolute
    bodies: [knuckle_l, wheel_front_l]
    point_i: [-0.0291, -0.0323, -0.0913]
    q_i: [-0.0291, -0.0671, -0.0944]
    point_j: [0.0, 0.0502, 0.0]
    q_j: [0.0, 0.0152, 0.0]
    models: {compliant: bushing}
    laws: {radial: stiff_radial, axial: stiff_axial, tilt: stiff_tilt}
    mirror: true
  # 9: rear damper lower eye, arm - damper body 11
  - name: damper_eye_bottom_l
    type: revolute
    bodies: [rear_arm_l, damper_bottom_l]
    point_i: [-0.1949, 0.0065, 0.0]
    q_i: [-0.1949, -0.0535, 0.0]
    point_j: [-0.0913, 0.0300, 0.0]
    q_j: [-0.0913, -0.0300, 0.0]
    models: {compliant: bushing}
    laws: {radial: stiff_radial, axial: stiff_axial, tilt: stiff_tilt_eye}
    mirror: true
  # 11: rear damper upper eye, chassis - body 12
  - name: damper_eye_top_l
    type: revolute
    bodies: [chassis, damper_top_l]
    point_i: [-1.2181, -0.5441, 0.1489]
    q_i: [-1.2181, -0.4841, 0.1489]
    point_j: [0.1043, -0.0300, 0.0]
    q_j: [0.1043, 0.0300, 0.0]
    models: {compliant: bushing}
    laws: {radial: stiff_radial, axial: stiff_axial, tilt: stiff_tilt_eye}
    mirror: true
  # 13: trailing-arm pivot; RB3 in the bushing variant
  - name: rb3_l
    type: revolute
    bodies: [chassis, rear_arm_l]
    point_i: [-1.1466, -0.5291, -0.0753]
    q_i: [-1.1466, -0.6356, -0.0753]
    point_j: [0.1193, -0.0385, 0.0]
    q_j: [0.1193, -0.1450, 0.0]
    models: {bushing: bushing, compliant: bushing}
    laws: {radial: rb3_radial, axial: rb3_axial, tilt: rb3_tilt}
    mirror: true
  # 15: rear wheel bearing
  - name: hub_rear_l
    type: revolute
    bodies: [rear_arm_l, wheel_rear_l]
    point_i: [-0.2377, -0.2095, 0.0]
    q_i: [-0.2377, -0.1505, 0.0]
    point_j: [0.0, -0.0064, 0.0]
    q_j: [0.0, 0.0526, 0.0]
    models: {compliant: bushing}
    laws: {radial: stiff_radial, axial: stiff_axial, tilt: stiff_tilt}
    mirror: true
  # 17: strut slide, knuckle - upper strut
  - name: strut_slide_l
    type: cylindrical
    bodies: [knuckle_l, strut_l]
    point_i: [-0.0286, 0.0711, 0.2799]
    q_i: [-0.0286, 0.0711, 0.3579]
    point_j: [0.0, 0.0, -0.1147]
    q_j: [0.0, 0.0, -0.0367]
    models: {compliant: bushing}
    laws: {radial: stiff_radial, tilt: stiff_tilt}
    mirror: true
  # 19: rear damper slide
  - name: damper_slide_l
    type: cylindrical
    bodies: [damper_bottom_l, damper_top_l]
    point_i: [0.0412, 0.0, 0.0]
    q_i: [0.1087, 0.0, 0.0]
    point_j: [-0.1632, 0.0, 0.0]
    q_j: [-0.0957, 0.0, 0.0]
    models: {compliant: bushing}
    laws: {radial: stiff_radial, tilt: stiff_tilt}
    mirror: true
  # M1 tie rods: chassis rack point (driven along +y by the rack travel u, the same u on both
  # sides: the rack moves as one piece) to the knuckle. u = gain * steer with gain
  # -0.131/16 m/rad: a 16:1 overall ratio, road-wheel angle ~ u / 0.131 m, and u > 0 steers
  # towards -y (M1), so a positive (left) steering-wheel angle needs u < 0.
  # The rack slides along the chassis y axis (ideal in every variant).
  - name: rack_slide
    type: translational
    bodies: [chassis, rack]
    point_i: [0.858, 0.0, -0.120]
    q_i: [0.858, 0.1, -0.120]
    point_j: [0.0, 0.0, 0.0]
    q_j: [0.0, 0.1, 0.0]
  # M1 tie rods from the rack's ends (the paper's chassis rack points) to the knuckles
  - name: tie_rod_l
    variants: [ideal, bushing]
    type: distance
    bodies: [rack, knuckle_l]
    point_i: [0.0, -0.250, 0.0]
    point_j: [-0.1570, 0.0320, -0.0568]
  - name: tie_rod_r
    variants: [ideal, bushing]
    type: distance
    bodies: [rack, knuckle_r]
    point_i: [0.0, 0.250, 0.0]
    point_j: [-0.1570, -0.0320, -0.0568]

forces:
  # Table 6, spring 1: front coil spring and damper, coaxial with the strut
  - name: front_spring_l
    type: tsda
    bodies: [knuckle_l, strut_l]
    point_i: [-0.029, 0.071, 0.213]
    point_j: [0.0, 0.0, 0.094]
    k: 59190
    c: 7919
    length0: 0.33
    mirror: true
  # Table 6, 3: rear shock absorber between the damper eyes (pure damper)
  - name: rear_damper_l
    type: tsda
    bodies: [damper_bottom_l, damper_top_l]
    point_i: [-0.091, 0.0, 0.0]
    point_j: [0.104, 0.0, 0.0]
    c: 15000
    mirror: true
  # Table 6, 5: the virtual lever spring of the rear torsion bar (A4), as tabulated
  - name: rear_spring_l
    type: tsda
    bodies: [chassis, rear_arm_l]
    point_i: [-0.275, -0.562, 0.455]
    point_j: [1.119, -0.071, 0.0]
    k: 14530
    length0: 0.115
    mirror: true
  # The compliant variant's tie rods (M1: k = 1e7 N/m, c = 1e4 N s/m) with the driven rack point
  - name: tie_rod_spring_l
    variants: [compliant]
    type: tsda
    bodies: [rack, knuckle_l]
    point_i: [0.0, -0.250, 0.0]
    point_j: [-0.1570, 0.0320, -0.0568]
    k: 1.0e7
    c: 1.0e4
  - name: tie_rod_spring_r
    variants: [compliant]
    type: tsda
    bodies: [rack, knuckle_r]
    point_i: [0.0, 0.250, 0.0]
    point_j: [-0.1570, -0.0320, -0.0568]
    k: 1.0e7
    c: 1.0e4
  # The compliant variant's rear damper eyes about the damper body's z axis (see
  # stiff_tilt_eye): the rotation of the eye's other body (the trailing arm at the bottom, the
  # chassis at the top) about that axis, with the eye axis (body y) as reference.
  - name: eye_tilt_z_bottom_l
    variants: [compliant]
    type: rsda
    bodies: [damper_bottom_l, rear_arm_l]
    axis_i: [0, 0, 1]
    axis_j: [0, 0, 1]
    ref_i: [0, 1, 0]
    spring_law: stiff_tilt_eye_z
    damper_law: stiff_tilt_eye_z_damping
    mirror: true
  - name: eye_tilt_z_top_l
    variants: [compliant]
    type: rsda
    bodies: [damper_top_l, chassis]
    axis_i: [0, 0, 1]
    axis_j: [0, 0, 1]
    ref_i: [0, 1, 0]
    spring_law: stiff_tilt_eye_z
    damper_law: stiff_tilt_eye_z_damping
    mirror: true
  # Front-wheel drive through an open differential: each front wheel gets half the torque about
  # its spin axis, the reaction goes to the chassis (M15). Body i is the wheel: a negative
  # actuator turns body i about +axis.
  - name: drive_front_l
    type: rsda
    bodies: [wheel_front_l, chassis]
    axis_i: [0, 1, 0]
    axis_j: [0, 1, 0]
    actuator: -0.5
    drive: {type: input, input: drive_torque}
    mirror: true
  # Brakes on all four wheels: friction torque resisting the wheel's spin relative to its carrier,
  # brake demand 0..1 times the maximum torque, smooth sign over 0.5 rad/s.
  - name: brake_front_l
    type: rsda
    bodies: [knuckle_l, wheel_front_l]
    axis_i: [0, 0.0348, 0.0031]      # the hub axis (joint 7) in the knuckle frame
    axis_j: [0, 1, 0]
    friction: 1500
    friction_speed: 0.5
    drive: {type: input, input: brake}
    mirror: true
  - name: brake_rear_l
    type: rsda
    bodies: [rear_arm_l, wheel_rear_l]
    axis_i: [0, 1, 0]
    axis_j: [0, 1, 0]
    friction: 800
    friction_speed: 0.5
    drive: {type: input, input: brake}
    mirror: true
  # Tires (Table 7, UA reading A5; U0 = 1.0, U1 = 0.8, M6): the wheel centre is the wheel's CoM,
  # the spin axis points to the wheel's left (ISO wheel y axis).
  - name: tire_front_l
    type: tire
    bodies: [wheel_front_l]
    axis_i: [0, 1, 0]
    tire: {model: ua}
    mirror: true
  - name: tire_rear_l
    type: tire
    bodies: [wheel_rear_l]
    axis_i: [0, 1, 0]
    tire: {model: ua}
    mirror: true

# The ground of M4: flat at z = -0.4904 m (tires just touching at the Table 4 poses). Scenarios
# replace it with a road file of config/roads/.
road: {z0: -0.4904}

# The steering system (docs/vehicle.md "Steering system", S1-S12). The `steer` input is the
# hand-wheel angle (rad, left +): in angle mode the driver's, in torque mode the one computed
# from the driver's torque (DRIVER_INPUT.steering_torque, rtbush-drive --steering-torque).
steering:
  mode: angle
  ratio: -0.0081875            # S1: rack m per hand-wheel rad (the paper's 16:1 gain, M1)
  hand_wheel: {inertia: 0.035, damping: 0.05, friction: 0.2, friction_speed: 0.02, lock: 8.0}
  torsion_bar: {stiffness: 115, damping: 0.2}     # S5: 2.0 N m/deg
  rack:
    body: rack
    chassis: chassis
    axis: [0, 1, 0]
    tie_rods: [tie_rod_l, tie_rod_r]
    tie_rod_springs: [tie_rod_spring_l, tie_rod_spring_r]   # the compliant variant's (M1)
    damping: 2000              # S7: N s/m
    friction: 100              # S8: N
    friction_speed: 0.0005
  assist:                      # S9, S10: column EPS, assist at the pinion (N m)
    on: true
    lag: 0.005
    torsion_bar_torque: [0, 0.5, 1, 2, 3, 4, 5, 6, 8]
    curves:
      - {speed_kmh: 0,   assist: [0, 0.5, 2.0, 8.0, 18, 30, 42, 54, 70]}
      - {speed_kmh: 30,  assist: [0, 0.3, 1.2, 5.0, 11, 19, 28, 38, 55]}
      - {speed_kmh: 60,  assist: [0, 0.2, 0.8, 3.5, 8.0, 13, 19, 26, 40]}
      - {speed_kmh: 100, assist: [0, 0.05, 0.25, 1.5, 4.5, 8.5, 13, 19, 31]}
      - {speed_kmh: 150, assist: [0, 0.1, 0.4, 2.0, 4.5, 8.0, 12, 17, 27]}
