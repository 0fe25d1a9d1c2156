# The paper's quick lane change at 60 km/h (Figs. 20-25, M2, M15; M20: 3.0 s).
scenario:
  name: lane_change_60
  vehicle: ../vehicles/paper_car.yaml
  road: ../roads/flat.yaml
  inputs: ../inputs/lane_change_60.csv
  speed_kmh: 60
  duration: 3.0
  settle: 1.0
