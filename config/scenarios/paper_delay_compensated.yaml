name: paper_delay_compensated
description: >-
  Paper Sec. 5.2 (Fig. 8): 1 s input delay, predictor with u_c(t - tau_0), tau_0 = 0.9 s
  (Remark 2).
duration: 150.0
initial:
  plant: {tau: 1.0}
  estimator: {telemetry_correction: false}
  controller: {r: 340.0, tau_0: 0.9}
