# The car rolling straight on flat ground without driver input (rtbush-batch --initial-speed sets the
# speed): the low-speed tests of tests/test_lowspeed.c and the issue-13 yaw-rate wander.
scenario:
  name: coast
  vehicle: ../../../config/vehicles/paper_car.yaml
  road: ../../../config/roads/flat.yaml
  inputs: ../../../config/inputs/none.csv
  speed_kmh: 30
  duration: 10.0
  settle: 1.0
