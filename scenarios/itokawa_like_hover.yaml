# Broschart 2006 §5.3.3, Fig. 5.11 / notes §6B item 11: 1-D dead-band (GDTS) hovering at
# r0 = [294, 294, -240] m over a 350 x 180 x 170 m (semi-axes) Itokawa-like ellipsoid,
# 2.0 g/cm^3, 12.132 h spin. ZVS +,+,- (1-D dead-band suffices, Table 4.1); |a0| = 1.93e-5 m/s^2,
# i.e. an ideal 1.67 m/s per day (Eq. 5.37): the figure's Delta V_ideal = 6.67 m/s is 4.00 days.
# The thesis gives neither gamma nor T_m for this case: the dead-band, thrust level, sensors
# and filter are those of hover_demo.yaml (a body of the same size). 4 simulated days as in
# the figure; `--duration 21600` gives a 6 h look.
name: itokawa_like_hover
description: 1-D dead-band hovering over the Itokawa-like ellipsoid of Broschart Fig. 5.11 (notes §6B item 11)
seed: 11
duration_s: 345600.0         # 4.00 days: Delta V_ideal = 6.67 m/s (Fig. 5.11)
frame_length_s: 60.0
spacecraft: sc1
frame_id: itokawa_like_fixed
body:
  name: itokawa_like_ellipsoid
  model: ellipsoid
  semi_axes_m: [350.0, 180.0, 170.0]
  density_kg_m3: 2000.0
  spin_period_s: 43675.2     # 12.132 h
initial_state:
  offset_m: [3.0, -2.0, 2.0]
  velocity_m_s: [0.002, 0.0, -0.002]
score_after_s: 3600.0
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.01
    thrust.pointing_sigma_rad: 0.005
    thrust.timing_sigma_s: 0.001
  lidar:
    rate_hz: 2.0
    sigma_m: 1.0
    max_range_m: 2000.0
    boresight: auto
  navcam:
    rate_hz: 0.1
    sigma_rad: 0.001
  nav_filter:
    filter_type: ekf
    sensors: [lidar, navcam]
    accel_noise_psd: 1.0e-12
    gate_sigma: 5.0
    initial_sigma: [5.0, 5.0, 5.0, 0.002, 0.002, 0.002]
  guidance:
    mode: gdts_hover
    hover_point_m: [294.0, 294.0, -240.0]
    deadband_half_width_m: 10.0
    thrust_to_gravity_ratio: 80.0
  recorder: {}
