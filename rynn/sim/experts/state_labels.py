"""DAgger labels read from the state alone: the pick-and-place phase is decided at every step from what the
simulator shows, never from the path that led there.

The scripted expert (rynn.sim.experts.ScriptedExpert) is a state machine: its phase, retries and drop point are
memory. Asked from a policy's states it answers from its own plan, so when the policy closed the fingers on the
block itself, the expert, still in its approach, labels an open gripper: 75% of the DAgger frames whose fingers
hold the block say open, against none of the demos' (docs/RESULTS.md section 17). `StateLabeller` instead reads,
every step:

- the fingers hold the object (both touch it): lift it straight up to the travel height, carry it there over the
  drop point, lower it, and open once its bottom is at the release gap above the surface;
- they do not, and the goal predicate already holds: rise with the fingers open (the scripted expert's end);
- they do not, the fingertips are at the grasp pose and the fingers not closed on nothing: close;
- else, the fingers open: descend onto the grasp pose once the gripper is over the object, and before that move
  over it sideways at the gripper's own height (kept CORRECTIVE_CLEARANCE above the grasp height and at most the
  travel height), the corrective approach of pick_place.

Targets, tolerances and speeds are pick_place's, so on the demos' own path the labels are the demos' actions up to
where a phase ends (checked in tests/sim/test_experts.py). Only pick-and-place predicates (On onto a non-mat, In a
container at least as wide as the open fingers) are read this way; for the others (push, drawers, knobs, narrow
containers) the labeller asks the scripted corrective expert, which keeps its memory for them.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from rynn.sim.assets import OBJECT_KINDS
from rynn.sim.experts.control import CLOSED, OPEN, Target, action_towards, creep, nearest_yaw
from rynn.sim.experts.pick_place import (RELEASE_GAP, corrective_height, free_spot, grasp_position, place_point,
                                         travel_height)
from rynn.sim.predicates import holds
from rynn.sim.scene import FINGER_OPEN, FINGER_WIDTH
from rynn.sim.world import World, quat_yaw

APPROACH_TOL = 0.025  # pick_place's approach tolerance: over the object once the xy error is below it (m)
CARRY_TOL = 0.015  # pick_place's carry tolerance: over the drop point (m)
LOWER_SLACK = 0.03  # while below the travel height, lowering goes on up to this xy error (m): no lift mid-descent
LIFT_SLACK = 0.02  # pick_place's lift tolerance: at the travel height once within it (m)
GRASP_XY = 0.01  # the fingertips are at the grasp pose: within this xy ...
GRASP_Z = (-0.01, 0.012)  # ... and this z band around the grasp height (the close creeps up 2 mm a step) (m)
EMPTY = 0.01  # finger slide (m from the centre) below which closed fingers hold nothing


def pick_place_label(world: World, obj: str, dest: str, mode: str) -> np.ndarray:
    """The pick-and-place action for `obj` onto (`mode='on'`) or into `dest`, read from `world` alone."""
    kind = OBJECT_KINDS[world.task.entity(obj).kind]
    dest_kind = OBJECT_KINDS[world.task.entity(dest).kind]
    preferred = world.yaw(dest) + np.pi / 2 if dest_kind.drawer and mode == "in" else 0.0
    zt, eef = travel_height(world), world.eef_pos
    if world.touching_fingers(obj) == 2:
        yaw = quat_yaw(world.eef_quat)
        drop = free_spot(world, obj, dest, place_point(world, dest, mode)[0], yaw)
        error = float(np.linalg.norm(eef[:2] - drop))
        below = eef[2] < zt - LIFT_SLACK
        if error > CARRY_TOL and not (below and error <= LOWER_SLACK):
            if below:  # lift straight up first, as pick_place's lift phase
                return action_towards(world, Target([*eef[:2], zt], yaw, CLOSED, tol=LIFT_SLACK))
            return action_towards(world, Target([*drop, zt], yaw, CLOSED, tol=CARRY_TOL))
        _, surface = place_point(world, dest, mode)
        gap = world.pos(obj)[2] - kind.bottom - surface
        if gap <= RELEASE_GAP:
            return action_towards(world, creep(world, yaw, OPEN))
        lowered = np.array([*drop, eef[2] + surface + RELEASE_GAP - (world.pos(obj)[2] - kind.bottom)])
        return action_towards(world, Target(lowered, yaw, CLOSED, tol=0.006, speed=0.5))
    yaw = nearest_yaw(world.yaw(obj), kind.yaw_period, preferred)
    grasp = grasp_position(world, obj)
    error = float(np.linalg.norm(eef[:2] - grasp[:2]))
    dz = eef[2] - grasp[2]
    if error <= GRASP_XY and GRASP_Z[0] <= dz <= GRASP_Z[1] and world.fingers.min() >= EMPTY:
        return action_towards(world, creep(world, yaw, CLOSED))
    if error <= APPROACH_TOL:
        return action_towards(world, Target(grasp, yaw, OPEN, tol=0.006, speed=0.6))
    return action_towards(world, Target([*grasp[:2], corrective_height(world, grasp[2])], yaw, OPEN, tol=APPROACH_TOL))


def reads_state(world: World, name: str, args: tuple[str, ...]) -> bool:
    """Whether predicate (name, args) is a pick-and-place that `pick_place_label` answers (skill_for's choice). A
    container narrower than the open fingers is not: pick_place lets go above its rim, once the lowering stalls."""
    if name == "In":
        area = OBJECT_KINDS[world.task.entity(args[1]).kind].container
        return min(area.size) >= FINGER_OPEN + FINGER_WIDTH
    if name != "On":
        return False
    obj, dest = args
    return not (OBJECT_KINDS[world.task.entity(dest).kind].name == "mat"
                and not OBJECT_KINDS[world.task.entity(obj).kind].yaw_period)


class StateLabeller:
    """The labeller of a `--driver-labels state` recording (see the module docstring): reset() and
    select_action(obs), as an expert."""

    def __init__(self, env: gym.Env) -> None:
        from rynn.sim.experts import ScriptedExpert

        self.env = env.unwrapped
        self.fallback = ScriptedExpert(env, corrective=True)

    def reset(self) -> None:
        self.fallback.reset()

    def select_action(self, obs: Any = None) -> np.ndarray:
        world: World = self.env.world
        for p in world.task.goal:
            if holds(world, p):
                continue
            if reads_state(world, p.name, p.args):
                return pick_place_label(world, *p.args, "on" if p.name == "On" else "in").astype(np.float32)
            return self.fallback.select_action(obs)
        up = Target(world.eef_pos + np.array([0.0, 0.0, 0.02]), quat_yaw(world.eef_quat), OPEN)
        return action_towards(world, up).astype(np.float32)
