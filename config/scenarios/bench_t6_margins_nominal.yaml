name: bench_t6_margins_nominal
description: >-
  Benchmark T6, stability margins at the nominal operating point: 340 bar, 600 l/min, the
  back-pressure pump at 180 l/min, at steady state from the start. A multisine of 0.005 peak
  opening (the benchmark's chirp amplitude), lines every 0.01 Hz from 0.01 to 1 Hz, is added to
  the choke command before the input delay from t = 100 s (the benchmark's wait); the loop is
  identified over the whole periods after one period of settling (mpd_rig.analysis.margins). The PI
  baseline; --set controller.controller_type=l1 for the L1 controller. The telemetry
  correction is off, as in the paper scenarios (the linearised loop does not model it).
duration: 500.0
initial:
  plant: {p_bit_0: 340.0}
  estimator: {telemetry_correction: false}
  controller: {r: 340.0, feedback: estimate, controller_type: pi}
excitation: {kind: multisine, amplitude: 0.005, f_min: 0.01, f_max: 1.0, start: 100.0}
