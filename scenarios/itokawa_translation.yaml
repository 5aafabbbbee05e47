# Constant-thrust translation with the phantom-target correction (Broschart 2006 §6.3.2;
# notes §5.3, §6C item 20) through the node graph: Itokawa polyhedron at 2.5 g/cm^3 (the
# thesis's value for this case), 12.132 h, start at rest at [300, 0, -150] m, two 1200 s legs
# in the X-Z plane, each solved by guidance from the latest estimate at its start (Eqs.
# 6.2-6.8, one phantom iteration as in the thesis). Item 20 is a guidance-model accuracy
# check, so thrust execution errors are off here and the filter starts from a 1 cm / 0.01 mm/s
# estimate; turn the errors on (--set truth_sim.thrust.magnitude_sigma=0.01) to see them
# dominate the miss. summary.json -> translation.legs[k].miss_m.
#   gnc run scenarios/itokawa_translation.yaml --set body.shape_file=/path/to/itokawa_1622.obj
name: itokawa_translation
description: Two constant-thrust legs with phantom-target correction at Itokawa
seed: 5
duration_s: 2400.0
frame_length_s: 60.0
spacecraft: sc1
frame_id: itokawa_fixed
body:
  name: itokawa
  model: polyhedron
  shape_file: ../../shared/data/shapes/itokawa_1622.obj
  density_kg_m3: 2500.0
  spin_period_s: 43675.2     # 12.132 h
initial_state:
  offset_m: [0.0, 0.0, 0.0]
  velocity_m_s: [0.0, 0.0, 0.0]
score_after_s: 0.0
nodes:
  truth_sim:
    thrust.magnitude_sigma: 0.0
    thrust.pointing_sigma_rad: 0.0
    thrust.timing_sigma_s: 0.0
  lidar:
    rate_hz: 2.0
    sigma_m: 1.0
    max_range_m: 2000.0
    boresight: auto                    # towards the centre of mass from the start point
  navcam:
    rate_hz: 0.1
    sigma_rad: 0.001
  nav_filter:
    filter_type: ekf
    sensors: [lidar, navcam]
    accel_noise_psd: 1.0e-12
    gate_sigma: 5.0
    initial_sigma: [0.01, 0.01, 0.01, 1.0e-5, 1.0e-5, 1.0e-5]
  guidance:
    mode: translation
    hover_point_m: [300.0, 0.0, -150.0]          # start, at rest in the body frame
    waypoints_m: [[450.0, 0.0, -150.0], [250.0, 0.0, -350.0]]
    leg_durations_s: [1200.0, 1200.0]
    phantom_iterations: 1
  recorder: {}
