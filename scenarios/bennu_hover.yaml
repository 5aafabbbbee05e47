# Home-position hovering at 101955 Bennu in the Hill frame (Takahashi 2022 Ch. 6; notes
# takahashi_2022_autonomous_exploration.md §1, §2.1, §5.5 E2, §6): the spacecraft holds
# x = -10 km sunward by 2-day TPBVP transfers (the thesis's hover burn period), navigating with
# the centroid camera (direction to the centroid + apparent size R/r, one image every 2 h,
# 60 deg / 1000 px: the thesis's close-hovering camera; at 10 km the 6 deg camera would fit too,
# its limit is 19.08 R = 4.7 km, check A10). Start and prior: E2 (Tab. 6.4 position / velocity).
#
# Fidelity (a first, simpler split than the thesis's): truth, filter and guidance all fly
# the same body model: the 4x4 spherical harmonics of the constant-density 1474-face shape
# (thesis truth: 5x5) spinning about the Hill +z (the real pole is 177 deg from the orbit
# normal: nearly retrograde, the sign of the spin is ignored), solar tide and the far-field
# cannonball SRP of the Ch. 6 spacecraft (M/A 63 kg/m^2, rho 0.4) along +x scaled by
# (1 AU / r)^2. At 10 km the exact cannonball direction differs from +x by 10 km / 1 AU.
# Burns execute with 2 % magnitude and 1 mrad pointing errors; the dv_meter reads each
# executed ΔV (0.1 mm/s, 60 s) and the filter inserts it at the burn end in place of the
# commanded ΔV (Takahashi §2.2, §7 item 4; measured with the 6-state filter, R known: without
# it the same run ends inconsistent, 155 m RMS and NEES 37, against 42 m and 4.0 with it).
# No box-wing SRP, no image requests around burns (tau - 2 dt, ...).
#
# Parameters (Takahashi 2022 §3.1, notes §3.1, §5.5 E2): the filter state is
# [r, v, C_SRP, R, mu] (state names x..vz, c_srp, radius, mu; SI). Prior Tab. 6.4:
# sigma_CSRP = 1e-2, sigma_mu = 3.85e-2 mu = 0.2002 m^3/s^2, sigma_R = 7.07e-4 read in km
# (0.707 m: the table's distances are in km, sigma_r = 3.16e-2 / 1e-3 km; the notes' GAP
# remark leaves km or a fraction of R open, which would be 0.174 m). The filter's start
# values are drawn once from N(truth, sigma^2) with the seed (truth: C_SRP = 1 by definition
# of the truth SRP, R = the shape's volume-equivalent radius 244.82 m, mu = 5.2 m^3/s^2).
# C_SRP scales the filter's SRP term, mu/mu0 its spherical-harmonic field (linear in mu), R
# enters only the apparent size R/r. The (dV, tau) slot of the thesis's 13-state is not a
# state element: the graph's burns are finite arcs and the dv_meter reading is inserted at
# the burn end (above). Measured (10 days): sigma_mu 0.200 -> 0.121, sigma_CSRP 0.0100 ->
# 0.0086, sigma_R 0.705 -> 0.650 m, every error inside 3 sigma, position RMS 76 m (R's
# uncertainty is a range scale: dr/r = dR/R), NEES of the 9 states 4.9 (mean).
name: bennu_hover
description: Bennu, hover at the -10 km home position by 2-day TPBVP transfers, centroid camera, UKF on r, v, C_SRP, R, mu
seed: 6
duration_s: 864000.0           # 10 days
frame_length_s: 1800.0         # 30 min; images every 4 frames
spacecraft: sc1
frame_id: bennu_hill
body:
  name: bennu
  model: polyhedron
  shape_file: ../../shared/data/shapes/bennu_1474.obj
  density_kg_m3: 1249.4        # mu / (G 4/3 pi 246^3), only used if gm_m3_s2 = 0
  gm_m3_s2: 5.2                # Tab. 6.1
  harmonic_degree: 4
  spin_period_s: 15444.0       # 4.29 h
  frame: hill
  orbit: bennu                 # A = 1.126 AU, E = 0.2, perihelion at t = 0 (Tab. 6.1)
  srp_accel_1au_m_s2: 1.01333e-7   # P0 (1 + 0.4) / 63 kg/m^2 (small_bodies.BENNU.spacecraft)
initial_state:                 # E2 start (notes §5.5): r0 = [-10.0, 0.144, -0.0764] km
  offset_m: [0.0, 144.0, -76.4]
  velocity_m_s: [-1.08e-2, -1.55e-3, -5.39e-5]
score_after_s: 172800.0        # after the first transfer
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.02
    thrust.pointing_sigma_rad: 0.001
    escape_radius_m: 50000.0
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
    parameter_sigma: [1.0e-2, 0.707, 0.2002]   # Tab. 6.4 (R in km: see the comment above)
    initial_parameters: []                     # drawn from the prior with the seed
  guidance:
    mode: tpbvp_hover
    hover_point_m: [-10000.0, 0.0, 0.0]
    burn_interval_s: 172800.0  # 2-day transfers (96 frames)
    burn_duration_s: 60.0
  recorder: {}
