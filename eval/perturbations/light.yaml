# The scene's two lights, the directional `sun` and the headlight (most of the ambient light), change together.
# intensity: both lights' diffuse and ambient are scaled by 1 + s, s a random sign times uniform(lo, hi);
# color: each RGB channel of both lights is scaled again by 1 - uniform(lo, hi) (a random tint);
# direction_deg: the sun's direction is tilted by that many degrees towards a random azimuth.
description: intensity, colour and direction of the sun light and the headlight
levels:
  1: {intensity: [0.10, 0.20], color: [0.05, 0.10], direction_deg: [5.0, 10.0]}
  2: {intensity: [0.20, 0.35], color: [0.10, 0.20], direction_deg: [10.0, 20.0]}
  3: {intensity: [0.35, 0.50], color: [0.20, 0.30], direction_deg: [20.0, 35.0]}
