name: flow_ramps
description: >-
  Benchmark test T3 (disturbance rejection) with pump ramp time t_r = 30 s: back-pressure pump
  to its connection rate (300 l/min) at 50 s; main pump breakpoints at 100 + (0, 1, 3, 3.1,
  3.5, 4.4) t_r with 600, 0, 0, 60, 60, 600 l/min, linear in between. Set-point constant at
  320 bar: the controller must make up the lost annulus friction.
duration: 300.0
initial:
  controller: {r: 320.0}
events:
  - {t: 50.0, node: plant, parameter: q_back, value: 0.005, ramp_time: 5.0,
     note: "back-pressure pump to connection rate"}
  - {t: 100.0, node: plant, parameter: q_pump, value: 0.0, ramp_time: 30.0, note: ramp down}
  - {t: 190.0, node: plant, parameter: q_pump, value: 0.001, ramp_time: 3.0,
     note: "small restart to q_p0/10"}
  - {t: 205.0, node: plant, parameter: q_pump, value: 0.01, ramp_time: 27.0, note: full restart}
