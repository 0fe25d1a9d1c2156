# fuzz_server_msgs: a SET_SCENARIO target that fails to load (the old scenario must stay).
scenario:
  name: fuzz_bad
  vehicle: ../../config/vehicles/paper_car.yaml
  road: ../../config/roads/flat.yaml
  inputs: ../../tests/data/server/zero_inputs.csv
  speed_kmh: -5
  duration: 1.0
