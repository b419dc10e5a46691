name: pi_integrated
description: >-
  paper_integrated with the PI baseline instead of the L1 controller: the estimate p̄_bit is
  fed back, set-point 340 bar from the 320 bar steady state.
duration: 100.0
initial:
  estimator: {telemetry_correction: false}
  controller: {r: 340.0, feedback: estimate, controller_type: pi}
