# Takahashi (2022) §6.3.1, check T1 in the node graph: fixed hovering 1 km sunward of the
# temporarily captured orbiter 2006 RH120 (R = 2.5 m, rho = 2.0 g/cm^3, mu = 8.7366e-6 m^3/s^2,
# check A4) with one 1-day TPBVP transfer back to the hover point per day, the 6 deg / 1000 px
# narrow camera (IFOV 0.105 mrad, Tab. 6.7), images every 2 h, the TCO dV meter, and a UKF on
# r, v, C_SRP, R, mu with the Tab. 6.8 prior (sigma_R = 0.5 R, sigma_mu = 5 mu: mu is not
# observable at 1 km, as the thesis finds).
#
# Frame (documented stand-in, notes §1.5 [GAP]): the thesis propagates the TCO from a JPL
# Horizons state of 2006-10-01 that it does not print, and adds the Earth's gravity gradient.
# Offline here, the frame is the Earth's heliocentric orbit taken circular at 1 AU
# (small_bodies.TCO_2006_RH120, body.orbit tco_2006_rh120) without the Earth term; the full
# 300-day offline check (gnc reproduce tco-hover) lands within 0.5 % of Tab. 6.9's 3.3104 m/s
# at 1 km with it. The spacecraft is the Ch. 2 one: M/A = 50 kg/m^2, rho = 0.4.
# Differences from the offline T1: finite 60-s burns, the graph's at-burn-end dV insertion
# instead of the (dV, tau) state slot, no image requests around burns, 30 days.
name: tco_hover
description: 2006 RH120, hover 1 km sunward by daily TPBVP transfers, narrow centroid camera, UKF on r, v, C_SRP, R, mu
seed: 1
duration_s: 2592000.0          # 30 days
frame_length_s: 1800.0         # 30 min; images every 4 frames
spacecraft: sc1
frame_id: tco_hill
body:
  name: 2006_rh120
  model: ellipsoid
  semi_axes_m: [2.5, 2.5, 2.5]
  gm_m3_s2: 8.7366e-6          # A4: 8.7366e-15 km^3/s^2 (sets the ellipsoid density)
  spin_period_s: 165.0         # ~2.75 min (Kwiatkowski et al. 2009 lightcurve); a sphere: no effect
  frame: hill
  orbit: tco_2006_rh120        # circular 1 AU stand-in (see above)
  srp_accel_1au_m_s2: 1.2768e-7   # A1: P0 (1 + 0.4) / 50 kg/m^2
initial_state:                 # §6.3.1: r = [-d_hov, 0, 0], v = [-1, 0, 0] cm/s
  offset_m: [0.0, 0.0, 0.0]
  velocity_m_s: [-1.0e-2, 0.0, 0.0]
score_after_s: 172800.0
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.01     # Tab. 6.7 sigma_p = 1 %
    thrust.pointing_sigma_rad: 0.0
    escape_radius_m: 20000.0
  centroid_camera:
    image_interval_s: 7200.0
    fov_deg: 6.0
    pixels: 1000
    r_ref_m: 1000.0
  dv_meter:
    sigma_dv_m_s: 1.0e-4             # Tab. 6.7
    sigma_tau_s: 60.0
  nav_filter:
    filter_type: ukf
    sensors: [centroid_camera, dv_meter]
    accel_noise_psd: 1.0e-13
    gate_sigma: 5.0
    initial_sigma: [31.0, 1.0, 1.0, 1.4e-4, 2.0e-4, 2.0e-4]   # Tab. 6.8
    estimate_parameters: [c_srp, radius, mu]
    parameter_sigma: [1.0e-2, 1.25, 4.3683e-5]                # Tab. 6.8: 0.01, 0.5 R, 5 mu
    initial_parameters: []
  guidance:
    mode: tpbvp_hover
    hover_point_m: [-1000.0, 0.0, 0.0]
    burn_interval_s: 86400.0         # one transfer per day
    burn_duration_s: 60.0
  recorder: {}
