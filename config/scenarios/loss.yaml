name: loss
description: >-
  Losses to the formation: at 100 s the reservoir flow turns from a 60 l/min influx into a
  120 l/min loss, for 60 s. The controller holds 320 bar by closing the choke.
duration: 250.0
initial:
  controller: {r: 320.0}
events:
  - {t: 100.0, node: plant, parameter: q_res, value: -0.002, note: "losses 120 l/min"}
  - {t: 160.0, node: plant, parameter: q_res, value: 0.001, note: "losses cured"}
