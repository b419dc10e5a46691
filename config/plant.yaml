# Plant node (mpd_plant_sim): the paper's Section 5 well, initialised at the 320 bar steady state.
# Units: bar, m^3, m^3/s, s. Every parameter is described by `ros2 param describe /plant NAME`.

# "/**/plant": the section applies to a plant node in any namespace (e.g. /rig1/plant)
/**/plant:
  ros__parameters:
    # follow the plant's /clock (the plant is the only time source)
    use_sim_time: true
    # drill-string bulk modulus [bar]
    beta_d: 14000.0
    # annulus bulk modulus [bar]
    beta_a: 14000.0
    # drill-string volume [m^3]
    V_d: 28.3
    # annulus volume [m^3]
    V_a: 96.1
    # drill-string density per metre [bar s^2/m^3]
    M_d: 5700.0
    # annulus density per metre [bar s^2/m^3]
    M_a: 1700.0
    # drill-string friction factor [bar s^2/m^6]
    F_d: 165000.0
    # annulus friction factor [bar s^2/m^6]
    F_a: 20800.0
    # drill-string mud density [bar s^2/m^2]
    rho_d: 0.0125
    # annulus mud density [bar s^2/m^2]
    rho_a: 0.0125
    # true vertical depth of the bit [m]
    h_bit: 2000.0
    # gravitational acceleration [m/s^2] (read-only)
    g: 9.8
    # pressure downstream of the choke [bar]
    p_0: 1.0
    # choke valve constant (a plugging choke lowers it) [m^3/s/sqrt(bar)]
    K_c: 0.00463
    # natural frequency of the choke actuator F(s) [rad/s]
    actuator_wn: 1.0
    # damping ratio of the choke actuator F(s)
    actuator_zeta: 0.7
    # main pump flow (ramped over flow_ramp_time) [m^3/s]
    q_pump: 0.01
    # back-pressure pump flow (ramped over flow_ramp_time) [m^3/s]
    q_back: 0.003
    # reservoir flow into the annulus: > 0 kick, < 0 losses [m^3/s]
    q_res: 0.001
    # rate of change of the annulus volume [m^3/s]
    Va_dot: 0.0
    # time over which later q_pump / q_back changes ramp linearly (0 = step) [s]
    flow_ramp_time: 0.0
    # input delay on the choke command [s]
    tau: 0.0
    # bottomhole pressure of the initial steady state [bar] (read-only)
    p_bit_0: 320.0
    # plant sample period (top-side measurement period) [s] (read-only)
    dt: 0.01
    # RK4 steps per plant sample (read-only)
    substeps: 1
    # mud-pulse telemetry of p_bit, q_bit on/off
    telemetry_enabled: true
    # telemetry sample period [s]
    telemetry_period: 10.0
    # telemetry transport delay [s]
    telemetry_latency: 3.0
    # pump flow below which no pulses get through [m^3/s]
    telemetry_min_flow: 0.002
    # standard deviation of pressure measurement noise [bar]
    noise_pressure_std: 0.0
    # standard deviation of flow measurement noise [m^3/s]
    noise_flow_std: 0.0
    # seed of the measurement noise (read-only)
    noise_seed: 0
    # the formation's pore pressure: p_bit below it lets the formation flow in (alarm p_bit_below_pore) [bar]
    p_pore: 250.0
    # the formation's fracture pressure: p_bit above it fractures the well (alarm p_bit_above_frac) [bar]
    p_frac: 420.0
    # fault injection: stop publishing top-side measurements (sensor or network outage); time goes on and the last command stays applied
    topside_dropout: false
