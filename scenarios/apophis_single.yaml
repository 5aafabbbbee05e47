# Vetrisano (2016) Ch. 3.12.3 / Table 12: one spacecraft drifting near 99942 Apophis for a day,
# navigated in the asteroid's Hill frame from camera angles to the centroid of the visible
# surface features and the LIDAR range to the surface along that line.
# Body: Table 11 (notes vetrisano_2016 §1.3): mu = 1.801599 m^3/s^2, 191 x 135 x 95 m
# semi-axes (C20/C22 from them, printed C20 sign corrected), 30 h spin about the orbit normal,
# a = 0.9224 AU, e = 0.1912, epoch at perihelion (not stated in the thesis).
# Start: the Ch. 3.12.3 state [0.4932, -5.1123, -1.3581] km at rest ("set to avoid impacting
# during the 1-day filtering"); Table 13's SC1 hits the body after about 6.5 h.
# The offline 100-run Monte Carlo of the same set-up is `gnc reproduce apophis-filters`.
name: apophis_single
description: Apophis single spacecraft, 1 day free drift, UHF on feature-centroid angles + LIDAR
seed: 3
duration_s: 86400.0
frame_length_s: 600.0          # one camera + LIDAR measurement per frame (10 min, notes §3.7)
spacecraft: sc1
frame_id: apophis_hill
body:
  name: apophis
  model: point_mass            # gravity: point mass + C20/C22 of the semi-axes (Hill dynamics)
  semi_axes_m: [191.0, 135.0, 95.0]
  gm_m3_s2: 1.801599
  spin_period_s: 108001.19     # 2 pi / 5.8177e-5 rad/s
  frame: hill
  orbit: apophis
  srp_accel_1au_m_s2: 2.18871e-7   # C_R 1.2, 20 m^2, 500 kg (Ch. 3.12)
initial_state:
  offset_m: [0.0, 0.0, 0.0]
  velocity_m_s: [0.0, 0.0, 0.0]
score_after_s: 0.0                 # Table 12 RMS is over the whole day
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.0    # no thrust in this benchmark
    disturbance.accel_sigma_m_s2: 1.0e-9      # a_w per axis, per frame
    disturbance.srp_fraction_sigma: 0.2       # "20 % SRP uncertainty as random noise"
    escape_radius_m: 50000.0
  feature_camera:
    rate_hz: 0.0016666666666666668            # 1 / 600 s
    range_sigma_m: 10.0            # Ch. 3.12.3: LIDAR 10 m + 1 m bias
    range_bias_m: 1.0
    angle_sigma_rad: 1.0e-3        # camera 1e-3 rad per angle + 0.5e-3 rad bias
    angle_bias_rad: 0.5e-3
    feature_count: 1000
  nav_filter:
    filter_type: uhf
    sensors: [feature_camera]
    # SNC on the unmodelled accelerations held for 600 s: (0.2 x 2.19e-7 x (1/0.746)^2 m/s^2)^2
    # x 600 s = 3.8e-12 m^2/s^3 at perihelion (the thesis's Q = 1e-24 km^2 per step is far smaller)
    accel_noise_psd: 4.0e-12
    gate_sigma: 5.0
    # 20 % of each position component, 1 cm/s per velocity component (notes §2.10)
    initial_sigma: [98.64, 1022.46, 271.62, 0.01, 0.01, 0.01]
  guidance:
    mode: coast
    hover_point_m: [493.2, -5112.3, -1358.1]  # coast: the start position (Hill frame)
  recorder: {}
