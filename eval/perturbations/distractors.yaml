# Level L puts up to L extra objects on the table that no task names: each a block, cylinder or bowl (the kinds of
# rynn/sim/assets.py) drawn per episode, in a colour no task object has (so a colour the instruction names still
# picks one object), at a random yaw. A distractor goes on a free spot inside the agentview, its footprint 2 cm clear
# of every task object where the init state (and the layout factor) put it, of every entity's init region, of the
# path between the two objects of every On/In goal and of a drawer's sweep; a distractor that finds no free spot in
# 200 tries stays parked on the floor under the table (crowded scenes show fewer). The bodies are compiled into the
# model only when the env has this factor; they are no entity: not in the object state, the goal or the
# segmentation ids (their pixels have id 0, like the table).
description: extra objects (blocks, cylinders, bowls) on free table spots that no task names
levels:
  1: {count: 1}
  2: {count: 2}
  3: {count: 3}
