# test_web_road: a road with every feature the cockpit draws from a YAML road description: a
# PCHIP height profile, a half-sine bump, a bump across the whole width and a pothole.
road:
  z0: -0.4904
  mu_scale: 0.9
  profile: [[-10, 0.0], [20, 0.05], [45, 0.02], [80, 0.3], [120, 0.3], [150, -0.1]]
  bumps:
    - {shape: half_sine, x0: 12.0, length: 2.0, height: 0.08, y_center: 0.7, width: 0.5}
    - {x0: 30.0, length: 0.8, height: 0.05}
    - {x0: 55.0, length: 1.5, height: -0.06, y_center: -0.7, width: 1.0}
