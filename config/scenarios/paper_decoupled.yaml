name: paper_decoupled
description: >-
  Paper Sec. 5.1 (Figs. 2-4): decoupled estimator and controller. The controller is fed the
  plant's true p_bit; the estimator runs alongside. Set-point 340 bar from the 320 bar steady state.
duration: 100.0
initial:
  estimator: {telemetry_correction: false}
  controller: {r: 340.0, feedback: truth}
