"""Skills on articulated fixtures: pull a drawer open by its handle, push it shut, turn a stove knob."""

from __future__ import annotations

import numpy as np

from rynn.sim.assets import DRAWER_HANDLE, HANDLE_REACH
from rynn.sim.experts.control import CLOSED, OPEN, Target, creep
from rynn.sim.experts.machine import Phase, Skill, hold
from rynn.sim.world import World

FINGER_HALF = 0.012  # closed fingers reach this far from the eef along the push (m)
PULL_TO = 0.125  # pull the drawer this far (m); the suites keep that sweep free
PUSH_DONE = 0.004  # the drawer counts as shut for the expert within this gap (m)
KNOB_GRASP_Z = 0.035  # eef height above the knob body origin when grasping its bar
KNOB_TARGET = 1.45  # turn the knob to this angle (rad)


def _handle(w: World, cab: str) -> np.ndarray:
    return w.to_world(cab, DRAWER_HANDLE, "/drawer")


def _out(w: World, cab: str) -> np.ndarray:
    """Unit vector (world) along which the drawer opens."""
    return w.to_world(cab, [0.0, -1.0, 0.0]) - w.pos(cab)


def open_drawer(world: World, cab: str) -> Skill:
    """Grasp the handle from above, pull the drawer out, let go and lift."""
    up = np.array([0.0, 0.0, 1.0])

    def yaw(w: World) -> float:  # fingers close across the handle; the palm stays clear of the cabinet top
        return w.yaw(cab) + np.pi / 2

    def pull(w: World) -> Target:
        remaining = PULL_TO + 0.02 - w.articulation(cab)
        return Target(_handle(w, cab) + _out(w, cab) * remaining, yaw(w), CLOSED, tol=0.0, speed=0.5)

    phases = [
        Phase("approach", lambda w: Target(_handle(w, cab) + up * 0.07, yaw(w), OPEN, tol=0.015)),
        Phase("descend", lambda w: Target(_handle(w, cab), yaw(w), OPEN, tol=0.006,
                                          speed=0.6)),
        Phase("close", lambda w: creep(w, yaw(w), CLOSED), done=hold(3)),
        Phase("pull", pull, done=lambda w, n: w.articulation(cab) >= PULL_TO - 0.005,
              check=lambda w: w.touching_fingers(cab) == 2),
        Phase("release", lambda w: creep(w, yaw(w), OPEN), done=hold(3)),
        Phase("retreat", lambda w: Target(_handle(w, cab) + up * 0.08, yaw(w), OPEN, tol=0.02)),
    ]
    return Skill(f"open_drawer({cab})", phases)


def close_drawer(world: World, cab: str) -> Skill:
    """Put the closed fingers in front of the handle and push the drawer shut."""
    up = np.array([0.0, 0.0, 1.0])

    def yaw(w: World) -> float:
        return w.yaw(cab) + np.pi / 2  # palm across the drawer: it stays clear of the cabinet top

    def front(w: World, dz: float) -> Target:
        return Target(_handle(w, cab) + _out(w, cab) * (HANDLE_REACH + FINGER_HALF + 0.02) + up * dz, yaw(w),
                      CLOSED, tol=0.012)

    def push_in(w: World) -> Target:
        shut = _handle(w, cab) - _out(w, cab) * w.articulation(cab)
        return Target(shut + _out(w, cab) * (HANDLE_REACH + FINGER_HALF - 0.008), yaw(w), CLOSED, tol=0.0, speed=0.6)

    phases = [
        Phase("approach", lambda w: front(w, 0.07)),
        Phase("descend", lambda w: front(w, 0.0)),
        Phase("push", push_in, done=lambda w, n: w.articulation(cab) <= PUSH_DONE),
        Phase("retreat", lambda w: Target(_handle(w, cab) + _out(w, cab) * 0.05 + up * 0.07, yaw(w), CLOSED,
                                          tol=0.02)),
    ]
    return Skill(f"close_drawer({cab})", phases)


def turn_knob(world: World, stove: str) -> Skill:
    """Grasp the knob's bar from above and twist the gripper until the knob points to 'on'."""
    up = np.array([0.0, 0.0, 1.0])

    def knob(w: World) -> np.ndarray:
        return w.to_world(stove, [0.0, 0.0, 0.0], "/knob")

    def bar_yaw(w: World) -> float:
        return w.yaw(stove) + w.articulation(stove)

    phases = [
        Phase("approach", lambda w: Target(knob(w) + up * 0.11, bar_yaw(w), OPEN, tol=0.015)),
        Phase("descend", lambda w: Target(knob(w) + up * KNOB_GRASP_Z, bar_yaw(w), OPEN, tol=0.005, speed=0.6)),
        Phase("close", lambda w: creep(w, bar_yaw(w), CLOSED), done=hold(3)),
        Phase("twist", lambda w: Target(knob(w) + up * KNOB_GRASP_Z, w.yaw(stove) + KNOB_TARGET, CLOSED),
              done=lambda w, n: w.articulation(stove) >= KNOB_TARGET - 0.1,
              check=lambda w: w.touching_fingers(stove) == 2),
        Phase("release", lambda w: creep(w, bar_yaw(w), OPEN), done=hold(3)),
        Phase("retreat", lambda w: Target(knob(w) + up * 0.1, bar_yaw(w), OPEN, tol=0.02)),
    ]
    return Skill(f"turn_knob({stove})", phases)
