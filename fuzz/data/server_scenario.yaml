# fuzz_server_msgs: the paper's car straight on the flat road, no settling (the server opens in
# milliseconds and re-opens after a STOP), long enough never to end by itself.
scenario:
  name: fuzz_flat_60
  vehicle: ../../config/vehicles/paper_car.yaml
  road: ../../config/roads/flat.yaml
  inputs: ../../tests/data/server/zero_inputs.csv
  speed_kmh: 60
  duration: 1000000.0
  settle: 0.0
