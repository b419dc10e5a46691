name: paper_integrated
description: >-
  Paper Sec. 5.2 (Figs. 5-7): the estimate p̄_bit is fed back. Set-point 340 bar from the
  320 bar steady state.
duration: 100.0
initial:
  estimator: {telemetry_correction: false}
  controller: {r: 340.0, feedback: estimate}
