name: paper_delay_unmodified
description: >-
  Paper Sec. 5.2: 1 s input delay on the choke command, predictor unmodified (tau_0 = 0).
  With the shipped gains the loop does not settle (the paper: fails to stabilise).
duration: 150.0
initial:
  plant: {tau: 1.0}
  estimator: {telemetry_correction: false}
  controller: {r: 340.0, tau_0: 0.0}
