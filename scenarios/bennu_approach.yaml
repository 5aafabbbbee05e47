# Approach to 101955 Bennu and home-position hovering by command table (Takahashi 2022 §6.2.2,
# check E1; notes takahashi_2022_autonomous_exploration.md §5.5 E1, §6): start r0 = [-500, -1000,
# 0] km, v0 = [0, 2, 0] m/s in the Hill frame; the E1 table (scenarios/command_tables/
# bennu_e1_approach.yaml): five time-triggered burns every 5 days, each a 5-day transfer to the
# x-axis point of Eq. 6.6 towards x_goal = -10 km, then 2-day hovers fired at each -> +x crossing
# of x = -10 km until day 50 (contingency burns recover a missed crossing). Narrow 6 deg camera
# (N_p = 1000, every 2 h, plus the images guidance requests around each burn); prior (Tab. 6.3):
# sigma_r = 10 km, sigma_v = 10 cm/s, sigma_CSRP = 0.5, sigma_mu = 5 mu, sigma_R a [GAP] of the
# notes read as 0.5 R (the T1 value). Fidelity split of §6.2.1: truth 5x5 SH + box-wing SRP, the
# UKF on r, v, C_SRP, R, mu with point-mass gravity and cannonball SRP, guidance on point mass.
# Expected in the thesis: every run reaches the home position (the offline Monte Carlo of the
# same check: gnc reproduce bennu-campaign --case e1).
# Measured with the truth spinning about Hill +z (before body.pole_*_deg; gnc run, 296 s wall,
# 14,600x real time): 5 approach + 10 hover burns, all primary events; every dV-meter reading
# inserted as the (dV, tau) slot's a priori and every burn designed from the iterated smoother
# (3-5 iterations over the 61 images of each 5-day arc);
# within 0.66 km of home after day 32 (the 2-day hover arcs bulge sunward); total dV 2.61 m/s;
# position error RMS 557 m (the 1100-km approach dominates), 99.98 % inside 3 sigma; final:
# mu -1.3 % (1 sigma 0.95 %), C_SRP +0.06 % (0.21 %), R -0.27 % (0.22 %).
# Re-measured with the truth on the real pole (on main 494a1ef, 229 s wall): the same figures
# to the digits above (15 primary burns, 0.66 km, 2.606 m/s, 556.6 m, 99.98 %, mu -1.27 % /
# 0.95 %, C_SRP +0.06 %, R -0.27 %): from 10 km out the orientation of the 5x5 field is far
# below the SRP and filter errors.
name: bennu_approach
description: Bennu E1, approach from 1100 km by Eq. 6.6 burns, then event-driven home hovering, 6 deg camera, UKF
seed: 1
duration_s: 4320000.0          # 50 days
frame_length_s: 1800.0
spacecraft: sc1
frame_id: bennu_hill
body:
  name: bennu
  model: polyhedron
  shape_file: ../../shared/data/shapes/bennu_1474.obj
  density_kg_m3: 1249.4
  gm_m3_s2: 5.2                # Tab. 6.1
  harmonic_degree: 5          # the thesis's 5x5 truth field
  spin_period_s: 15444.0
  # Bennu's real pole, J2000 ecliptic (Takahashi 2022 Tabs. 6.1/6.2, thesis §1.6 / notes §1.6:
  # alpha_p = 69 deg, delta_p = -83 deg; 177 deg from the orbit normal, nearly retrograde): the
  # truth field turns about it as in small_bodies.BENNU (R_HB of §2.1, spin angle 0 at t = 0)
  pole_longitude_deg: 69.0
  pole_latitude_deg: -83.0
  frame: hill
  orbit: bennu
  srp_accel_1au_m_s2: 1.01333e-7
initial_state:                 # E1 start: r0 = [-500, -1000, 0] km = home + offset
  offset_m: [-490000.0, -1000000.0, 0.0]
  velocity_m_s: [0.0, 2.0, 0.0]
score_after_s: 432000.0        # after the first burn (day 5)
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.02
    thrust.pointing_sigma_rad: 0.001
    escape_radius_m: 2.0e6
    ack_timeout_s: 300.0
    srp.model: box_wing        # truth only: attitude-dependent box-wing (filter: cannonball)
  centroid_camera:
    image_interval_s: 7200.0   # 2 h (§6.1.2)
    fov_deg: 6.0               # the narrow camera (Tab. 6.3); fits down to 19.08 R = 4.69 km
    pixels: 1000
    r_ref_m: 1000.0
  dv_meter:
    sigma_dv_m_s: 1.0e-4
    sigma_tau_s: 60.0
  nav_filter:
    filter_type: ukf
    sensors: [centroid_camera, dv_meter]
    accel_noise_psd: 1.0e-13
    gate_sigma: 5.0
    initial_sigma: [10000.0, 10000.0, 10000.0, 0.1, 0.1, 0.1]   # Tab. 6.3
    estimate_parameters: [c_srp, radius, mu]
    parameter_sigma: [0.5, 123.0, 26.0]        # Tab. 6.3: 0.5, (0.5 R), 5 mu
    initial_parameters: []                     # drawn from the prior with the seed
    gravity_model: point_mass                  # §6.2.1: the filter flies mu/r^2
    maneuver_slot: true                        # §2.2 / App. D: the (dV, tau) slot, the meter's reading its a priori
    smoother_iterations: 6                     # §3.3: each burn designed from the iterated smoother
  guidance:
    mode: command_table
    hover_point_m: [-10000.0, 0.0, 0.0]   # home; the start is this plus initial_state.offset_m
    command_table: command_tables/bennu_e1_approach.yaml
    burn_duration_s: 60.0
    delta_t_s: 1800.0
    event_horizon_s: 518400.0  # 6 days: beyond the 5-day approach transfers (else a contingency)
    gravity_model: point_mass # §6.2.1 guidance model
  recorder: {}
