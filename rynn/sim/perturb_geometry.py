"""The perturbation factors that change geometry: distractor objects, fixture layout shifts and object sizes.

Each applier runs at reset, after the init state is placed and the clean model values are restored
(rynn.sim.perturb.Perturber), and draws only from its episode's random stream. None of them touches the
init-state sampler or the goal predicates: layout and object_size move and scale what the init state placed, and
the distractors are bodies no task entity, predicate, object state or segmentation id knows about (their geoms map
to segmentation id 0, like the table). The distractor bodies are compiled into the model only when the env is
created with the `distractors` factor (`distractor_xml`), so a clean env is the same model as before.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from rynn.sim.assets import COLORS, DRAWER_TRAVEL, OBJECT_KINDS
from rynn.sim.scene import TABLE_TOP
from rynn.sim.spec import TABLE_XY, TaskSpec
from rynn.sim.world import yaw_quat

if TYPE_CHECKING:
    from rynn.sim.env import RynnEnv

DISTRACTOR_KINDS = ("block", "cylinder", "bowl")  # small movable kinds: one body of each per distractor slot
DISTRACTOR_XY = (-0.30, 0.30, -0.20, 0.22)  # where a distractor's centre may go (x0, x1, y0, y1): in the agentview
DISTRACTOR_CLEARANCE = 0.02  # extra gap (m) between a distractor's footprint and any task object's, region or path
DISTRACTOR_TRIES = 200  # candidate spots per distractor; one that finds none is parked (the episode shows fewer)
FLOOR_Z = -0.75  # the floor plane (rynn.sim.scene); parked distractors rest on it, hidden under the table
PARK_SPOTS = [(x, y) for y in (-0.12, 0.12) for x in (-0.3, -0.15, 0.0, 0.15, 0.3)]  # under the table top
DRAWER_SWEEP = DRAWER_TRAVEL + 0.17  # the drawer front and the hand pulling it reach this far out of a cabinet (m)
LAYOUT_TRIES = 20  # shifts tried per fixture; a fixture none of whose shifts keeps the footprints apart stays put
# Kinds the object_size factor scales: the articulated fixtures keep their size, because their handle and knob
# positions are constants the experts and the predicates share (rynn.sim.assets.DRAWER_HANDLE, the knob body).
SIZED_KINDS = tuple(k for k, kind in OBJECT_KINDS.items() if not (kind.drawer or kind.knob))


def distractor_body(slot: int, kind: str) -> str:
    """Body name of distractor `slot`'s body of `kind`."""
    return f"distractor{slot}_{kind}"


def distractor_xml(count: int) -> str:
    """MJCF bodies of `count` distractor slots, one body of every DISTRACTOR_KINDS each (grey until an episode
    colours them); empty for count 0 so that the clean scene is unchanged."""
    return "".join(OBJECT_KINDS[kind].build(distractor_body(slot, kind), COLORS["grey"])
                   for slot in range(count) for kind in DISTRACTOR_KINDS)


def _free_adr(m: mujoco.MjModel, body: int) -> int:
    return int(m.jnt_qposadr[m.body_jntadr[body]])


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _keep_out(env: RynnEnv, radius: float) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Capsules (a, b, r) a distractor of footprint `radius` must stay out of: every entity where it is now, the
    path between the two entities of every On/In goal (a pushed plate slides along it), a drawer's sweep."""
    w, task = env.world, env.task_spec
    out = []
    for e in task.entities:
        p = w.pos(e.name)[:2]
        r = OBJECT_KINDS[e.kind].footprint + radius + DISTRACTOR_CLEARANCE
        end = p
        if OBJECT_KINDS[e.kind].drawer:
            end = w.to_world(e.name, [0.0, -DRAWER_SWEEP, 0.0])[:2]
        out.append((p, end, r))
    for goal in task.goal:
        if len(goal.args) == 2:
            a, b = (w.pos(n)[:2] for n in goal.args)
            out.append((a, b, radius + DISTRACTOR_CLEARANCE + 0.03))
    return out


def _outside_regions(env: RynnEnv, xy: np.ndarray, radius: float) -> bool:
    """Whether xy is clear of every entity's init region grown by `radius` (where any init state may put it)."""
    for e in env.task_spec.entities:
        grow = radius + OBJECT_KINDS[e.kind].footprint
        x0, x1, y0, y1 = e.region
        if x0 - grow <= xy[0] <= x1 + grow and y0 - grow <= xy[1] <= y1 + grow:
            return False
    return True


def apply_distractors(env: RynnEnv, rng: np.random.Generator, p: dict[str, Any]) -> None:
    """Place up to p['count'] distractors (kind and colour drawn per episode, never a colour of a task object) on
    free table spots; every other distractor body rests on the floor under the table."""
    m, d = env.model, env.data
    slots = len(env.distractor_bodies)
    taken = {e.color for e in env.task_spec.entities}
    colours = [c for c in COLORS if c not in taken]
    placed: list[tuple[np.ndarray, float]] = []
    chosen: dict[int, str] = {}
    for slot in range(min(int(p["count"]), slots)):
        kind = str(rng.choice(DISTRACTOR_KINDS))
        rgb = COLORS[str(rng.choice(colours))]
        yaw = float(rng.uniform(-np.pi, np.pi))
        r = OBJECT_KINDS[kind].footprint
        keep_out = _keep_out(env, r)
        for _ in range(DISTRACTOR_TRIES):
            xy = rng.uniform(DISTRACTOR_XY[::2], DISTRACTOR_XY[1::2])
            if (all(_segment_distance(xy, a, b) >= rad for a, b, rad in keep_out)
                    and all(np.linalg.norm(xy - q) >= r + qr for q, qr in placed) and _outside_regions(env, xy, r)):
                break
        else:
            continue  # no free spot: this slot stays parked
        body = env.distractor_bodies[slot][kind]
        adr = _free_adr(m, body)
        d.qpos[adr: adr + 3] = (*xy, TABLE_TOP + OBJECT_KINDS[kind].rest_z)
        d.qpos[adr + 3: adr + 7] = yaw_quat(yaw)
        m.geom_rgba[m.body_geomadr[body]: m.body_geomadr[body] + m.body_geomnum[body], :3] = rgb
        placed.append((xy, r))
        chosen[slot] = kind
    spots = iter(PARK_SPOTS)
    for slot, bodies in enumerate(env.distractor_bodies):
        for kind, body in bodies.items():
            if chosen.get(slot) != kind:
                adr = _free_adr(m, body)
                d.qpos[adr: adr + 3] = (*next(spots), FLOOR_Z + OBJECT_KINDS[kind].rest_z)
                d.qpos[adr + 3: adr + 7] = (1.0, 0.0, 0.0, 0.0)
    mujoco.mj_forward(m, d)


def _set_pose(env: RynnEnv, name: str, xy: np.ndarray, yaw: float) -> None:
    m, d = env.model, env.data
    body = env.world.body[name]
    if OBJECT_KINDS[env.task_spec.entity(name).kind].movable:
        adr = _free_adr(m, body)
        d.qpos[adr: adr + 2] = xy
        d.qpos[adr + 3: adr + 7] = yaw_quat(yaw)
    else:
        mid = m.body_mocapid[body]
        d.mocap_pos[mid, :2] = xy
        d.mocap_quat[mid] = yaw_quat(yaw)


def layout_keeps(task: TaskSpec, name: str) -> bool:
    """Whether the layout factor leaves entity `name` where the init state put it: every object the task moves
    (the first argument of a goal predicate) and every small graspable object (blocks, cylinders), so that a spatial
    task's referent keeps its relation; fixtures and the other receptacles (plate, bowl) shift."""
    kind = OBJECT_KINDS[task.entity(name).kind]
    moved_by_task = any(p.name in ("On", "In") and p.args[0] == name for p in task.goal)
    return moved_by_task or (kind.movable and kind.yaw_period > 0 and kind.container is None)


def apply_layout(env: RynnEnv, rng: np.random.Generator, p: dict[str, Any]) -> None:
    """Shift every fixture and receptacle (a kind others go on or in) by a random xy offset of the level's size,
    and turn the fixtures by a small yaw; a shift that would overlap another entity's footprint or leave the table
    is redrawn (up to LAYOUT_TRIES times, else that entity stays where the init state put it)."""
    w, task = env.world, env.task_spec
    tx0, tx1, ty0, ty1 = TABLE_XY
    for e in task.entities:
        if layout_keeps(task, e.name):
            continue
        kind = OBJECT_KINDS[e.kind]
        xy, yaw = w.pos(e.name)[:2], w.yaw(e.name)
        others = [(w.pos(o.name)[:2], OBJECT_KINDS[o.kind].footprint) for o in task.entities if o.name != e.name]
        for _ in range(LAYOUT_TRIES):
            new = xy + rng.choice([-1.0, 1.0], 2) * rng.uniform(*p["xy"], size=2)
            turn = 0.0 if kind.movable else float(np.radians(rng.choice([-1.0, 1.0]) * rng.uniform(*p["yaw_deg"])))
            if (tx0 <= new[0] <= tx1 and ty0 <= new[1] <= ty1
                    and all(np.linalg.norm(new - q) >= kind.footprint + r for q, r in others)):
                _set_pose(env, e.name, new, yaw + turn)
                mujoco.mj_forward(env.model, env.data)
                break


def _scale_body(m: mujoco.MjModel, body: int, s: float) -> None:
    """Scale a body's geoms about its origin by s (sizes, positions, bounding volumes, centre of mass, inertia
    at the same mass): what compiling the scaled MJCF gives (tests/sim/test_perturb.py checks it)."""
    g0, ng = m.body_geomadr[body], m.body_geomnum[body]
    m.geom_size[g0: g0 + ng] *= s
    m.geom_pos[g0: g0 + ng] *= s
    m.geom_rbound[g0: g0 + ng] *= s
    m.geom_aabb[g0: g0 + ng] *= s
    b0, nb = m.body_bvhadr[body], m.body_bvhnum[body]
    m.bvh_aabb[b0: b0 + nb] *= s
    m.body_ipos[body] *= s
    m.body_inertia[body] *= s * s


def apply_object_size(env: RynnEnv, rng: np.random.Generator, p: dict[str, Any]) -> None:
    """Scale every manipulated object and receptacle (SIZED_KINDS) by 1 + a random sign times uniform(lo, hi);
    a movable one is raised so that its scaled bottom still rests on the table."""
    m, d, w = env.model, env.data, env.world
    for e in env.task_spec.entities:
        s = 1.0 + float(rng.choice([-1.0, 1.0]) * rng.uniform(*p["scale"]))
        if e.kind not in SIZED_KINDS:
            continue
        body = w.body[e.name]
        _scale_body(m, body, s)
        w.scale[e.name] = s  # the predicates judge the object by its scaled size
        if OBJECT_KINDS[e.kind].movable:
            d.qpos[_free_adr(m, body) + 2] += (s - 1.0) * OBJECT_KINDS[e.kind].bottom
    mujoco.mj_forward(m, d)
