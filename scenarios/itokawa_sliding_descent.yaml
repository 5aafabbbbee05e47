# Sliding dead-band descent to touchdown (Broschart 2006 §6.6.3; notes §5.6, §6C item 23)
# through the node graph. Body: the thesis's "0.3 x 0.18 x 0.17 km" ellipsoid read as
# semi-axes (600 x 360 x 340 m, roughly Itokawa), 2.3 g/cm^3; the rotation period is not
# stated for this simulation, 12.132 h (the thesis's Itokawa value) is assumed. The truth uses
# G = 6.674e-11 (the thesis 6.67e-11: 0.06 % in GM). IATNS without open loop, start at rest
# 50 m above the surface along the normal over the trailing edge (lat 0, lon 135 deg), target
# altitude sliding 50 m in 1200 s, gamma = 2 m, T_m = 60 ||a0||, one-sided band (only the
# lower boundary fires, the §6.6.1 sizing model; "both" also thrusts toward the body above
# the band). truth_sim ends the run at touchdown and records time, normal/tangential speed
# and miss distance (summary "touchdown").
name: itokawa_sliding_descent
description: IATNS sliding dead-band descent to touchdown on an Itokawa-like ellipsoid
seed: 3
duration_s: 3000.0           # ends earlier, at touchdown (about 1420 s)
frame_length_s: 10.0         # short frames: the band edge is crossed at up to ~8 cm/s
spacecraft: sc1
frame_id: itokawa_like_fixed
body:
  name: itokawa_like_ellipsoid
  model: ellipsoid
  semi_axes_m: [300.0, 180.0, 170.0]
  density_kg_m3: 2300.0
  spin_period_s: 43675.2     # 12.132 h (assumed)
initial_state:
  offset_m: [0.0, 0.0, 0.0]
  velocity_m_s: [0.0, 0.0, 0.0]   # at rest in the body frame
score_after_s: 300.0
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.01
    thrust.pointing_sigma_rad: 0.005
    thrust.timing_sigma_s: 0.001
  lidar:
    rate_hz: 2.0
    sigma_m: 0.1
    max_range_m: 500.0
    boresight: auto                    # -n at the start point (IATNS normal sensing, §3.4.1)
  navcam:
    rate_hz: 0.1
    sigma_rad: 0.001
  nav_filter:
    filter_type: ekf
    sensors: [lidar, navcam]
    accel_noise_psd: 2.0e-9            # m^2/s^3: covers the 1 % / 5 mrad errors of T_m = 60 ||a0|| burns (NIS consistent)
    gate_sigma: 5.0
    initial_sigma: [0.5, 0.5, 0.5, 0.0005, 0.0005, 0.0005]
  guidance:
    mode: sliding_descent
    hover_point_m: [-171.285, 201.393, 0.0]   # 50 m above (lat 0, lon 135 deg) along the normal
    deadband_half_width_m: 2.0
    thrust_to_gravity_ratio: 60.0
    descent_m: 50.0
    descent_duration_s: 1200.0
    deadband_sides: lower              # fire only below h0 - gamma (§6.6.1, Eq. 6.20)
  recorder: {}
