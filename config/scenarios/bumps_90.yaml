# Ride over the paper's ten 0.1 m bumps at 90 km/h (Figs. 16-19), coasting (M20: 2.0 s).
scenario:
  name: bumps_90
  vehicle: ../vehicles/paper_car.yaml
  road: ../roads/paper_bumps.yaml
  inputs: ../inputs/none.csv
  speed_kmh: 90
  duration: 2.0
  settle: 1.0
