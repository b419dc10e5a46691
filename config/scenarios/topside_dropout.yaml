name: topside_dropout
description: >-
  Reliability: the paper's integrated case, then the top-side measurements stop for 5 s at
  t = 60 s (a sensor or network outage; telemetry and time go on). The estimator raises
  topside_stale, the controller enters a safe hold (last valid opening) with feedback_stale
  and safe_hold, and both re-initialise bumplessly when samples return at t = 65 s.
duration: 100.0
initial:
  estimator: {telemetry_correction: false}
  controller: {r: 340.0}
events:
  - {t: 60.0, node: plant, parameter: topside_dropout, value: true, note: "outage begins"}
  - {t: 65.0, node: plant, parameter: topside_dropout, value: false, note: "samples return"}
