# rtbush-driver tests: the paper's car straight on the flat road (the server takes the inputs
# from the driver over memq://; the CSV only satisfies the scenario format). The driver and
# --speed-kmh / initial_speed_kmh set the speed; the run ends when the car has passed the track.
scenario:
  name: driver_flat_60
  vehicle: ../../config/vehicles/paper_car.yaml
  road: ../../config/roads/flat.yaml
  inputs: ../../tests/data/server/zero_inputs.csv
  speed_kmh: 60
  duration: 60.0
  settle: 0.3
