name: paper_delay_unmodified
description: >-
  Paper Sec. 5.2: 1 s input delay on the choke command, predictor unmodified (tau_0 = 0),
  with the default design. The loop is unstable (the linearised sampled loop has a pole
  outside the unit circle, mpd-l1-check) and ends in a limit cycle at the closed end of the
  choke of about 4.1 bar peak-to-peak that does not decay (the paper: fails to stabilise).
duration: 600.0
initial:
  plant: {tau: 1.0}
  estimator: {telemetry_correction: false}
  controller: {r: 340.0, tau_0: 0.0}
