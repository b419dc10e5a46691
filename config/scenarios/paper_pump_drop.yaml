name: paper_pump_drop
description: >-
  Paper Sec. 5.2 (Fig. 11): steady at 1000 l/min and 320 bar, set-point 340 bar, sudden pump
  drop to 250 l/min at t = 40 s (a power loss).
duration: 100.0
initial:
  plant: {q_pump: 0.0166666667}
  estimator: {telemetry_correction: false}
  controller: {r: 340.0}
events:
  - {t: 40.0, node: plant, parameter: q_pump, value: 0.0041666667, ramp_time: 0.0,
     note: "pump drop 1000 -> 250 l/min"}
