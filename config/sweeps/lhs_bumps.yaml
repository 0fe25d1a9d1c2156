# The ten bumps over a Latin hypercube of the bushings' stiffness and damping, the speed and the
# variant (docs/sweeps.md): 12 points, seeded, so every host (and every Slurm task) draws the
# same design. Two substeps per tick keep the stiff, lightly damped corner stable.
sweep:
  name: lhs_bumps
  scenario: ../scenarios/bumps_90.yaml
  duration: 1.5
  design: lhs
  points: 12
  seed: 2009
  parameters:
    bushing_stiffness_scale: {min: 0.5, max: 2, spacing: log}
    damping_scale: {min: 0.5, max: 2}
    speed_kmh: {min: 60, max: 120}
    variant: [bushing, compliant]
    substeps: 2
  outputs:
    - peaks.vertical_displacement
    - peaks.roll_acceleration
    - peaks.max_wheel_load
    - bushings.rb1_l.radial
    - bushings.rb3_l.radial
    - warnings
