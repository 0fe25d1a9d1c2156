# A criterion no car meets (the ideal car's 90 % response time is 0.156 s): exit 3.
handling:
  name: must_fail
  test: step_steer
  vehicle: ../../../config/vehicles/paper_car.yaml
  variant: ideal
  duration: 1.5
  criteria:
    yaw_rate_response_time: [0.0, 0.1]
