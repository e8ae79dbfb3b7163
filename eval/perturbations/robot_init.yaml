# The gripper's start pose at reset (after the init state's own 2 cm jitter) moves by a random sign times
# uniform(lo, hi) metres along x and y, and along z (up or down: z stays above every fixture), and turns by a
# random sign times uniform(lo, hi) degrees about the vertical. The result is clipped to the workspace box.
# Object placement (the init state) is untouched.
description: offset of the gripper's start pose (position and yaw) at reset
levels:
  1: {xy: [0.01, 0.03], z: [0.005, 0.015], yaw_deg: [2.0, 5.0]}
  2: {xy: [0.03, 0.06], z: [0.015, 0.03], yaw_deg: [5.0, 10.0]}
  3: {xy: [0.06, 0.10], z: [0.03, 0.05], yaw_deg: [10.0, 20.0]}
