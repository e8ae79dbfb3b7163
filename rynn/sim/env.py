"""RynnEnv: the gymnasium env of one suite task (obs, action scaling, success, truncation)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from rynn.constants import ACTION_DIM, DEFAULT_IMAGE_SIZE, GRIPPER, VIEWS
from rynn.sim.assets import BURNER_OFF, BURNER_ON, OBJECT_KINDS
from rynn.sim.init_states import NUM_INIT_STATES, init_state
from rynn.sim.perturb import Perturbation, Perturber
from rynn.sim.perturb_geometry import DISTRACTOR_KINDS, distractor_body, distractor_xml
from rynn.sim.predicates import goal_held, turned_on
from rynn.sim.rollout import GOAL_HELD_INFO, GOAL_INFO
from rynn.sim.scene import FINGER_OPEN, FINGER_TIP, MAX_IMAGE_SIZE, N_SUBSTEPS, TABLE_TOP, build_model
from rynn.sim.spec import load_suite
from rynn.sim.world import World

POS_SCALE = 0.05  # metres per unit of translation action per step
ROT_SCALE = 0.5  # radians per unit of rotation action per step
WORKSPACE = np.array([[-0.4, -0.34, TABLE_TOP + FINGER_TIP - 0.004], [0.4, 0.34, 0.45]])  # eef bounds (m)
SETTLE_STEPS = N_SUBSTEPS  # physics steps run after placing an init state
# State bounds: eef position (m), axis-angle (rad), finger positions (m), each with a margin for contact slack.
STATE_LOW = np.array([-1.0, -1.0, -1.0, -np.pi, -np.pi, -np.pi, -0.01, -0.01], dtype=np.float32)
STATE_HIGH = np.array([1.0, 1.0, 1.0, np.pi, np.pi, np.pi, FINGER_OPEN + 0.01, FINGER_OPEN + 0.01], dtype=np.float32)


def quat_to_axis_angle(quat: np.ndarray) -> np.ndarray:
    """Axis-angle (3,) of quaternion (w, x, y, z), angle in [0, pi]."""
    out = np.zeros(3)
    mujoco.mju_quat2Vel(out, np.asarray(quat, dtype=np.float64), 1.0)
    return out


def axis_angle_to_quat(rotvec: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of axis-angle `rotvec`."""
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * np.asarray(rotvec) / angle])


class RynnEnv(gym.Env):
    """One task of a rynn suite.

    Observation: `agentview` and `wrist` RGB uint8 (image_size, image_size, 3); with `depth=True` also
    `{view}_depth` float32 (H, W) in metres; with `segmentation=True` also `{view}_segmentation` int32 (H, W)
    holding 0 for the table/background, i + 1 for entity i of the task (`self.entity_names[i]`) and
    len(entities) + 1 for the gripper; and `state` float32 (8,): eef position (3), eef axis-angle (3), the two
    finger positions (2). With `object_state=True` (a diagnostic, never a result: a real robot has no such
    sensor) `state` also holds the world position of every entity of the task, in the order of their sorted names,
    zero-padded to the suite's largest scene: (8 + 3 * N,). With `render=False` the observation holds `state` only (no image keys at all), which
    is what the fast expert/benchmark paths use.

    Action: float (7,). Translation a[:3] * 0.05 m is applied to the measured eef position, and rotation
    (world-frame axis-angle) a[3:6] * 0.5 rad to the *commanded* orientation (the mocap target): the weld is soft
    and the gripper lags, so composing onto the measured orientation would keep whatever tilt a fast move left
    (a zero rotation action must hold the orientation). a[6] sets the fingers, -1 open, +1 closed, linear in between. Rule for
    bad input: a wrong shape or a non-finite value raises ValueError; finite values outside [-1, 1] are
    clipped to [-1, 1] element-wise. The eef target is also clipped to the workspace box.

    `info["is_success"]` is reported on every step; `terminated` is True once the goal holds (reward 1.0 on
    that step, 0.0 otherwise) and `truncated` once the task's max_steps have been taken. `info["goal_held"]` says,
    on every step, which of the goal's predicates hold (a tuple of bools in the order of `info["goal"]`, the
    predicates' names, which reset reports): how far a failed multi-step episode got.

    With `perturbation` (rynn.sim.perturb.Perturbation) every reset applies its factors to the episode, after the
    init state is placed; without one (None) the env is the clean suite. The `distractors` factor compiles extra
    bodies into the model; they are no entity (not in `entity_names`, the object state or the goal) and their
    geoms have segmentation id 0, like the table.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, suite: str, task: int | str = 0, image_size: int = DEFAULT_IMAGE_SIZE, depth: bool = False,
                 segmentation: bool = False, render: bool = True, render_mode: str | None = None,
                 object_state: bool = False, perturbation: Perturbation | None = None):
        if not isinstance(image_size, int) or not 8 <= image_size <= MAX_IMAGE_SIZE:
            raise ValueError(f"image_size must be an int in [8, {MAX_IMAGE_SIZE}], got {image_size!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.task_spec = load_suite(suite).task(task)
        self.instruction = self.task_spec.instruction
        self.max_steps = self.task_spec.max_steps
        self.image_size, self.depth, self.segmentation = image_size, depth, segmentation
        self.render_images, self.render_mode = render, render_mode
        if perturbation is not None and not isinstance(perturbation, Perturbation):
            raise ValueError(f"perturbation must be a rynn.sim.perturb.Perturbation or None, got {perturbation!r}")
        slots = 0 if perturbation is None else perturbation.distractor_slots
        self.model = build_model(self.task_spec, distractor_xml(slots))  # no distractors: the clean model
        self.data = mujoco.MjData(self.model)
        self.world = World(self.model, self.data, self.task_spec)
        self.entity_names = [e.name for e in self.task_spec.entities]
        self.object_state = bool(object_state)
        self._state_entities = sorted(self.entity_names)
        self._object_slots = load_suite(suite).object_slots
        self._seg_lut = self._segmentation_lut()
        self._burners = {e.name: self.model.geom(f"{e.name}/burner").id
                         for e in self.task_spec.entities if OBJECT_KINDS[e.kind].knob}
        self._renderer: mujoco.Renderer | None = None
        self.observation_space = self._make_obs_space()
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        self.init_index, self.steps = 0, 0
        # distractor slot -> kind -> body id (rynn.sim.perturb_geometry); no entity, so segmentation id 0
        self.distractor_bodies = [{k: self.model.body(distractor_body(i, k)).id for k in DISTRACTOR_KINDS}
                                  for i in range(slots)]
        self.perturbation = perturbation
        self._perturber = None if perturbation is None else Perturber(perturbation, self)

    # --- spaces ------------------------------------------------------------------------------------------
    def _make_obs_space(self) -> gym.spaces.Dict:
        s = self.image_size
        spaces: dict[str, gym.Space] = {}
        if self.render_images:
            for v in VIEWS:
                spaces[v] = gym.spaces.Box(0, 255, shape=(s, s, 3), dtype=np.uint8)
                if self.depth:
                    spaces[f"{v}_depth"] = gym.spaces.Box(0.0, np.inf, shape=(s, s), dtype=np.float32)
                if self.segmentation:
                    n = len(self.entity_names) + 1
                    spaces[f"{v}_segmentation"] = gym.spaces.Box(0, n, shape=(s, s), dtype=np.int32)
        low, high = STATE_LOW, STATE_HIGH
        if self.object_state:
            low = np.concatenate([low, np.full(3 * self._object_slots, -1.0, np.float32)])
            high = np.concatenate([high, np.full(3 * self._object_slots, 1.0, np.float32)])
        spaces["state"] = gym.spaces.Box(low, high, dtype=np.float32)
        return gym.spaces.Dict(spaces)

    def _segmentation_lut(self) -> np.ndarray:
        lut = self.world.entity_of_geom + 1  # 0 for geoms of no entity
        gripper_geoms = self.model.body_rootid[self.model.geom_bodyid] == self.world.gripper
        lut[gripper_geoms] = len(self.entity_names) + 1
        return lut.astype(np.int32)

    # --- gym API -----------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode from init state `options["init_state"]` (else one drawn from the seeded rng)."""
        super().reset(seed=seed)
        options = options or {}
        index = options.get("init_state")
        if index is None:
            index = int(self.np_random.integers(NUM_INIT_STATES))
        if not isinstance(index, (int, np.integer)) or not 0 <= index < NUM_INIT_STATES:
            raise ValueError(f"options['init_state'] must be an int in [0, {NUM_INIT_STATES}), got {index!r}")
        self.init_index, self.steps = int(index), 0
        self.world.apply(init_state(self.task_spec, self.init_index))
        if self._perturber is not None:
            self.instruction = self._perturber.reset(self.init_index)
        self.data.ctrl[:] = FINGER_OPEN
        self.data.qpos[self.world.finger_qpos] = FINGER_OPEN
        mujoco.mj_step(self.model, self.data, nstep=SETTLE_STEPS)
        self._update_burners()
        return self._obs(), {**self._info(self._goal_held()), GOAL_INFO: tuple(map(str, self.task_spec.goal))}

    def step(self, action: np.ndarray):
        a = self._check_action(action)
        self._apply_action(a)
        mujoco.mj_step(self.model, self.data, nstep=N_SUBSTEPS)
        self.steps += 1
        self._update_burners()
        held = self._goal_held()
        success = all(held)
        truncated = self.steps >= self.max_steps and not success
        return self._obs(), float(success), success, truncated, self._info(held)

    def render(self) -> np.ndarray | None:
        """The agentview RGB frame (rgb_array), at image_size."""
        if self.render_mode != "rgb_array":
            return None
        return self._render_view(VIEWS[0])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- internals ---------------------------------------------------------------------------------------
    @staticmethod
    def _check_action(action: Any) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (ACTION_DIM,):
            raise ValueError(f"expected action of shape ({ACTION_DIM},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"expected a finite action, got {a.tolist()}")
        return np.clip(a, -1.0, 1.0)

    def _apply_action(self, a: np.ndarray) -> None:
        w, d = self.world, self.data
        d.mocap_pos[w.mocap_target] = np.clip(w.eef_pos + POS_SCALE * a[:3], WORKSPACE[0], WORKSPACE[1])
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, axis_angle_to_quat(ROT_SCALE * a[3:6]), w.target_quat)
        mujoco.mju_normalize4(quat)
        d.mocap_quat[w.mocap_target] = quat
        d.ctrl[:] = FINGER_OPEN * (1.0 - a[GRIPPER]) / 2.0

    def _update_burners(self) -> None:
        for name, gid in self._burners.items():
            self.model.geom_rgba[gid, :3] = BURNER_ON if turned_on(self.world, name) else BURNER_OFF

    def _state(self) -> np.ndarray:
        w = self.world
        state = np.concatenate([w.eef_pos, quat_to_axis_angle(w.eef_quat), w.fingers]).astype(np.float32)
        if not self.object_state:
            return state
        objects = np.zeros((self._object_slots, 3), np.float32)
        for i, name in enumerate(self._state_entities):
            objects[i] = w.pos(name)
        return np.concatenate([state, objects.ravel()])

    def _obs(self) -> dict[str, np.ndarray]:
        obs: dict[str, np.ndarray] = {}
        if self.render_images:
            for v in VIEWS:
                obs[v] = self._render_view(v)
                if self._perturber is not None:
                    obs[v] = self._perturber.image(obs[v])
                if self.depth:
                    obs[f"{v}_depth"] = self._render_view(v, "depth")
                if self.segmentation:
                    obs[f"{v}_segmentation"] = self._render_view(v, "segmentation")
        obs["state"] = self._state()
        return obs

    def _render_view(self, view: str, mode: str = "rgb") -> np.ndarray:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.image_size, self.image_size)
        r = self._renderer
        r.disable_depth_rendering()
        r.disable_segmentation_rendering()
        if mode == "depth":
            r.enable_depth_rendering()
        elif mode == "segmentation":
            r.enable_segmentation_rendering()
        r.update_scene(self.data, camera=view)
        img = r.render()
        if mode == "depth":
            return img.astype(np.float32)
        if mode == "segmentation":
            geom = img[..., 0]
            is_geom = (img[..., 1] == mujoco.mjtObj.mjOBJ_GEOM) & (geom >= 0)
            return np.where(is_geom, self._seg_lut[np.clip(geom, 0, None)], 0).astype(np.int32)
        return img

    def _goal_held(self) -> tuple[bool, ...]:
        return goal_held(self.world, self.task_spec.goal)

    def _info(self, held: tuple[bool, ...]) -> dict[str, Any]:
        return {"is_success": all(held), GOAL_HELD_INFO: held, "init_state": self.init_index,
                "task": self.instruction}
