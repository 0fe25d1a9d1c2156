# The paper's quick lane change at 90 km/h (Figs. 20-25, M2, M15; M20: 3.0 s).
scenario:
  name: lane_change_90
  vehicle: ../vehicles/paper_car.yaml
  road: ../roads/flat.yaml
  inputs: ../inputs/lane_change_90.csv
  speed_kmh: 90
  duration: 3.0
  settle: 1.0
