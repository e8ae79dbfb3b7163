"""Skills that move objects: pick-and-place (On / In) and pushing a plate onto a mat."""

from __future__ import annotations

import numpy as np

from rynn.sim.assets import OBJECT_KINDS, PLATE_RADIUS
from rynn.sim.experts.control import CLOSED, OPEN, Target, creep, nearest_yaw, reached
from rynn.sim.experts.machine import Phase, Skill, hold
from rynn.sim.scene import FINGER_OPEN, FINGER_TIP, FINGER_WIDTH
from rynn.sim.world import World, quat_yaw

DRAWER_DROP_Y = -0.16  # drop point in front of the cabinet (cabinet frame y): clear of its top plate
STALL = 0.001  # lowering stops once the eef moved down less than this in a step (m)
RELEASE_GAP = 0.008  # the object's bottom is released this far above its target surface (m)
SPOT_OFFSET = 0.045  # drop points in a basket: its centre and four points this far off it (m)
PUSH_RADIUS = PLATE_RADIUS + FINGER_WIDTH  # eef distance from the plate centre while pushing (m)
WIDE = 0.06  # containers at least this wide (half size, m) get several drop points
CORRECTIVE_CLEARANCE = 0.04  # a corrective approach moves at least this far above the grasp height (m)


def travel_height(world: World) -> float:
    """Height the eef moves at between objects: clears the cabinet when the scene has one."""
    return 0.22 if any(OBJECT_KINDS[e.kind].drawer for e in world.task.entities) else 0.14


def place_point(world: World, dest: str, mode: str) -> tuple[np.ndarray, float]:
    """World xy of where an object is dropped on/in `dest`, and the world height of the surface it lands on."""
    kind = OBJECT_KINDS[world.task.entity(dest).kind]
    if mode == "on":
        area = kind.support
        p = world.to_world(dest, [*area.center, area.z_low])
        return p[:2], float(p[2])
    area = kind.container
    if kind.drawer:
        xy = world.to_world(dest, [0.0, DRAWER_DROP_Y, 0.0])[:2]
        floor = world.to_world(dest, [0.0, 0.0, area.z_low], kind.container_body)[2]
        return xy, float(floor)
    p = world.to_world(dest, [*area.center, area.z_low], kind.container_body)
    return p[:2], float(p[2])


def free_spot(world: World, obj: str, dest: str, xy: np.ndarray, yaw: float) -> np.ndarray:
    """Drop point in a wide container: its centre, or, if something lies in it already, the point farthest
    from those objects among the centre and two points off it along the palm (the fingers open across the
    palm, so an offset that way would push them into a wall)."""
    kind = OBJECT_KINDS[world.task.entity(dest).kind]
    area = kind.container
    if area is None or area.shape != "box" or min(area.size) < WIDE or kind.drawer:
        return xy
    inside = [e.name for e in world.task.entities if OBJECT_KINDS[e.kind].movable and e.name != obj
              and area.contains(world.to_local(dest, world.pos(e.name))[:2])]
    others = [world.pos(name)[:2] for name in inside]
    reach = min(SPOT_OFFSET, min(area.size) - OBJECT_KINDS[world.task.entity(obj).kind].radius - 0.01)
    if not others or reach <= 0:
        return xy
    along = np.array([np.cos(yaw), np.sin(yaw)])
    candidates = [xy, xy + reach * along, xy - reach * along]
    return max(candidates, key=lambda c: min(float(np.linalg.norm(c - o)) for o in others))


def grasp_position(world: World, obj: str) -> np.ndarray:
    """Where the eef grasps `obj` from above: over its origin, at its grasp height, the fingertips off the table."""
    p, kind = world.pos(obj), OBJECT_KINDS[world.task.entity(obj).kind]
    return np.array([p[0], p[1], max(p[2] + kind.grasp_z, FINGER_TIP + 0.004)])


def corrective_height(world: World, grasp_z: float) -> float:
    """A corrective approach's height: the eef's own, kept CORRECTIVE_CLEARANCE above the grasp, at most the travel
    height."""
    return float(min(travel_height(world), max(world.eef_pos[2], grasp_z + CORRECTIVE_CLEARANCE)))


def pick_place(world: World, obj: str, dest: str, mode: str, corrective: bool = False) -> Skill:
    """Grasp `obj` from above, carry it at travel height and release it on (`mode='on'`) or in `dest`.

    `corrective` (DAgger labels, never the demos' expert): the approach moves sideways at the gripper's own height
    (kept CORRECTIVE_CLEARANCE above the grasp height and at most the travel height) instead of rising to the travel
    height first, so from a state below it beside the object the label is the correction, not a detour."""
    kind = OBJECT_KINDS[world.task.entity(obj).kind]
    dest_kind = OBJECT_KINDS[world.task.entity(dest).kind]
    preferred = world.yaw(dest) + np.pi / 2 if dest_kind.drawer and mode == "in" else 0.0
    zt = travel_height(world)
    narrow = mode == "in" and min(dest_kind.container.size) < FINGER_OPEN + FINGER_WIDTH
    mem: dict[str, float] = {}

    def grasp_yaw(w: World) -> float:
        return nearest_yaw(w.yaw(obj), kind.yaw_period, preferred)

    def grasp_pos(w: World) -> np.ndarray:
        return grasp_position(w, obj)

    def held(w: World) -> bool:
        mem["yaw"] = quat_yaw(w.eef_quat)
        return w.touching_fingers(obj) == 2

    def drop_xy(w: World) -> np.ndarray:
        if "x" not in mem:  # chosen once, when the carry starts
            mem["x"], mem["y"] = free_spot(w, obj, dest, place_point(w, dest, mode)[0], mem["yaw"])
        return np.array([mem["x"], mem["y"]])

    def lowered(w: World) -> np.ndarray:
        _, surface = place_point(w, dest, mode)
        bottom = w.pos(obj)[2] - kind.bottom
        z = w.eef_pos[2] + surface + RELEASE_GAP - bottom
        if narrow:  # opening fingers would wedge against the walls: let go with the fingertips above the rim
            rim = w.to_world(dest, [0.0, 0.0, dest_kind.container.z_high], dest_kind.container_body)[2]
            z = max(z, rim + FINGER_TIP + RELEASE_GAP)
        return np.array([*drop_xy(w), z])

    def lower_target(w: World) -> Target:
        return Target(lowered(w), mem["yaw"], CLOSED, tol=0.006, speed=0.5)

    def landed(w: World, steps: int) -> bool:  # reached, or resting on something in the way (stalled)
        last, mem["z"] = mem.get("z", np.inf), float(w.eef_pos[2])
        return reached(w, lower_target(w)) or (steps >= 2 and last - mem["z"] < STALL)

    def approach_z(w: World) -> float:
        return corrective_height(w, grasp_pos(w)[2]) if corrective else zt

    phases = [
        Phase("approach", lambda w: Target([*w.pos(obj)[:2], approach_z(w)], grasp_yaw(w), OPEN, tol=0.025)),
        Phase("descend", lambda w: Target(grasp_pos(w), grasp_yaw(w), OPEN, tol=0.006, speed=0.6)),
        Phase("close", lambda w: creep(w, grasp_yaw(w), CLOSED), done=hold(3)),
        Phase("lift", lambda w: Target([*w.eef_pos[:2], zt], mem["yaw"], CLOSED, tol=0.02), check=held),
        Phase("carry", lambda w: Target([*drop_xy(w), zt], mem["yaw"], CLOSED, tol=0.015), check=held),
        Phase("lower", lower_target, done=landed, check=held),
        Phase("release", lambda w: creep(w, mem["yaw"], OPEN), done=hold(3)),
        Phase("retreat", lambda w: Target([*w.eef_pos[:2], w.eef_pos[2] + 0.05], mem["yaw"], OPEN, tol=0.01),
              done=lambda w, n: n >= 2),
    ]
    return Skill(f"pick_place({obj}, {dest}, {mode})", phases)


def push(world: World, obj: str, dest: str) -> Skill:
    """Push `obj` (a plate) along the table until its centre is over `dest` (a mat), fingers closed."""
    zt = travel_height(world)

    def direction(w: World) -> tuple[np.ndarray, float]:
        d = w.pos(dest)[:2] - w.pos(obj)[:2]
        dist = float(np.linalg.norm(d))
        return d / max(dist, 1e-6), dist

    def yaw(w: World) -> float:  # palm along the push direction: narrowest sweep
        u, _ = direction(w)
        return float(np.arctan2(u[1], u[0]) - np.pi / 2)

    def behind(w: World, back: float, z: float) -> Target:
        u, _ = direction(w)
        return Target([*(w.pos(obj)[:2] - u * back), z], yaw(w), CLOSED, tol=0.015)

    def pushing(w: World) -> Target:
        u, dist = direction(w)
        xy = w.pos(obj)[:2] - u * PUSH_RADIUS + u * min(0.025, dist)
        return Target([*xy, FINGER_TIP + 0.003], yaw(w), CLOSED, tol=0.0, speed=0.35)

    phases = [
        Phase("approach", lambda w: behind(w, PUSH_RADIUS + 0.04, 0.06)),
        Phase("lower", lambda w: behind(w, PUSH_RADIUS + 0.03, FINGER_TIP + 0.004)),
        Phase("push", pushing, done=lambda w, n: direction(w)[1] < 0.025),
        Phase("retreat", lambda w: Target([*w.eef_pos[:2], 0.1], yaw(w), CLOSED, tol=0.02)),
    ]
    return Skill(f"push({obj}, {dest})", phases)
