# Broschart 2006 §5.4.2 / notes §6B item 10: GDTS hovering over a 10 x 10 x 8 km oblate
# ellipsoid (semi-axes), 3.0 g/cm^3, 7.5 h spin, r0 = [10.5, 7.5, 2.5] km (ZVS +,+,-,
# altitude 3.24 km along -theta3), 1-D altitude dead-band gamma = 30 m, thrust 87 x |a0|,
# altimeter at 2 Hz with sigma = 1 m, fixed-duration burns at the predicted crossing.
name: oblate_hover
description: Hovering over the oblate ellipsoid of Broschart §5.4.2 (notes §6B item 10)
seed: 3
duration_s: 86400.0
frame_length_s: 60.0
spacecraft: sc1
frame_id: oblate_fixed
body:
  name: oblate_ellipsoid
  model: ellipsoid
  semi_axes_m: [10000.0, 10000.0, 8000.0]
  density_kg_m3: 3000.0
  spin_period_s: 27000.0
initial_state:
  offset_m: [-15.0, 5.0, -10.0]        # §5.4.2 initial position error
  velocity_m_s: [0.0, -0.02, 0.01]     # §5.4.2 initial velocity error
score_after_s: 3600.0
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.01
    thrust.timing_sigma_s: 0.001
    escape_radius_m: 100000.0
  lidar:
    rate_hz: 2.0
    sigma_m: 1.0
    max_range_m: 10000.0
  navcam:
    rate_hz: 0.1
    sigma_rad: 0.001
  nav_filter:
    accel_noise_psd: 7.0e-8             # 1 % open-loop execution error of |a0| = 3.4e-3 m/s^2 redrawn every 60 s frame
    initial_sigma: [20.0, 20.0, 20.0, 0.02, 0.02, 0.02]
  guidance:
    hover_point_m: [10500.0, 7500.0, 2500.0]
    deadband_half_width_m: 30.0
    thrust_to_gravity_ratio: 87.0
  recorder: {}
