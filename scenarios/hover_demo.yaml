# Default demo: GDTS hovering over an Itokawa-sized tri-axial ellipsoid (no external files).
# 535 x 294 x 209 m overall (semi-axes 267.5 x 147 x 104.5 m), 1.9 g/cm^3, 12.132 h spin
# (Broschart 2006 §1.6 / §5.4.1 values for Itokawa). Six simulated hours.
name: hover_demo
description: GDTS hovering with altitude dead-band over an Itokawa-sized ellipsoid
seed: 1
duration_s: 21600.0          # 6 h
frame_length_s: 60.0         # lockstep frame (sensor batches, one estimate, one command each)
spacecraft: sc1
frame_id: itokawa_fixed
body:
  name: itokawa_ellipsoid
  model: ellipsoid
  semi_axes_m: [267.5, 147.0, 104.5]
  density_kg_m3: 1900.0
  spin_period_s: 43675.2     # 12.132 h
initial_state:
  offset_m: [3.0, -2.0, 2.0]          # truth start relative to the hover point
  velocity_m_s: [0.002, 0.0, -0.002]
score_after_s: 3600.0                 # estimation statistics exclude the first hour
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.01       # 1 % magnitude error per commanded arc (§4.11)
    thrust.pointing_sigma_rad: 0.005
    thrust.timing_sigma_s: 0.001       # 1 ms burn-time error (§4.11 (c))
  lidar:
    rate_hz: 2.0                       # §5.4.2: one sample every 0.5 s
    sigma_m: 1.0
    max_range_m: 2000.0
    boresight: auto                    # -v3 at the hover point (GDTS sensing direction)
  navcam:
    rate_hz: 0.1
    sigma_rad: 0.001
  nav_filter:
    filter_type: ekf
    sensors: [lidar, navcam]
    accel_noise_psd: 1.0e-12           # m^2/s^3, covers thrust execution errors
    gate_sigma: 5.0
    initial_sigma: [5.0, 5.0, 5.0, 0.002, 0.002, 0.002]
  guidance:
    mode: gdts_hover
    hover_point_m: [350.0, -100.0, 60.0]   # trailing edge (lon -16 deg): GDTS focuses there (Broschart §4.3)
    deadband_half_width_m: 10.0
    thrust_to_gravity_ratio: 80.0
  recorder: {}
