name: setpoint_steps
description: >-
  Benchmark test T1 (tracking), in bottomhole pressure: 100 s at the 320 bar operating point,
  then six set-point steps of 100 s each to 330, 320, 340, 320, 350, 320 bar.
duration: 700.0
initial:
  controller: {r: 320.0}
events:
  - {t: 100.0, node: controller, parameter: r, value: 330.0}
  - {t: 200.0, node: controller, parameter: r, value: 320.0}
  - {t: 300.0, node: controller, parameter: r, value: 340.0}
  - {t: 400.0, node: controller, parameter: r, value: 320.0}
  - {t: 500.0, node: controller, parameter: r, value: 350.0}
  - {t: 600.0, node: controller, parameter: r, value: 320.0}
