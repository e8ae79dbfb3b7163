# Every manipulated object and receptacle (block, cylinder, plate, bowl, basket, mat) is scaled about its body origin
# by 1 + a random sign times uniform(lo, hi), one factor per object: its geom sizes and positions, bounding volumes,
# centre of mass and inertia (the mass stays), and a movable one is raised to rest on the table again. The
# articulated fixtures (cabinet, stove) keep their size: their handle and knob positions are constants the experts
# and predicates share. The goal predicates judge each object at its own scale (world.scale: areas, floor, rim and
# bottom heights scaled with the body).
description: size of the manipulated objects and receptacles (uniform scale per object)
levels:
  1: {scale: [0.03, 0.06]}
  2: {scale: [0.06, 0.10]}
  3: {scale: [0.10, 0.15]}
