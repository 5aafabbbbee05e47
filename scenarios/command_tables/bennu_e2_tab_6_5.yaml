# Takahashi (2022) Tab. 6.5: event-driven close hovering at Bennu (check E2, notes
# takahashi_2022_autonomous_exploration.md §4.2, §5.5). Hill frame of Bennu, metres and seconds;
# x from the Sun to the asteroid, so the sunward hover points are at x < 0.
# Read by gnc_nodes.flight.command_table.load_command_table (validated before anything flies).
#
# Rows 1-8: 10-day holds at x = -10, -8, -5, -2 km (five 2-day transfers back to the point,
#   each fired when x crosses the point going +x, the way SRP and gravity pull the spacecraft),
#   then a 2-day transfer to the next point.
# Rows 9-17: 30-day holds at r4 = [-5.0, 8.7, 0], r5 = [-2.5, 4.3, -8.7], r6 = [-5.0, 0, 8.7] km:
#   arrival on the transfer plane S_transfer (Eq. 6.3), fifteen 2-day hovers fired on the hover
#   plane S_acc (Eq. 6.2) with S_transfer of the arrival leg as the backup surface (the
#   spacecraft may start inside S_acc after an execution error, Fig. 6.11), then the transfer on.
# Row 18: correction burn at the z = 2 km hover plane, re-targeted on the terminator-orbit
#   insertion point (designed on board from the estimated C_SRP and mu, Algorithm 2), 5-h transfer.
# Row 19: TOI after the 5-h coast (a = 1.5 km, periapsis).
rows:
  - {event: {type: coordinate, axis: x, value_m: -10000.0},
     maneuver: {type: hover, point_m: [-10000.0, 0.0, 0.0], duration_s: 172800.0}, repetitions: 5,
     note: "1: hold at x = -10 km"}
  - {event: {type: coordinate, axis: x, value_m: -10000.0},
     maneuver: {type: transfer, target_m: [-8000.0, 0.0, 0.0], duration_s: 172800.0},
     note: "2: to x = -8 km"}
  - {event: {type: coordinate, axis: x, value_m: -8000.0},
     maneuver: {type: hover, point_m: [-8000.0, 0.0, 0.0], duration_s: 172800.0}, repetitions: 5,
     note: "3: hold at x = -8 km"}
  - {event: {type: coordinate, axis: x, value_m: -8000.0},
     maneuver: {type: transfer, target_m: [-5000.0, 0.0, 0.0], duration_s: 172800.0},
     note: "4: to x = -5 km"}
  - {event: {type: coordinate, axis: x, value_m: -5000.0},
     maneuver: {type: hover, point_m: [-5000.0, 0.0, 0.0], duration_s: 172800.0}, repetitions: 5,
     note: "5: hold at x = -5 km"}
  - {event: {type: coordinate, axis: x, value_m: -5000.0},
     maneuver: {type: transfer, target_m: [-2000.0, 0.0, 0.0], duration_s: 172800.0},
     note: "6: to x = -2 km"}
  - {event: {type: coordinate, axis: x, value_m: -2000.0},
     maneuver: {type: hover, point_m: [-2000.0, 0.0, 0.0], duration_s: 172800.0}, repetitions: 5,
     note: "7: hold at x = -2 km"}
  - {event: {type: coordinate, axis: x, value_m: -2000.0},
     maneuver: {type: transfer, target_m: [-5000.0, 8700.0, 0.0], duration_s: 172800.0},
     note: "8: to r4"}
  - {event: {type: transfer_plane, from_m: [-2000.0, 0.0, 0.0], to_m: [-5000.0, 8700.0, 0.0]},
     maneuver: {type: transfer, target_m: [-5000.0, 8700.0, 0.0], duration_s: 172800.0},
     note: "9: arrival at r4"}
  - {event: {type: acceleration_plane, point_m: [-5000.0, 8700.0, 0.0]},
     backup: {type: transfer_plane, from_m: [-2000.0, 0.0, 0.0], to_m: [-5000.0, 8700.0, 0.0]},
     maneuver: {type: hover, point_m: [-5000.0, 8700.0, 0.0], duration_s: 172800.0},
     repetitions: 15, note: "10: hold at r4"}
  - {event: {type: acceleration_plane, point_m: [-5000.0, 8700.0, 0.0]},
     maneuver: {type: transfer, target_m: [-2500.0, 4300.0, -8700.0], duration_s: 172800.0},
     note: "11: to r5"}
  - {event: {type: transfer_plane, from_m: [-5000.0, 8700.0, 0.0], to_m: [-2500.0, 4300.0, -8700.0]},
     maneuver: {type: transfer, target_m: [-2500.0, 4300.0, -8700.0], duration_s: 172800.0},
     note: "12: arrival at r5"}
  - {event: {type: acceleration_plane, point_m: [-2500.0, 4300.0, -8700.0]},
     backup: {type: transfer_plane, from_m: [-5000.0, 8700.0, 0.0], to_m: [-2500.0, 4300.0, -8700.0]},
     maneuver: {type: hover, point_m: [-2500.0, 4300.0, -8700.0], duration_s: 172800.0},
     repetitions: 15, note: "13: hold at r5"}
  - {event: {type: acceleration_plane, point_m: [-2500.0, 4300.0, -8700.0]},
     maneuver: {type: transfer, target_m: [-5000.0, 0.0, 8700.0], duration_s: 172800.0},
     note: "14: to r6"}
  - {event: {type: transfer_plane, from_m: [-2500.0, 4300.0, -8700.0], to_m: [-5000.0, 0.0, 8700.0]},
     maneuver: {type: transfer, target_m: [-5000.0, 0.0, 8700.0], duration_s: 172800.0},
     note: "15: arrival at r6"}
  - {event: {type: acceleration_plane, point_m: [-5000.0, 0.0, 8700.0]},
     backup: {type: transfer_plane, from_m: [-2500.0, 4300.0, -8700.0], to_m: [-5000.0, 0.0, 8700.0]},
     maneuver: {type: hover, point_m: [-5000.0, 0.0, 8700.0], duration_s: 172800.0},
     repetitions: 15, note: "16: hold at r6"}
  - {event: {type: acceleration_plane, point_m: [-5000.0, 0.0, 8700.0]},
     maneuver: {type: transfer, target_m: [0.0, 0.0, 2000.0], duration_s: 172800.0},
     note: "17: to r7 = [0, 0, 2] km"}
  - {event: {type: acceleration_plane, point_m: [0.0, 0.0, 2000.0]},
     maneuver: {type: correction, target_m: terminator_orbit, duration_s: 18000.0},
     note: "18: correction burn to the TOI point, then a 5-h coast"}
  - {event: {type: time, after_previous_burn_s: 18000.0},
     maneuver: {type: toi}, note: "19: terminator orbit insertion"}
