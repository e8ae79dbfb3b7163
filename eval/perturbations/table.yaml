# table: each RGB channel of the table material (which multiplies the wood texture) is scaled by 1 - uniform(lo, hi),
# so the table keeps its checker texture and takes a random tint; floor (the background seen past the table
# edges): each RGB channel of the floor moves by a random sign times uniform(lo, hi), clipped to [0, 1].
description: table colour (a tint of its textured material) and the background (the floor)
levels:
  1: {table: [0.05, 0.15], floor: [0.05, 0.15]}
  2: {table: [0.15, 0.30], floor: [0.15, 0.30]}
  3: {table: [0.30, 0.45], floor: [0.25, 0.35]}
