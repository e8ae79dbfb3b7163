"""Named access to a task's simulator state: entity poses, articulations, gripper and contacts.

The env, the goal predicates and the scripted experts all read the simulation through this one class.
"""

from __future__ import annotations

import mujoco
import numpy as np

from rynn.sim.assets import OBJECT_KINDS
from rynn.sim.init_states import InitState
from rynn.sim.scene import TABLE_HALF, TABLE_THICKNESS, TABLE_TOP
from rynn.sim.spec import TaskSpec


def yaw_quat(yaw: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation by `yaw` about the world z axis."""
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def quat_yaw(quat: np.ndarray) -> float:
    """Yaw (rotation about z) of quaternion (w, x, y, z)."""
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


class World:
    """A task's MjModel/MjData with lookups by entity name."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, task: TaskSpec):
        self.model, self.data, self.task = model, data, task
        self.body = {e.name: model.body(e.name).id for e in task.entities}
        self.gripper = model.body("gripper").id
        self.mocap_target = model.body_mocapid[model.body("gripper_target").id]
        self.finger_qpos = [model.jnt_qposadr[model.joint(n).id] for n in ("finger_left", "finger_right")]
        self.finger_geoms = {model.geom("finger_left").id, model.geom("finger_right").id}
        self.joint = {}  # entity -> qpos address of its articulation (drawer slide / knob hinge)
        for e in task.entities:
            kind = OBJECT_KINDS[e.kind]
            if kind.drawer or kind.knob:
                jname = f"{e.name}/slide" if kind.drawer else f"{e.name}/hinge"
                self.joint[e.name] = model.jnt_qposadr[model.joint(jname).id]
        # entity -> uniform scale of its body about its origin (the object_size perturbation; 1.0 when clean): the
        # predicates read the scaled heights and areas, so a scaled object is judged by its own size
        self.scale = {e.name: 1.0 for e in task.entities}
        root = model.body_rootid
        self.entity_of_geom = np.full(model.ngeom, -1, dtype=np.int64)  # geom -> entity index (-1: none)
        for i, e in enumerate(task.entities):
            self.entity_of_geom[root[model.geom_bodyid] == self.body[e.name]] = i

    # --- poses -------------------------------------------------------------------------------------------
    def pos(self, name: str) -> np.ndarray:
        """World position of entity `name`'s body origin."""
        return self.data.xpos[self.body[name]].copy()

    def yaw(self, name: str) -> float:
        """Yaw of entity `name`."""
        return quat_yaw(self.data.xquat[self.body[name]])

    def to_local(self, name: str, point: np.ndarray, body_suffix: str = "") -> np.ndarray:
        """`point` (world) expressed in the frame of entity `name` (or of its sub-body `name + body_suffix`)."""
        bid = self.model.body(name + body_suffix).id if body_suffix else self.body[name]
        return self.data.xmat[bid].reshape(3, 3).T @ (np.asarray(point) - self.data.xpos[bid])

    def to_world(self, name: str, local: np.ndarray, body_suffix: str = "") -> np.ndarray:
        """`local` (in the frame of entity `name`, or of its sub-body `name + body_suffix`) in world coordinates."""
        bid = self.model.body(name + body_suffix).id if body_suffix else self.body[name]
        return self.data.xmat[bid].reshape(3, 3) @ np.asarray(local, dtype=float) + self.data.xpos[bid]

    def articulation(self, name: str) -> float:
        """Drawer opening (m) or knob angle (rad) of entity `name`."""
        return float(self.data.qpos[self.joint[name]])

    @property
    def eef_pos(self) -> np.ndarray:
        return self.data.xpos[self.gripper].copy()

    @property
    def eef_quat(self) -> np.ndarray:
        return self.data.xquat[self.gripper].copy()

    @property
    def target_quat(self) -> np.ndarray:
        """The commanded eef orientation (the mocap target the gripper is welded to)."""
        return self.data.mocap_quat[self.mocap_target].copy()

    @property
    def fingers(self) -> np.ndarray:
        """The two finger slide positions (m from the centre; 0 closed)."""
        return self.data.qpos[self.finger_qpos].copy()

    # --- contacts ----------------------------------------------------------------------------------------
    def touching_fingers(self, name: str) -> int:
        """How many fingers (0, 1, 2) touch entity `name`."""
        idx = [e.name for e in self.task.entities].index(name)
        touched = set()
        for c in self.data.contact[: self.data.ncon]:
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if a in self.finger_geoms and self.entity_of_geom[b] == idx:
                    touched.add(a)
        return len(touched)

    def lowest_object_z(self, over_table: bool = True) -> float:
        """Height of the lowest point of any movable entity's geoms (boxes and cylinders, in any orientation);
        with `over_table`, only geoms over the table top and above its underside count (an object pushed off the
        edge may fall to the floor; one that sinks into the table top is a physics failure)."""
        movable = [i for i, e in enumerate(self.task.entities) if OBJECT_KINDS[e.kind].movable]
        lowest = TABLE_TOP
        for g in np.flatnonzero(np.isin(self.entity_of_geom, movable)):
            xyz = self.data.geom_xpos[g]
            if over_table and (np.any(np.abs(xyz[:2]) > TABLE_HALF) or xyz[2] < TABLE_TOP - TABLE_THICKNESS):
                continue
            z_axis = self.data.geom_xmat[g].reshape(3, 3)[2]  # world z of the geom's local axes
            size = self.model.geom_size[g]
            if self.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                reach = float(np.abs(z_axis) @ size)
            else:  # cylinder: radius across, half-length along its axis
                reach = size[0] * float(np.sqrt(max(0.0, 1 - z_axis[2] ** 2))) + size[1] * abs(z_axis[2])
            lowest = min(lowest, float(self.data.geom_xpos[g][2]) - reach)
        return lowest

    # --- init state --------------------------------------------------------------------------------------
    def apply(self, state: InitState) -> None:
        """Reset the data and pose everything as in `state` (objects at rest on the table)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        for e in self.task.entities:
            x, y, yaw = state.poses[e.name]
            kind = OBJECT_KINDS[e.kind]
            if kind.movable:
                adr = m.jnt_qposadr[m.body_jntadr[self.body[e.name]]]
                d.qpos[adr: adr + 3] = (x, y, TABLE_TOP + kind.rest_z)
                d.qpos[adr + 3: adr + 7] = yaw_quat(yaw)
            else:
                mid = m.body_mocapid[self.body[e.name]]
                d.mocap_pos[mid] = (x, y, TABLE_TOP)
                d.mocap_quat[mid] = yaw_quat(yaw)
            if e.name in self.joint:
                d.qpos[self.joint[e.name]] = e.joint
        adr = m.jnt_qposadr[m.body_jntadr[self.gripper]]
        d.qpos[adr: adr + 3] = state.gripper_pos
        d.qpos[adr + 3: adr + 7] = (1.0, 0.0, 0.0, 0.0)
        d.mocap_pos[self.mocap_target] = state.gripper_pos
        d.mocap_quat[self.mocap_target] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mj_forward(m, d)
