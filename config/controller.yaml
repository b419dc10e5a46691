# Controller node (mpd_l1_controller): eqs. (8)-(12) and Remark 2. Why these gains: README.md, 'Gains'.
# The default design (docs/model.md, "The default design"): the scaled input
# v = z_c sqrt((p_choke - p_0)/choke_dp_ref) (input_scaling: sqrt_dp), the design actuator
# model in the predictor (predictor_input, predictor_gain), a lead in D(s) (lead_tau) and
# k = -0.169, omega_hat held after a limited command; it meets condition (9) over the plant
# envelope (mpd-l1-check) and the Monte Carlo targets. It strokes the choke fully on a kick.
# The design shipped before it (moves the choke less, does not meet (9)): a_m: -0.15, k: -0.1,
# gamma_omega: 4.63, gamma_sigma: 1.5, a_r: -0.25, lead_tau: 0.7, design_actuator_zeta: 0.7,
# predictor_gain: 0.1, hold_omega_limited: false, input_scaling: opening (GENTLE_DESIGN).
# The paper's structure as printed (command-fed predictor, D(s) = 1/s): those with
# predictor_input: command, predictor_gain: 0.0, lead_tau: 0.0, k: -0.0775, gamma_omega: 1.157,
# a_r: -0.2 (PAPER_DESIGN).

# "/**/controller": the section applies to a controller node in any namespace (e.g. /rig1/controller)
/**/controller:
  ros__parameters:
    # the well-owned parameters (drill string, annulus, choke, window, sample time, operating
    # point, sensor envelope) come from config/well.yaml: setting one here overrides the well
    # follow the plant's /clock (the plant is the only time source)
    use_sim_time: true
    # reference-model pole a_m (< 0) [1/s]
    a_m: -0.24
    # feedback gain k of the control law (12); negative since the input gain is [1/bar]
    k: -0.169
    # adaptation gain of omega_hat, (11a); 0 freezes omega_hat at omega_0 [1/(bar s)]
    gamma_omega: 13.0
    # adaptation gain of theta_hat, (11b); 0 freezes theta_hat at 0 [1/(bar^3 s)]
    gamma_theta: 1.3e-5
    # adaptation gain of sigma_hat, (11c); 0 freezes sigma_hat at its start value [1/s]
    gamma_sigma: 3.21
    # nominal and initial input gain omega_hat [bar/s per opening]
    omega_0: -4.97
    # projection lower bound on omega_hat [bar/s per opening]
    omega_min: -8.5
    # projection upper bound on omega_hat (< 0) [bar/s per opening]
    omega_max: -2.4
    # projection lower bound on theta_hat [1/s]
    theta_min: -1.0
    # projection upper bound on theta_hat [1/s]
    theta_max: 1.0
    # projection lower bound on sigma_hat [bar/s]
    sigma_min: -500.0
    # projection upper bound on sigma_hat [bar/s]
    sigma_max: 500.0
    # known input delay used by the predictor (Remark 2) [s]
    tau_0: 0.0
    # adaptive law (one of: gradient, piecewise_constant)
    law: gradient
    # lowest commanded choke opening
    u_min: 0.0
    # highest commanded choke opening
    u_max: 1.0
    # largest change of the command per second [1/s]
    rate_limit: 1.0
    # relative width of the projection boundary layer
    proj_eps: 0.1
    # largest fed-back pressure, for the stability check of the sampled gradient law [bar]
    p_max: 500.0
    # pole of the reference trajectory r_d that the law (12) makes the predictor follow (a set-point prefilter); 0: the set-point r directly [1/s]
    a_r: -0.396
    # time constant of the lead of D(s) = d_F(s)/(wn^2 s (lead_tau s + 1)^2), which cancels the modelled actuator lag; 0: D(s) = 1/s [s]
    lead_tau: 0.324
    # damping of the actuator model F(s) used by the lead of D(s), condition (9) and predictor_input: actuator_model (a design choice, not the well's actuator_zeta: the default lead is built on a less damped actuator than the well's)
    design_actuator_zeta: 0.628
    # opening seen by the predictor (10), the omega_hat regressor (11a) and eta_hat of the control law (12): the command u_c, or the opening the design actuator model F(s) (design_actuator_wn, design_actuator_zeta) predicts from it (one of: command, actuator_model)
    predictor_input: actuator_model
    # error feedback k_sp of the predictor (10), -k_sp (p_hat - p_bar_bit): the prediction error decays at a_m - k_sp, which damps the adaptation loop; 0: the paper's predictor [1/s]
    predictor_gain: 0.409
    # hold omega_hat, (11a), at the sample after a command that was saturated or rate limited: while the loop is open at a limit the prediction error reflects the limit and the unmodelled actuator, not the input gain
    hold_omega_limited: true
    # input of (10)-(12): the opening z_c, or v = z_c sqrt((p_choke - p_0)/choke_dp_ref) (sqrt_dp), whose gain does not move with the operating point; omega_hat and its bounds are per unit of that input (one of: opening, sqrt_dp)
    input_scaling: sqrt_dp
    # reference choke drop p_choke - p_0 at which v equals the opening (sqrt_dp) [bar]
    choke_dp_ref: 91.483
    # smallest choke drop the scale of sqrt_dp uses, so that z_c = v/s stays finite with no flow [bar]
    choke_dp_min: 1.0
    # proportional gain of the PI baseline; negative since the input gain is (SIMC tuning, see pi.py) [opening/bar]
    pi_kp: -0.0465
    # integral time of the PI baseline [s]
    pi_ti: 17.7
    # choke controller: the L1 adaptive controller or the PI baseline (same limits u_min, u_max, rate_limit; switching is bumpless) (one of: l1, pi)
    controller_type: l1
    # control sample time [s] (read-only)
    control_period: 0.05
    # largest rate of the effective set-point (0 = steps) [bar/s]
    r_rate_limit: 0.0
    # fed-back p_bit: the estimator's (integrated) or the plant's true one (decoupled, paper Sec. 5.1) (one of: estimate, truth)
    feedback: estimate
    # control (L1 or PI) on; off holds the last opening or applies manual_opening
    enabled: true
    # opening applied while disabled (< 0: hold the last)
    manual_opening: -1.0
    # sim time without a usable estimate after which the controller enters a safe hold (alarm feedback_stale) [s]
    feedback_timeout: 1.0
    # the set-point is clamped into [p_pore + margin, p_frac - margin] [bar]
    window_margin: 5.0
