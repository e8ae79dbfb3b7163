"""The tabletop scene of a task as MJCF: table, mocap-welded parallel gripper, cameras and the task's objects.

No meshes and no shadows: rendering on CPU (llvmpipe) is the bottleneck of the whole pipeline.
"""

from __future__ import annotations

import mujoco

from rynn.constants import VIEWS
from rynn.sim.assets import COLORS, OBJECT_KINDS
from rynn.sim.spec import TaskSpec

TIMESTEP = 0.002  # physics step (s)
CONTROL_DT = 0.05  # 20 Hz control
N_SUBSTEPS = round(CONTROL_DT / TIMESTEP)
FINGER_OPEN = 0.06  # finger slide position when fully open (m from the centre); 0 is closed
FINGER_TIP = 0.01  # fingertips reach this far below the gripper centre (the eef point)
FINGER_WIDTH = 0.012  # finger thickness along the closing direction (m)
# eef start position (m): above the far side of the table, outside the agentview and in front of nothing it could
# hide (v0 started over the middle of the table, where it hid the target block of spatial tasks 0 and 8)
GRIPPER_HOME = (0.0, 0.22, 0.30)
TABLE_TOP = 0.0
AGENTVIEW, WRIST = VIEWS  # camera names
MAX_IMAGE_SIZE = 640  # offscreen framebuffer size (px)
TABLE_HALF = (0.42, 0.32)  # table top half extents in x and y (m)
TABLE_THICKNESS = 0.05

# The agentview looks down 66 degrees so that the table fills the frame (v0's 39 degrees left 30% of it sky and
# floor) while every init region stays in view: at 64 px no task object covers fewer than 15 px (v0: 0).
_AGENT_UP = "0.9135 0.4067"  # the camera's y axis (0, sin 66, cos 66)

_HEADER = f"""
<mujoco model="rynn_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="elliptic" impratio="4"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="{MAX_IMAGE_SIZE}" offheight="{MAX_IMAGE_SIZE}"/>
    <map znear="0.01"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.05 0.05 0.05"/>
  </visual>
  <asset>
    <texture name="wood" type="2d" builtin="checker" rgb1="0.62 0.5 0.38" rgb2="0.58 0.46 0.34"
             width="32" height="32"/>
    <material name="table" texture="wood" texrepeat="4 4"/>
  </asset>
  <default>
    <geom condim="4" friction="1 0.01 0.0005" solref="0.008 1" solimp="0.95 0.99 0.001"/>
  </default>
"""

_GRIPPER = f"""
    <body name="gripper_target" mocap="true" pos="{GRIPPER_HOME[0]} {GRIPPER_HOME[1]} {GRIPPER_HOME[2]}"/>
    <body name="gripper" pos="{GRIPPER_HOME[0]} {GRIPPER_HOME[1]} {GRIPPER_HOME[2]}" gravcomp="1">
      <freejoint name="gripper/free"/>
      <geom name="palm" type="box" size="0.015 0.075 0.01" pos="0 0 0.06" mass="0.3" rgba="0.3 0.3 0.33 1"/>
      <geom name="wrist_link" type="cylinder" size="0.022 0.03" pos="0 0 0.1" mass="0.1" rgba="0.7 0.7 0.72 1"/>
      <camera name="{WRIST}" pos="-0.04 0 0.06" xyaxes="0 -1 0 0.868 0 0.496" fovy="85"/>
      <body name="finger_left" gravcomp="1">
        <joint name="finger_left" type="slide" axis="0 1 0" range="0 {FINGER_OPEN}" damping="30" armature="0.2"/>
        <geom name="finger_left" type="box" size="0.012 {FINGER_WIDTH / 2} 0.03" pos="0 {FINGER_WIDTH / 2} 0.02"
              mass="0.02" friction="2 0.05 0.001" condim="6" solref="0.004 1" solimp="0.99 0.999 0.0005" rgba="0.15 0.15 0.15 1"/>
      </body>
      <body name="finger_right" gravcomp="1">
        <joint name="finger_right" type="slide" axis="0 -1 0" range="0 {FINGER_OPEN}" damping="30" armature="0.2"/>
        <geom name="finger_right" type="box" size="0.012 {FINGER_WIDTH / 2} 0.03" pos="0 {-FINGER_WIDTH / 2} 0.02"
              mass="0.02" friction="2 0.05 0.001" condim="6" solref="0.004 1" solimp="0.99 0.999 0.0005" rgba="0.15 0.15 0.15 1"/>
      </body>
    </body>
"""

_FOOTER = f"""
  <contact><exclude body1="finger_left" body2="finger_right"/></contact>
  <equality>
    <weld body1="gripper_target" body2="gripper" relpose="0 0 0 1 0 0 0" solref="0.01 1"/>
  </equality>
  <actuator>
    <position name="finger_left" joint="finger_left" kp="1000" ctrlrange="0 {FINGER_OPEN}" forcerange="-20 20"/>
    <position name="finger_right" joint="finger_right" kp="1000" ctrlrange="0 {FINGER_OPEN}" forcerange="-20 20"/>
  </actuator>
</mujoco>
"""


def scene_xml(task: TaskSpec, extra_bodies: str = "") -> str:
    """The MJCF text of `task`'s scene; objects start at the origin and are placed by an init state.
    `extra_bodies` (MJCF) goes after them: the distractors of rynn.sim.perturb_geometry, empty for the clean scene."""
    bodies = "".join(OBJECT_KINDS[e.kind].build(e.name, COLORS[e.color]) for e in task.entities) + extra_bodies
    world = f"""
  <worldbody>
    <light name="sun" directional="true" castshadow="false" pos="0 0 2" dir="0.2 0.3 -1" diffuse="0.4 0.4 0.4"/>
    <geom name="floor" type="plane" size="2 2 0.1" pos="0 0 -0.75" rgba="0.35 0.37 0.4 1"/>
    <geom name="table" type="box" size="{TABLE_HALF[0]} {TABLE_HALF[1]} {TABLE_THICKNESS / 2}"
          pos="0 0 {TABLE_TOP - TABLE_THICKNESS / 2}"
          material="table"/>
    <camera name="{AGENTVIEW}" pos="0 -0.36 0.80" xyaxes="1 0 0 0 {_AGENT_UP}" fovy="46"/>
    {_GRIPPER}
    {bodies}
  </worldbody>
"""
    return _HEADER + world + _FOOTER


def build_model(task: TaskSpec, extra_bodies: str = "") -> mujoco.MjModel:
    """Compile `task`'s scene (plus `extra_bodies`, see scene_xml); shadows are off (40x faster CPU rendering)."""
    model = mujoco.MjModel.from_xml_string(scene_xml(task, extra_bodies))
    model.vis.quality.shadowsize = 0
    return model
