# Detailed Eros descent (Broschart 2006 §6.5; notes §5.5, §6C item 22), NEAR-like final phase:
# a 40 min constant-thrust leg (phantom-target corrected, Eqs. 6.2-6.8) from 2.25 km altitude
# (lat -35 deg, lon 82 deg) with 3 m/s retrograde body-fixed velocity to a way-point 156 m above
# (lat -30 deg, lon 60 deg), then a free drop to the surface; the run ends at touchdown near the
# aim point (lat -29.345 deg, lon 61.123 deg, near Himeros). Positions are radial
# (geocentric latitude / longitude, altitude along the radius) on the 1474-vertex Eros model
# (the thesis used an 809-vertex model, which is not available).
# Start velocity: the thesis says only "about 70 % of orbital speed (3 m/s retrograde in the
# body-fixed frame)", but it prints the leg's corrected thrust (Eqs. 6.2 + 6.8)
# T = [-0.557, 4.259, -2.542] mN/kg, which fixes the start velocity (Eq. 5.43 is linear in it).
# The velocity below is the one T implies (flight.translation.velocity_for_thrust with one
# phantom iteration, as guidance flies; test_translation checks it): 2.97 m/s, so the stated
# 3 m/s, retrograde, descending at 22 deg. With it the graph reproduces the thesis's
# tangential and total touchdown speed within 5 %; the horizontal reading (-3 m/s along
# z x r_hat: [2.9708, -0.41752, 0]) gives a 1.7x tangential speed and
# T = [-1.01, 3.39, -1.82] mN/kg.
# Execution errors are off (the thesis's nominal case); the filter starts 1 m / 1 mm/s from
# the truth.
#   gnc run scenarios/eros_descent.yaml --set body.shape_file=/path/to/eros_1474.obj
name: eros_descent
description: Constant-thrust leg and free drop to touchdown at Eros (Broschart §6.5)
seed: 7
duration_s: 3600.0           # ends at touchdown (about 2530 s)
frame_length_s: 60.0
spacecraft: sc1
frame_id: eros_fixed
body:
  name: eros
  model: polyhedron
  shape_file: ../../shared/data/shapes/eros_1474.obj
  density_kg_m3: 2670.0
  spin_period_s: 18972.0     # 5.27 h
initial_state:
  offset_m: [0.0, 0.0, 0.0]
  velocity_m_s: [2.6051, -1.18996, 0.78698]  # implied by the printed thrust (above)
score_after_s: 600.0
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.0
    thrust.pointing_sigma_rad: 0.0
    thrust.timing_sigma_s: 0.0
    escape_radius_m: 100000.0
  lidar:
    rate_hz: 1.0
    sigma_m: 1.0
    max_range_m: 10000.0
    boresight: auto                    # towards the centre of mass from the start point
  navcam:
    rate_hz: 0.1
    sigma_rad: 0.001
  nav_filter:
    filter_type: ekf
    sensors: [lidar, navcam]
    accel_noise_psd: 1.0e-12
    gate_sigma: 5.0
    initial_sigma: [1.0, 1.0, 1.0, 0.001, 0.001, 0.001]
  guidance:
    mode: translation
    hover_point_m: [970.84, 6907.87, -4884.48]   # start: 2.25 km above (-35 deg, 82 deg)
    waypoints_m: [[3039.6, 5264.75, -3509.83]]   # 156 m above (-30 deg, 60 deg)
    leg_durations_s: [2400.0]                    # 40 min, then free drop
    phantom_iterations: 1
    touchdown_target_m: [2858.13, 5182.4, -3327.3]
  recorder: {}
