road:
  z0: -0.4904
  bumps:
    - {x0: 3.0, length: -1.0, height: 0.05}
