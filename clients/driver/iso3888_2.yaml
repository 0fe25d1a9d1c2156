# ISO 3888-2 obstacle-avoidance track (tech-reference e.1, paper-data M3) for rtbush-driver,
# driven on config/roads/flat.yaml. Vehicle width b = 1.6 m. Sections: start x0 and length along
# the track (m), lane width, lateral centre; the entry lane centre is y = 0, the side lane is
# offset to +y (a left swerve). Cones stand on both edges of every section, at both ends and at
# most cone_spacing apart. The car starts `approach` m before x = 0 (its CoM on y = 0); the run
# ends `run_out` m past the last section.
track:
  name: iso3888-2
  vehicle_width: 1.6
  approach: 30.0
  run_out: 5.0
  cone_spacing: 3.0
  sections:
    - {name: entry, x0: 0.0, length: 12.0, width: 2.01, y_center: 0.0}      # 1.1 b + 0.25
    - {name: side, x0: 25.5, length: 11.0, width: 2.60, y_center: 3.305}     # b + 1; w1/2 + 1 + w2/2
    - {name: exit, x0: 49.0, length: 12.0, width: 2.33, y_center: 0.16}      # 1.3 b + 0.25, shared outer edge
