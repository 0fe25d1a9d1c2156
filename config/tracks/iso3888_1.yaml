# ISO 3888-1 double lane change track (tech-reference e.2, Chrono's layout) for rtbush-driver,
# driven on config/roads/flat.yaml. Vehicle width b = 1.6 m. Sections: start x0 and length (m),
# lane width, lateral centre (y = 0: the centre of lane 1; the change is to +y, to the left).
# Lane 3: its near edge 3.5 m from the centre line of lane 1 (Chrono), so y_center = 3.5 + w3/2;
# check against the standard's figure (other readings put the 3.5 m between same-side edges,
# which gives 3.58). Lane 5 shares lane 1's outer (-y) edge, as in the ISO 3888-2 file.
track:
  name: iso3888-1
  vehicle_width: 1.6
  approach: 30.0
  run_out: 5.0
  cone_spacing: 5.0
  sections:
    - {name: lane1, x0: 0.0, length: 15.0, width: 2.01, y_center: 0.0}      # 1.1 b + 0.25
    - {name: lane3, x0: 45.0, length: 25.0, width: 2.17, y_center: 4.585}   # 1.2 b + 0.25, after a 30 m transition
    - {name: lane5, x0: 95.0, length: 15.0, width: 2.33, y_center: 0.16}    # 1.3 b + 0.25, after a 25 m transition
