# The car coasting straight at 5 km/h on flat ground without driver input: the lockstep test of
# the running stable-step estimate (test_replay_lockstep_stages: the bushing car's RKC stages are
# raised during the run, 12 -> 14, on the server and in rtbush-batch's loop at the same tick;
# since issue 18 mrkc2's slow stages, 12 -> 14 too;
# at 10 km/h, since RB3 was sized for the trailing arm, the bushing car keeps its 9 stages).
scenario:
  name: coast_5
  vehicle: ../../../config/vehicles/paper_car.yaml
  road: ../../../config/roads/flat.yaml
  inputs: ../../../config/inputs/none.csv
  speed_kmh: 5
  duration: 3.0
  settle: 1.0
