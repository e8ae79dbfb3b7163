# Every object and fixture of the task gets one colour transform for all its geoms, in HSV: the hue turns by a
# random sign times uniform(lo, hi) degrees, saturation and value are scaled by 1 + a random sign times
# uniform(lo, hi). The hue stays within 8 degrees so that a colour an instruction names stays that colour (the
# object suite picks objects by colour, and red and orange are 30 degrees apart). The gripper keeps its colours,
# and a lit stove burner still turns orange.
description: colour (hue, saturation, brightness) of the task's objects and fixtures
levels:
  1: {hue_deg: [1.0, 3.0], saturation: [0.04, 0.08], value: [0.04, 0.08]}
  2: {hue_deg: [3.0, 5.0], saturation: [0.08, 0.15], value: [0.08, 0.15]}
  3: {hue_deg: [5.0, 8.0], saturation: [0.15, 0.25], value: [0.15, 0.25]}
