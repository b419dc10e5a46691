name: kick
description: >-
  An influx (kick): at 100 s the reservoir flow into the annulus rises from 60 to 240 l/min for
  60 s, then falls back. The controller holds 320 bar by opening the choke.
duration: 250.0
initial:
  controller: {r: 320.0}
events:
  - {t: 100.0, node: plant, parameter: q_res, value: 0.004, note: "influx +180 l/min"}
  - {t: 160.0, node: plant, parameter: q_res, value: 0.001, note: "influx over"}
