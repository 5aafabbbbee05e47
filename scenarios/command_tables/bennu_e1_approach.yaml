# Takahashi (2022) §6.2.2, check E1: approach to Bennu and home-position hovering (notes
# takahashi_2022_autonomous_exploration.md §5.5 E1). Hill frame, metres and seconds.
# Start r0 = [-500, -1000, 0] km, v0 = [0, 2, 0] m/s. Five fixed-time burns, one every 5 days
# (the first 5 days after the start), each a 5-day transfer to the x-axis point of Eq. 6.6,
# x_{i+1} = x_i + (x_goal - x_i)/(N - i + 1), N = 5, x_goal = -10 km; then 2-day hovers at the
# x = -10 km crossing until the end of the run (day 50).
rows:
  - {event: {type: time, after_previous_burn_s: 432000.0},
     maneuver: {type: approach, goal_x_m: -10000.0, duration_s: 432000.0}, repetitions: 5,
     note: "approach: 5 burns every 5 days (Eq. 6.6)"}
  - {event: {type: coordinate, axis: x, value_m: -10000.0},
     maneuver: {type: hover, point_m: [-10000.0, 0.0, 0.0], duration_s: 172800.0}, repetitions: 100,
     note: "home-position hovering at x = -10 km (2-day transfers)"}
