# Straight running at 90 km/h with the paper's 15 N m per front wheel for 0.6 s.
scenario:
  name: straight
  vehicle: ../../../config/vehicles/paper_car.yaml
  road: ../../../config/roads/flat.yaml
  inputs: ../../../config/inputs/straight_traction.csv
  speed_kmh: 90
  duration: 0.6
  settle: 0.5
