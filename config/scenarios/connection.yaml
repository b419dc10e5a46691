name: connection
description: >-
  A pipe connection (benchmark test T4 in bottomhole-pressure control): the back-pressure pump
  takes over (300 l/min), the main pump ramps from 600 l/min to zero over 30 s, stays off for a
  two-minute connection (no flow, no mud-pulse telemetry), and ramps back up over 30 s. The
  set-point stays at 320 bar, so the controller itself must make up the lost friction.
duration: 400.0
initial:
  controller: {r: 320.0}
events:
  - {t: 90.0, node: plant, parameter: q_back, value: 0.005, ramp_time: 10.0}
  - {t: 100.0, node: plant, parameter: q_pump, value: 0.0, ramp_time: 30.0}
  - {t: 250.0, node: plant, parameter: q_pump, value: 0.01, ramp_time: 30.0}
  - {t: 290.0, node: plant, parameter: q_back, value: 0.003, ramp_time: 10.0}
