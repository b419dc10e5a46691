# Estimator node (mpd_estimator): eqs. (2)-(5). Gains from EstimatorParams.from_bandwidth(20, 10, zeta=0.7):
# error loops at 20 rad/s (q_bit) and 10 rad/s (zeta), both well damped; filters C_1, C_2 at 20 rad/s.
# The drill-string data it trusts (the paper's Remark 1) are the well's, from config/well.yaml.

# "/**/estimator": the section applies to a estimator node in any namespace (e.g. /rig1/estimator)
/**/estimator:
  ros__parameters:
    # the well-owned parameters (drill string, annulus, choke, window, sample time, operating
    # point, sensor envelope) come from config/well.yaml: setting one here overrides the well
    # follow the plant's /clock (the plant is the only time source)
    use_sim_time: true
    # predictor gain k1 of (2a) [m^3/s/bar]
    k1: 0.0566
    # update gain Gamma_1 of (3a) [m^3/s^2/bar]
    gamma_1: 0.8086
    # predictor gain k2 of (2b) [bar s/m^3]
    k2: 79800.0
    # update gain Gamma_2 of (3b) [bar/m^3]
    gamma_2: 570000.0
    # bandwidth of the low-pass filter C_1(s) on q_bit (4a) [rad/s]
    c1: 20.0
    # bandwidth of the low-pass filter C_2(s) on zeta (4b) [rad/s]
    c2: 20.0
    # projection lower bound on q_bit_hat [m^3/s]
    q_bit_min: -0.01
    # projection upper bound on q_bit_hat [m^3/s]
    q_bit_max: 0.1
    # projection lower bound on zeta_hat [bar]
    zeta_min: 0.0
    # projection upper bound on zeta_hat [bar]
    zeta_max: 2000.0
    # relative width of the projection boundary layer
    proj_eps: 0.1
    # remove the drill-string model bias with the slow bottomhole telemetry (beyond the paper; false reproduces the paper)
    telemetry_correction: true
    # time constant over which a new telemetry bias correction is blended in [s]
    telemetry_blend_time: 20.0
    # set true to re-initialise the estimator from the next measurement (reads false again once done)
    reset: false
    # how far back estimates are kept to compare with a telemetry sample at its downhole time [s] (read-only)
    telemetry_history: 120.0
    # sim time without a top-side sample after which the estimate is invalid (alarm topside_stale); after such a gap the estimator re-initialises from the next sample [s]
    topside_timeout: 1.0
    # after a (re)initialisation mid-run (restart, reset, gap) the estimate is marked invalid for this long while the adaptive states converge; the controller holds meanwhile [s]
    warmup_time: 2.0
