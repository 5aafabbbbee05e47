# A short command table for the graph's mission test (test/test_mission_command_table.py):
# the form of Tab. 6.5 rows 1-3 (Takahashi 2022 §6.1.1) with 1-day hovers, at Bennu's -10 km
# home position from the E2 start. Hill frame, metres and seconds.
rows:
  - {event: {type: coordinate, axis: x, value_m: -10000.0},
     maneuver: {type: hover, point_m: [-10000.0, 0.0, 0.0], duration_s: 86400.0}, repetitions: 2,
     note: "1: hold at x = -10 km (1-day transfers, fired at the -> +x crossing)"}
  - {event: {type: time, after_previous_burn_s: 86400.0},
     maneuver: {type: transfer, target_m: [-9500.0, 0.0, 0.0], duration_s: 86400.0},
     note: "2: one day later, a 1-day transfer to x = -9.5 km"}
  - {event: {type: coordinate, axis: x, value_m: -9500.0},
     maneuver: {type: hover, point_m: [-9500.0, 0.0, 0.0], duration_s: 86400.0},
     note: "3: one hover at x = -9.5 km"}
