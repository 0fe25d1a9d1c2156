# Server tests: the paper's car with the default powertrain (docs/vehicle.md "Powertrain") straight
# on the flat road at 30 km/h (the inputs, gear and clutch included, come from LCM; the CSV only
# satisfies the scenario format).
scenario:
  name: server_powertrain_30
  vehicle: ../../../config/vehicles/paper_car.yaml
  road: ../../../config/roads/flat.yaml
  powertrain: ../../../config/vehicles/family_car_powertrain.yaml
  inputs: zero_inputs.csv
  speed_kmh: 30
  duration: 100.0
  settle: 0.3
