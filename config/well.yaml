# The well and the rig: the one authority for the values the nodes share.
# Every node reads this file (its parameter `well_file`; the launchers pass this one) and
# takes these values as the defaults of the parameters named in its table's WELL map
# (`mpd-scenario well` prints, per node, which parameter comes from which entry). The node
# parameter files (plant.yaml, estimator.yaml, controller.yaml) do not repeat them: a value
# set there, in a scenario's `initial:` section or with -p is an explicit override of the
# well, and the node logs it (for the estimator: a deliberately different model).
# Units: bar, m, m^3, m^3/s, s (the paper's). Values: Kaasa et al. / Li et al., Table I.

drill_string:
  beta: 14000.0       # bulk modulus of the mud [bar]
  volume: 28.3        # V_d [m^3]
  M: 5700.0           # density per metre M_d [bar s^2/m^3]
  F: 165000.0         # friction factor F_d [bar s^2/m^6]
  rho: 0.0125         # mud density rho_d [bar s^2/m^2]

annulus:
  beta: 14000.0       # [bar]
  volume: 96.1        # V_a [m^3]
  M: 1700.0           # M_a [bar s^2/m^3]
  F: 20800.0          # F_a [bar s^2/m^6]
  rho: 0.0125         # rho_a [bar s^2/m^2]

h_bit: 2000.0         # true vertical depth of the bit [m]
g: 9.8                # gravitational acceleration [m/s^2]

choke:
  K_c: 0.00463        # valve constant [m^3/s/sqrt(bar)]
  p_0: 1.0            # pressure downstream of the choke [bar]
  actuator_wn: 1.0    # natural frequency of the actuator F(s) [rad/s]
  actuator_zeta: 0.7  # damping ratio of F(s)

window:               # open-hole pressure window
  p_pore: 250.0       # [bar]
  p_frac: 420.0       # [bar]

sample_time: 0.01     # top-side sample period: the plant's dt, the estimator's step [s]

operating_point:      # the nominal operating point
  q_pump: 0.01        # main pump flow [m^3/s]
  q_back: 0.003       # back-pressure pump flow [m^3/s]
  q_res: 0.001        # reservoir flow into the annulus [m^3/s]
  p_bit_0: 320.0      # bottomhole pressure of the initial steady state [bar]
  r: 340.0            # bottomhole pressure set-point [bar]

sensors:              # what the rig's instruments can read: outside it a reading is refused
  p_envelope_min: -5.0     # [bar]
  p_envelope_max: 1000.0   # [bar]
  q_max: 1.0               # largest flow magnitude [m^3/s]
  flow_tolerance: 0.002    # negative flow accepted as sensor noise [m^3/s]
  future_tolerance: 1.0    # a stamp this far ahead of the node's clock is still accepted [s]
