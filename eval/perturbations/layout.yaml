# After the init state is placed, every fixture (basket, mat, cabinet, stove) and receptacle (plate, bowl) moves by a
# random sign times uniform(lo, hi) metres along x and along y, and the fixtures also turn by a random sign times
# uniform(lo, hi) degrees; a shift that would overlap another entity's footprint or leave the table is redrawn (20
# tries, else that entity keeps its place). The init-state sampler and its hashes are untouched: this shifts the
# sampled placement, i.e. the fixture regions by up to the level's offset. Objects the task moves, and every block
# and cylinder, keep their places (rynn.sim.perturb_geometry.layout_keeps), so a spatial task's referent (which red
# block is meant) keeps its relation: the shifts (<= 5 cm) are small against the gaps between the two red blocks'
# relations.
description: small shifts (x, y, and a yaw for fixtures) of the fixtures and receptacles after the init state
levels:
  1: {xy: [0.01, 0.02], yaw_deg: [2.0, 5.0]}
  2: {xy: [0.02, 0.035], yaw_deg: [5.0, 10.0]}
  3: {xy: [0.035, 0.05], yaw_deg: [10.0, 15.0]}
