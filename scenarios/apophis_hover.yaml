# Fixed-point hovering at 99942 Apophis in the Hill frame by periodic TPBVP transfers
# (Takahashi 2022 §2.4.3 guidance on the Vetrisano 2016 Ch. 3.12.3 navigation set-up of
# apophis_single.yaml): the same body, start, disturbances, feature camera + LIDAR and UHF;
# guidance targets the start point again every 6 h (first transfer after 6 h of drift, while
# the filter converges), each ΔV flown as a 60-s burn.
name: apophis_hover
description: Apophis, hover at the Ch. 3.12.3 point by 6-hourly TPBVP transfers, UHF navigation
seed: 3
duration_s: 172800.0            # 2 days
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
score_after_s: 21600.0             # score after the first coast (filter converged)
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.01   # 1 % magnitude, 5 mrad pointing per burn
    thrust.pointing_sigma_rad: 0.005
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
    mode: tpbvp_hover
    hover_point_m: [493.2, -5112.3, -1358.1]  # the hover point and start position (Hill frame)
    burn_interval_s: 21600.0       # a transfer back to the point every 6 h (36 frames)
    burn_duration_s: 60.0
  recorder: {}
