# Event-driven close hovering and terminator-orbit insertion at 101955 Bennu (Takahashi 2022
# §6.1-§6.2.3, check E2; notes takahashi_2022_autonomous_exploration.md §4.2, §5.5 E2, §6): the
# command table of Tab. 6.5 (scenarios/command_tables/bennu_e2_tab_6_5.yaml, 19 rows: 10-day
# holds at x = -10, -8, -5, -2 km, 30-day holds at r4, r5, r6 on S_acc with the S_transfer backup,
# the z = 2 km correction burn to the terminator-orbit insertion point, TOI at a = 1.5 km) walked
# by guidance mode command_table: the next event predicted after every image, the burn time
# locked when tau - t < 2 h + 2 dt, images requested at tau - 2 dt, tau - dt and tau + dt
# (dt = 30 min), the TPBVP burn designed at tau - 2 dt from the estimate and flown as a 60-s burn,
# a contingency burn 2.5 dt after an update that finds no event. The TOI is designed on board
# (Algorithm 2) from the estimated C_SRP and mu when nav_filter estimates them, else nominal.
# Start, prior and sensors as bennu_hover.yaml (E2 start, Tab. 6.4 prior, 60 deg camera every
# 2 h, dv_meter). The thesis's fidelity split (§6.2.1): truth = 5x5 SH of the constant-density
# shape (on the body spinning about its real pole, body.pole_*_deg, as the thesis) + the
# box-wing SRP of the asteroid-pointing spacecraft (truth_sim srp.model box_wing); nav_filter =
# UKF on r, v, C_SRP, R, mu with point-mass gravity and the cannonball SRP (gravity_model
# point_mass); guidance predicts and designs on point mass + solar tide + SRP at the body's
# nominal mu
# (thesis: circular Hill point mass; the SH model makes the -5 -> -2 km TPBVP fall back to a
# ~1-min continuation), the TOI from the estimated C_SRP and mu. Thesis result: every run
# completes the table, mean total delta-v 2.759 m/s (Fig. 6.15). Not in CI (~15-20 min of wall
# time): gnc run this file. The offline Monte Carlo of the same check is
# gnc reproduce bennu-campaign --case e2.
# Measured with the truth spinning about Hill +z (before body.pole_*_deg; seed 6, gnc run,
# 1070 s wall for 162 days, 13,000x real time): table completed, 77 burns (the table's 77),
# all on their primary event, no contingency; every dV-meter reading
# inserted as the (dV, tau) slot's a priori, every burn designed from the iterated smoother;
# total dV 2.590 m/s (truth; -6.1 % of 2.759, inside the ±10 %); position error RMS 125 m,
# 95.3 % inside 3 sigma; TOI at day 150.3, then 1.23-1.39 km from the centre for the last
# 11.7 days. Final estimates: R 243.9 m (truth 244.8, 1 sigma 0.25 m); C_SRP 1.022 (1 sigma
# 0.14 %: the box-wing truth is ~1-2 % stronger off the x-axis, the thesis's off-axis C_SRP
# bias); mu 5.117 (truth 5.2, 1 sigma 0.26 %: the point-mass filter absorbs part of the 5x5
# field and the SRP bias near 2 km; inside 3 sigma 48 % of the time).
# Measured with the truth on the real pole (body.pole_*_deg, on main 494a1ef's filter; 918 s
# wall): table completed, 77 burns (76 primary, 1 contingency: row 13 repetition 13 at r5, day
# 99.6, 18 mm/s, 1.2 h after the previous hover burn), all 77 dV-meter readings inserted; total
# dV 2.555 m/s (-7.4 % of 2.759, inside the ±10 %); position error RMS 111 m, 96.4 % inside
# 3 sigma; TOI at day 144.6 (the contingency burn took a repetition of row 13), then
# 1.35-1.65 km from the centre for the last 17.4 days; R 244.1 m (1 sigma 0.25 m), C_SRP 1.020
# (1 sigma 0.14 %), mu 5.136 (1 sigma 0.26 %, inside 3 sigma 49 %). The +z figures above were
# reproduced here at main 1d27ef4 (2.590 m/s, TOI day 150.26; with the pole on that code: 2.580
# m/s, 1 contingency at r4, TOI day 147.5); the later filter commits were not re-run on +z.
# The 5.5-day CI run at 10 km moves by only 3e-9 m/s of dV, but the slow plane crossings
# amplify tiny accelerations: event times drift by hours from row 2 (day 11) on.
name: bennu_close_hover_toi
description: Bennu E2, Tab. 6.5 command table (close hovering, correction, TOI a = 1.5 km), centroid camera, UKF on r, v, C_SRP, R, mu; box-wing truth
seed: 6
duration_s: 13996800.0         # 162 days (the table ends near day 158)
frame_length_s: 1800.0         # 30 min; images every 4 frames
spacecraft: sc1
frame_id: bennu_hill
body:
  name: bennu
  model: polyhedron
  shape_file: ../../shared/data/shapes/bennu_1474.obj
  density_kg_m3: 1249.4        # mu / (G 4/3 pi 246^3), only used if gm_m3_s2 = 0
  gm_m3_s2: 5.2                # Tab. 6.1
  harmonic_degree: 5          # the thesis's 5x5 truth field
  spin_period_s: 15444.0       # 4.29 h
  # Bennu's real pole, J2000 ecliptic (Takahashi 2022 Tabs. 6.1/6.2, thesis §1.6 / notes §1.6:
  # alpha_p = 69 deg, delta_p = -83 deg; 177 deg from the orbit normal, nearly retrograde): the
  # truth field turns about it as in small_bodies.BENNU (R_HB of §2.1, spin angle 0 at t = 0)
  pole_longitude_deg: 69.0
  pole_latitude_deg: -83.0
  frame: hill
  orbit: bennu                 # A = 1.126 AU, E = 0.2, perihelion at t = 0 (Tab. 6.1)
  srp_accel_1au_m_s2: 1.01333e-7   # P0 (1 + 0.4) / 63 kg/m^2 (small_bodies.BENNU.spacecraft)
initial_state:                 # E2 start (notes §5.5): r0 = [-10.0, 0.144, -0.0764] km
  offset_m: [0.0, 144.0, -76.4]
  velocity_m_s: [-1.08e-2, -1.55e-3, -5.39e-5]
score_after_s: 172800.0        # after the first hover burn
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.02
    thrust.pointing_sigma_rad: 0.001
    escape_radius_m: 50000.0
    ack_timeout_s: 300.0       # a TPBVP continuation may take tens of seconds of wall time
    srp.model: box_wing        # truth only: attitude-dependent box-wing (filter: cannonball)
  centroid_camera:
    image_interval_s: 7200.0   # 2 h (§6.1.2)
    fov_deg: 60.0
    pixels: 1000
    r_ref_m: 1000.0
  dv_meter:
    sigma_dv_m_s: 1.0e-4       # σ_ΔV,meas = 0.1 mm/s (A7)
    sigma_tau_s: 60.0
  nav_filter:
    filter_type: ukf
    sensors: [centroid_camera, dv_meter]
    accel_noise_psd: 1.0e-13
    gate_sigma: 5.0
    # Tab. 6.4: sigma_rx 31.6 m, sigma_ry,rz 1 m, sigma_vx 0.141 mm/s, sigma_vy,vz 0.2 mm/s (cm/s reading)
    initial_sigma: [31.6, 1.0, 1.0, 1.41e-4, 2.0e-4, 2.0e-4]
    estimate_parameters: [c_srp, radius, mu]
    parameter_sigma: [1.0e-2, 0.707, 0.2002]   # Tab. 6.4 (R read in km, as bennu_hover)
    initial_parameters: []                     # drawn from the prior with the seed
    gravity_model: point_mass                  # §6.2.1: the filter flies mu/r^2
    maneuver_slot: true                        # §2.2 / App. D: the (dV, tau) slot, the meter's reading its a priori
    smoother_iterations: 6                     # §3.3: each burn designed from the iterated smoother
  guidance:
    mode: command_table
    hover_point_m: [-10000.0, 0.0, 0.0]   # the home position (the table's first hover point)
    command_table: command_tables/bennu_e2_tab_6_5.yaml
    burn_duration_s: 60.0
    delta_t_s: 1800.0          # dt (§6.1.2): lock window 2 h + 2 dt from the camera's interval
    event_horizon_s: 345600.0  # 4 days of prediction (2-day transfers)
    toi_semi_major_axis_m: 1500.0
    gravity_model: point_mass # §6.2.1: guidance on point mass + tide + SRP (truth: 5x5 SH)
  recorder: {}
