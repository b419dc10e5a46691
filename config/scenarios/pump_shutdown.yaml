name: pump_shutdown
description: >-
  Benchmark test T5 (pressure trapping), t_r = 30 s: after 100 s the back-pressure pump stops
  over 15 s, then the main pump over 15 s; both off, the choke must trap the pressure (only the
  reservoir flow q_res leaves the well). The main pump restarts from 100 + 4 t_r = 220 s to full
  flow at 250 s; the back-pressure pump follows.
duration: 350.0
initial:
  controller: {r: 320.0}
events:
  - {t: 100.0, node: plant, parameter: q_back, value: 0.0, ramp_time: 15.0}
  - {t: 115.0, node: plant, parameter: q_pump, value: 0.0, ramp_time: 15.0}
  - {t: 220.0, node: plant, parameter: q_pump, value: 0.01, ramp_time: 30.0}
  - {t: 250.0, node: plant, parameter: q_back, value: 0.003, ramp_time: 15.0}
