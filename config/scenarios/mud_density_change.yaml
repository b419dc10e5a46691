name: mud_density_change
description: >-
  A heavier mud (+4 %, 1250 -> 1300 kg/m3) is circulated in: it fills the drill string from
  60 s to 120 s (rho_d), then the annulus from 120 s to 240 s (rho_a, +9.8 bar of hydrostatic
  head). The estimator still trusts the old rho_d; the mud-pulse telemetry removes that bias.
duration: 400.0
initial:
  controller: {r: 330.0}
events:
  - {t: 60.0, node: plant, parameter: rho_d, value: 0.013, ramp_time: 60.0}
  - {t: 120.0, node: plant, parameter: rho_a, value: 0.013, ramp_time: 120.0}
