# The paper's ten 0.1 m bumps (paper-data M5): 1 - cos profile, L_b = 1.0 m, starts at
# x_k = 6.74 + 1.25 k m, alternating tracks (k even under the y < 0 wheels at y = -0.70 m, k odd
# under the y > 0 wheels), each 0.6 m wide, on the M4 ground.
road:
  z0: -0.4904
  paper_bumps: true
