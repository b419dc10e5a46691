name: paper_steps
description: >-
  Paper Sec. 5.2 (Figs. 9-10): set-point steps 340 -> 360 -> 380 bar, +20 bar every 50 s,
  from the 320 bar steady state; the scaled responses should coincide.
duration: 150.0
initial:
  estimator: {telemetry_correction: false}
  controller: {r: 340.0}
events:
  - {t: 50.0, node: controller, parameter: r, value: 360.0}
  - {t: 100.0, node: controller, parameter: r, value: 380.0}
