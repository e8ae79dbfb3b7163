# The agentview camera moves on a sphere around the point its optical axis meets the table (the point it looks
# at stays fixed). Each offset is drawn per episode as a random sign times uniform(lo, hi) in the level's range:
# azimuth about the vertical axis and elevation in degrees, distance as a fraction of the camera-to-target
# distance. The wrist camera is not moved. Every goal entity stays in the agentview at level 2 (400 episodes, fewest
# 8 px at 64 px); at level 3, a bowl that the init state put at the frame's left edge leaves it in 3 of 400
# (benchmarks/camera_in_view.py, docs/EVAL.md): only the wrist camera sees it then.
description: agentview camera pose offsets (azimuth, elevation, distance) around its look-at point
levels:
  1: {azimuth_deg: [2.0, 5.0], elevation_deg: [1.5, 3.0], distance: [0.02, 0.05]}
  2: {azimuth_deg: [5.0, 10.0], elevation_deg: [3.0, 6.0], distance: [0.05, 0.10]}
  3: {azimuth_deg: [10.0, 15.0], elevation_deg: [6.0, 9.0], distance: [0.10, 0.15]}
