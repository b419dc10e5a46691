name: downlinking
description: >-
  Benchmark test T2 (disturbance: mud-pulse downlinking to downhole tools): after 100 s at the
  operating point the main pump flow alternates between q_p0 = 600 l/min and 0.75 q_p0 = 450
  l/min with 5 s ramps, holding 20, 15, 20, 5, 10, 15, 20, 5, 10, 5, 10, 5, 10, 20, 20, 5, 10,
  10, 5, 20 and 150 s. Set-point constant at 320 bar: the controller must hold the bottomhole
  pressure against the changing annulus friction.
duration: 595
initial:
  controller: {r: 320.0}
events:
  - {t: 100, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 125, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 145, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 170, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 180, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 195, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 215, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 240, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 250, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 265, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 275, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 290, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 300, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 315, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 340, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 365, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 375, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 390, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 405, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
  - {t: 415, node: plant, parameter: q_pump, value: 0.01, ramp_time: 5.0}
  - {t: 440, node: plant, parameter: q_pump, value: 0.0075, ramp_time: 5.0}
