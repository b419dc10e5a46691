name: telemetry_bias_uncorrected
description: >-
  telemetry_bias with the telemetry correction off (the paper's estimator as printed): the
  drill-string model error biases p_bar_bit by about -1.6 bar and the loop settles 1.6 bar high.
duration: 200.0
initial:
  plant: {F_d: 198000.0, rho_d: 0.01275, telemetry_period: 10.0, telemetry_latency: 3.0}
  estimator: {telemetry_correction: false}
  controller: {r: 340.0}
