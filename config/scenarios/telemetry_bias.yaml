name: telemetry_bias
description: >-
  Drill-string model error: the plant's F_d is 20 % and rho_d 2 % above what the estimator
  trusts, which biases p_bar_bit by about -1.6 bar. Mud-pulse telemetry (10 s period, 3 s
  latency) removes the bias; set estimator telemetry_correction false to see it.
duration: 200.0
initial:
  plant: {F_d: 198000.0, rho_d: 0.01275, telemetry_period: 10.0, telemetry_latency: 3.0}
  estimator: {telemetry_correction: true}
  controller: {r: 340.0}
