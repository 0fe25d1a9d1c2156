# The car rolling straight at 90 km/h on flat ground after 3 s of settling (static wheel loads).
scenario:
  name: static
  vehicle: ../../../config/vehicles/paper_car.yaml
  road: ../../../config/roads/flat.yaml
  inputs: ../../../config/inputs/none.csv
  speed_kmh: 90
  duration: 0.01
  settle: 3.0
