"""Goal predicates On, In, Open, Close and TurnOn, evaluated on a World.

An object counts as On/In only once it has been let go (no finger touches it) and has nearly stopped, so an
object still held above the target is not a success.
"""

from __future__ import annotations

import numpy as np

from rynn.sim.assets import DRAWER_TRAVEL, OBJECT_KINDS
from rynn.sim.spec import Predicate
from rynn.sim.world import World

OPEN_FRACTION = 0.7  # a drawer is Open beyond this fraction of its travel
CLOSED_GAP = 0.01  # and Closed within this many metres of shut
KNOB_ON = 1.0  # a stove is on beyond this knob angle (rad)
SETTLED_SPEED = 0.05  # m/s: an object faster than this is still moving
ON_Z_TOL = (-0.012, 0.015)  # bottom of the object relative to the support surface (m)
IN_Z_TOL = -0.01  # an object's bottom may sink this far below a container's floor (m)


def _released(world: World, name: str) -> bool:
    vel = world.data.cvel[world.body[name]][3:]
    return world.touching_fingers(name) == 0 and float(np.linalg.norm(vel)) < SETTLED_SPEED


def _bottom(world: World, obj: str, local_z: float) -> float:
    """Height of `obj`'s lowest point, given its origin's height `local_z`, at the object's own (scaled) size."""
    return local_z - OBJECT_KINDS[world.task.entity(obj).kind].bottom * world.scale[obj]


def on(world: World, obj: str, support: str) -> bool:
    """`obj`'s centre is above `support`'s support area and its bottom rests at that surface's height.

    A body scaled about its origin (the object_size perturbation, `world.scale`) has its area and surface height
    scaled with it: the point is compared in the clean body's units, the heights at the scaled size."""
    area = OBJECT_KINDS[world.task.entity(support).kind].support
    s = world.scale[support]
    local = world.to_local(support, world.pos(obj))
    bottom = _bottom(world, obj, local[2])
    lo, hi = ON_Z_TOL
    return (area.contains(local[:2] / s) and area.z_low * s + lo <= bottom <= area.z_low * s + hi
            and _released(world, obj))


def inside(world: World, obj: str, container: str) -> bool:
    """`obj`'s centre lies inside `container`'s inner area and its bottom between the floor and the rim (both at
    the container's scaled size, as in `on`)."""
    kind = OBJECT_KINDS[world.task.entity(container).kind]
    area, s = kind.container, world.scale[container]
    local = world.to_local(container, world.pos(obj), kind.container_body)
    bottom = _bottom(world, obj, local[2])
    return (area.contains(local[:2] / s) and area.z_low * s + IN_Z_TOL <= bottom <= area.z_high * s
            and _released(world, obj))


def is_open(world: World, drawer: str) -> bool:
    return world.articulation(drawer) >= OPEN_FRACTION * DRAWER_TRAVEL


def is_closed(world: World, drawer: str) -> bool:
    return world.articulation(drawer) <= CLOSED_GAP


def turned_on(world: World, stove: str) -> bool:
    return world.articulation(stove) >= KNOB_ON


_EVAL = {"On": on, "In": inside, "Open": is_open, "Close": is_closed, "TurnOn": turned_on}


def holds(world: World, predicate: Predicate) -> bool:
    """Whether `predicate` holds in the world's current state."""
    return _EVAL[predicate.name](world, *predicate.args)


def goal_held(world: World, goal: tuple[Predicate, ...]) -> tuple[bool, ...]:
    """Which predicates of the goal conjunction hold now, in the goal's order (the goal is reached when all do)."""
    return tuple(bool(holds(world, p)) for p in goal)
