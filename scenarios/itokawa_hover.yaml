# GDTS hovering at Itokawa on the real 1622-face shape model (Broschart 2006 §4.3, §5.4):
# 1.9 g/cm^3, 12.132 h. The shape file path is relative to this file; override it with
#   gnc run scenarios/itokawa_hover.yaml --set body.shape_file=/path/to/itokawa_1622.obj
name: itokawa_hover
description: GDTS hovering at Itokawa (1622-face polyhedron), 24 h
seed: 7
duration_s: 86400.0
frame_length_s: 60.0
spacecraft: sc1
frame_id: itokawa_fixed
body:
  name: itokawa
  model: polyhedron
  shape_file: ../../shared/data/shapes/itokawa_1622.obj
  density_kg_m3: 1900.0
  spin_period_s: 43675.2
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
    hover_point_m: [350.0, -100.0, 60.0]   # trailing edge (lon -16 deg): GDTS focuses there (Broschart §4.3)
    deadband_half_width_m: 10.0
    thrust_to_gravity_ratio: 80.0
  recorder: {}
