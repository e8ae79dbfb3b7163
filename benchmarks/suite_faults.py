"""The suite faults that v1 fixed, measured against v0's behaviour swapped back in (docs/RESULTS.md, section 1).

    MUJOCO_GL=egl python benchmarks/suite_faults.py

1. Roll/pitch ratchet: tilt after full-speed sideways steps with a zero rotation action, with the rotation
   composed onto the measured orientation (v0) and onto the commanded one (v1).
2. Occlusion and framing: the fewest pixels any task object covers in the 64 px agentview (every task, init
   states 0-2), with v0's camera and gripper start and with v1's.
"""

from __future__ import annotations

import re
from contextlib import contextmanager

import mujoco
import numpy as np

import rynn.sim as rs
import rynn.sim.init_states as init_states
import rynn.sim.scene as scene
from rynn.sim.env import FINGER_OPEN, POS_SCALE, ROT_SCALE, WORKSPACE, RynnEnv, axis_angle_to_quat

V0_CAMERA = '<camera name="agentview" pos="0 -0.52 0.46" xyaxes="1 0 0 0 0.633 0.774" fovy="66"/>'
V0_GRIPPER_HOME = (0.0, -0.12, 0.22)


def v0_apply_action(self: RynnEnv, a: np.ndarray) -> None:
    """v0's action: rotation composed onto the measured eef orientation."""
    w, d = self.world, self.data
    d.mocap_pos[w.mocap_target] = np.clip(w.eef_pos + POS_SCALE * a[:3], WORKSPACE[0], WORKSPACE[1])
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, axis_angle_to_quat(ROT_SCALE * a[3:6]), w.eef_quat)
    mujoco.mju_normalize4(quat)
    d.mocap_quat[w.mocap_target] = quat
    d.ctrl[:] = FINGER_OPEN * (1.0 - a[6]) / 2.0


@contextmanager
def v0_scene():
    """v0's agentview camera and gripper start, patched in for the duration."""
    xml, home = scene.scene_xml, init_states.GRIPPER_HOME
    scene.scene_xml = lambda task: re.sub(r'<camera name="agentview"[^>]*/>', V0_CAMERA, xml(task))
    init_states.GRIPPER_HOME = V0_GRIPPER_HOME
    try:
        yield
    finally:
        scene.scene_xml, init_states.GRIPPER_HOME = xml, home


def tilt(env) -> float:
    z = env.unwrapped.data.xmat[env.unwrapped.world.gripper].reshape(3, 3)[:, 2]
    return float(np.arccos(np.clip(z[2], -1.0, 1.0)))


def ratchet(apply_action=None) -> tuple[float, float]:
    """(tilt after 6 full-speed sideways steps, tilt after 100 sideways steps and 10 still ones)."""
    original = RynnEnv._apply_action
    if apply_action is not None:
        RynnEnv._apply_action = apply_action
    try:
        env = rs.make_env("spatial", 0, render=False)
        env.reset(seed=0, options={"init_state": 0})
        a = np.zeros(7)
        a[0] = 1.0
        for _ in range(6):
            env.step(a)
        six = tilt(env)
        for t in range(94):
            a[0] = 1.0 if (t // 6) % 2 else -1.0
            env.step(a)
        for _ in range(10):
            env.step(np.zeros(7))
        env.close()
        return six, tilt(env)
    finally:
        RynnEnv._apply_action = original


def fewest_object_pixels(size: int = 64) -> tuple[int, str]:
    worst = (10 ** 9, "")
    for suite in rs.list_suites():
        for task in range(len(rs.load_suite(suite).tasks)):
            env = rs.make_env(suite, task, image_size=size, segmentation=True)
            for init in (0, 1, 2):
                seg = env.reset(seed=0, options={"init_state": init})[0]["agentview_segmentation"]
                for i, name in enumerate(env.unwrapped.entity_names):
                    worst = min(worst, (int((seg == i + 1).sum()), f"{suite} task {task} init {init} {name}"))
            env.close()
    return worst


def main() -> None:
    print("| measure | v0 | v1 |\n|---|---|---|")
    (a0, b0), (a1, b1) = ratchet(v0_apply_action), ratchet()
    print(f"| tilt after 6 full-speed sideways steps, zero rotation action (rad) | {a0:.3f} | {a1:.3f} |")
    print(f"| tilt after 100 sideways + 10 still steps (rad) | {b0:.3f} | {b1:.3f} |")
    with v0_scene():
        p0, w0 = fewest_object_pixels()
    p1, w1 = fewest_object_pixels()
    print(f"| fewest pixels of a task object, 64 px agentview, 40 tasks x init 0-2 | {p0} ({w0}) | {p1} ({w1}) |")


if __name__ == "__main__":
    main()
