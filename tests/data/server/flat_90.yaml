# Server tests: the paper's car straight on the flat road at 90 km/h, long enough for any test
# (the server takes its inputs from LCM; the CSV only satisfies the scenario format).
scenario:
  name: server_flat_90
  vehicle: ../../../config/vehicles/paper_car.yaml
  road: ../../../config/roads/flat.yaml
  inputs: zero_inputs.csv
  speed_kmh: 90
  duration: 100.0
  settle: 0.3
