"""Closed-loop pose control shared by the skills: turn a target eef pose into one env action."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from rynn.constants import ACTION_DIM, GRIPPER
from rynn.sim.env import POS_SCALE, ROT_SCALE, quat_to_axis_angle
from rynn.sim.world import World, yaw_quat

OPEN, CLOSED = -1.0, 1.0
CREEP = 0.002  # m per step the eef rises while the fingers close or open: no step is a pure wait


@dataclass
class Target:
    """A waypoint: eef position, eef yaw, gripper command, and how close counts as reached."""

    pos: np.ndarray
    yaw: float
    grip: float
    tol: float = 0.01
    speed: float = 0.8  # largest translation action norm


def wrap(angle: float) -> float:
    """`angle` wrapped to (-pi, pi]."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def nearest_yaw(yaw: float, period: float, preferred: float) -> float:
    """The angle yaw + k * period closest to `preferred` (the grasp yaws of a symmetric object)."""
    if period <= 0 or period >= 2 * np.pi:
        return preferred
    k = np.round((preferred - yaw) / period)
    return float(yaw + k * period)


def rotation_error(world: World, yaw: float, commanded: bool = False) -> np.ndarray:
    """World-frame axis-angle taking the measured eef orientation (or, with `commanded`, the orientation the env
    composes rotation actions onto) to upright-with-`yaw`."""
    q_err, q_inv = np.zeros(4), np.zeros(4)
    mujoco.mju_negQuat(q_inv, world.target_quat if commanded else world.eef_quat)
    mujoco.mju_mulQuat(q_err, yaw_quat(yaw), q_inv)
    return quat_to_axis_angle(q_err)


def action_towards(world: World, target: Target) -> np.ndarray:
    """One action moving the eef toward `target` (deadbeat within the speed limit)."""
    a = np.zeros(ACTION_DIM)
    dp = (np.asarray(target.pos) - world.eef_pos) / POS_SCALE
    norm = float(np.linalg.norm(dp))
    a[:3] = dp * min(1.0, target.speed / norm) if norm > 1e-9 else 0.0
    rot = rotation_error(world, target.yaw, commanded=True) / ROT_SCALE
    a[3:6] = np.clip(rot, -1.0, 1.0)
    a[GRIPPER] = target.grip
    return a


def reached(world: World, target: Target, yaw_tol: float = 0.08) -> bool:
    """Whether the eef is within `target.tol` of the target position and `yaw_tol` of its orientation."""
    close = np.linalg.norm(np.asarray(target.pos) - world.eef_pos) <= target.tol
    return bool(close and np.linalg.norm(rotation_error(world, target.yaw)) <= yaw_tol)


def creep(world: World, yaw: float, grip: float) -> Target:
    """Rise slowly in place while the fingers move to `grip` (closing on or letting go of something)."""
    return Target(world.eef_pos + np.array([0.0, 0.0, CREEP]), yaw, grip)
