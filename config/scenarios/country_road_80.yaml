# The paper's car (ideal variant by default) on the country road of config/roads/country_road.xodr
# (docs/roads.md): placed on lane -1 of road 1 at s = 20 m at 80 km/h, heading along the lane.
# No driver input of its own (inputs/none.csv): rtbush-closedloop --road drives it along its
# lane (docs/roads.md "Following a lane"); rtbush-batch lets it coast.
scenario:
  name: country_road_80
  vehicle: ../vehicles/paper_car.yaml
  variant: ideal
  road: ../roads/country_road.xodr
  start: {road: "1", s: 20, lane: -1, speed_kmh: 80}
  inputs: ../inputs/none.csv
  duration: 30.0
  settle: 1.0
