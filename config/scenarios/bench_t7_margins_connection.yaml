name: bench_t7_margins_connection
description: >-
  Benchmark T7, stability margins at the connection operating point: main pump off, the
  back-pressure pump at 300 l/min (the connection scenario's rates), 320 bar, at steady state
  from the start. A multisine of 0.0005 peak opening (the benchmark's connection amplitude),
  lines every 0.01 Hz from 0.01 to 1 Hz, is added to the choke command before the input delay
  from t = 100 s; the loop is identified over the whole periods after one period of settling
  (mpd_rig.analysis.margins). The PI baseline; --set controller.controller_type=l1 for the L1
  controller.
duration: 500.0
initial:
  plant: {q_pump: 0.0, q_back: 0.005, p_bit_0: 320.0}
  estimator: {telemetry_correction: false}
  controller: {r: 320.0, feedback: estimate, controller_type: pi}
excitation: {kind: multisine, amplitude: 0.0005, f_min: 0.01, f_max: 1.0, start: 100.0}
