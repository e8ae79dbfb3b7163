"""Refiner training data from the sim: expert episodes with depth and segmentation renders, cached as one .npz.

Per step: both views (uint8), their depth (float16, metres) and segmentation (uint8 entity ids, rynn.sim.env), the
state and the expert's action. Per episode: the instruction and the ids of the entities it names, which are the
goal predicates' arguments in goal order (rynn.sim.spec.TaskSpec.goal): the stage-1 region targets.

Stages 2-3 draw each nominal chunk from one of two sources: synthetic errors on the expert's chunk
(rynn.refine.errors), or, with `data.base_policy` set, with probability `data.base_fraction`, a base policy's own
prediction at the recorded step (rynn.refine.base_chunks); the expert's chunk is the label either way.

With `data.driver` set (a rynn-eval `--policy` spec), that policy acts during the recording and the expert only
shadows it: at every step the expert says what it would do from the state the driver reached (as
benchmarks/shadow_expert.py asks it), and that is the step's label (DAgger's data). The recorded states are then
the driver's own, with its own errors, where expert-driven recordings hold only the expert's states; with the same
policy as `data.base_policy`, the base's nominal chunks are its own actions on its own states. A driven recording
also keeps the driver's executed action at every step (`executed`); with `data.nominal_executed` those are the
nominal chunks of a `base_fraction` of the driven steps (the seed's real predictions of the base, which a sim-only
base such as the noisy expert gives only while it drives). With `data.driver_refiner` the driver acts through
that refiner (RefinedPolicy), so the states are those of the refined policy: DAgger's next round. With
`data.labels: state` the labels are rynn.sim.experts.state_labels' (the phase read from the state), not the
scripted expert's plan, which labels an open gripper where the driver holds the block by itself. With
`data.action_noise` (no driver) the expert's execution is noised and its clean action labels the step (DART): the
states leave the expert's path and the episodes mostly still succeed.
"""

from __future__ import annotations

import hashlib
import os
import json
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from rynn.config import ConfigError, to_dict
from rynn.constants import TASK, VIEWS
from rynn.data.record import noisy_action
from rynn.data.record_config import ActionNoise
from rynn.refine.base_chunks import seed_policy
from rynn.refine.config import RefinerConfig
from rynn.refine.errors import ActionErrorConfig, ActionErrors, perturb_window

log = logging.getLogger(__name__)
NO_REGION = -1  # region-id padding: a query with no named entity behind it gets no region loss
# outside RefinerDataConfig.key: what only the nominal sources read
NOT_RECORDED = ("errors", "base_policy", "base_options", "base_fraction", "aggregate", "nominal_executed")
EXECUTED = "executed"  # a driven recording's per-step driver action (N, A)
DRIVER_KEYS = ("driver", "driver_options")  # in the key only when a driver is set (older recordings keep theirs)
# in the key only when not at these defaults (older recordings keep theirs)
UNSET_UNKEYED = {"driver_refiner": None, "labels": "plan", "action_noise": 0.0}
LABELS = ("plan", "state")
DART_SEED = 20261221  # the action-noise stream's seed, with the init state


@dataclass
class RefinerDataConfig:
    """Which expert episodes to record: `episodes` init states per task from `first_init_state`; and where stages
    2-3 take nominal chunks from: `errors`, and `base_policy` (a rynn-eval `--policy` spec, with `base_options` its
    `--mode`/`--policy-option` settings, e.g. {mode: discrete}) for a `base_fraction` of the chunks."""

    suite: str = "spatial"
    tasks: tuple[int, ...] | None = None  # None: every task of the suite
    episodes: int = 2
    first_init_state: int = 0
    image_size: int = 64
    max_steps: int | None = None  # cut every episode after this many steps (tests); None: until it ends
    errors: ActionErrorConfig = field(default_factory=ActionErrorConfig)
    base_policy: str | None = None  # None: every nominal chunk is synthetic
    base_options: dict = field(default_factory=dict)  # the loader's options: mode, device, PolicyConfig fields
    base_fraction: float = 0.5  # with base_policy: the share of nominal chunks that are the base's predictions
    driver: str | None = None  # a rynn-eval --policy spec that acts while the expert labels (DAgger); None: expert
    driver_options: dict = field(default_factory=dict)  # the driver's loader options (mode, PolicyConfig fields)
    aggregate: bool = False  # with a driver: train on the expert's own episodes too (DAgger's union of the two)
    nominal_executed: bool = False  # with a driver: its executed actions are the nominal chunks of its own steps
    driver_refiner: str | None = None  # with a driver: a refiner folder downstream of it (DAgger's next round)
    labels: str = "plan"  # with a driver: plan (the scripted expert shadows it) | state (rynn.sim.experts.state_labels)
    action_noise: float = 0.0  # DART: the expert executes its action + N(0, sigma^2) on the translation, labelled clean

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"data.episodes must be >= 1, got {self.episodes}")
        if self.max_steps is not None and self.max_steps < 1:
            raise ValueError(f"data.max_steps must be >= 1 or null, got {self.max_steps}")
        if self.tasks is not None:
            self.tasks = tuple(int(t) for t in self.tasks)
        if not 0.0 <= self.base_fraction <= 1.0:
            raise ConfigError(f"data.base_fraction must be in [0, 1], got {self.base_fraction}")
        if self.aggregate and self.driver is None:
            raise ConfigError("data.aggregate joins the expert's episodes to a driver's: set data.driver too")
        if self.nominal_executed and self.driver is None:
            raise ConfigError("data.nominal_executed takes nominal chunks from a driver's executed actions: set "
                              "data.driver too")
        if not (np.isfinite(self.action_noise) and 0.0 <= self.action_noise <= 1.0):
            raise ConfigError(f"data.action_noise must be in [0, 1] (action units), got {self.action_noise!r}")
        if self.action_noise > 0 and self.driver is not None:
            raise ConfigError(f"data.action_noise={self.action_noise} noises the expert's own execution; a driver "
                              f"({self.driver!r}) executes its own actions: set one")
        if self.labels not in LABELS:
            raise ConfigError(f"data.labels must be one of {LABELS}, got {self.labels!r}")
        if self.labels != "plan" and self.driver is None:
            raise ConfigError(f"data.labels={self.labels!r} labels a driver's states: set data.driver too")
        if self.driver_refiner is not None and self.driver is None:
            raise ConfigError(f"data.driver_refiner={self.driver_refiner!r} refines a driver: set data.driver too")
        if self.driver_refiner is not None and self.nominal_executed:
            raise ConfigError("data.nominal_executed with data.driver_refiner would take the refined actions as the "
                              "nominal chunks, not the base's: set one")
        if self.nominal_executed and self.base_policy is not None:
            raise ConfigError(f"data.nominal_executed and data.base_policy={self.base_policy!r} are two sources of "
                              "base chunks: set one")

    def key(self) -> str:
        """A short hash of everything that changes the recorded episodes (the nominal sources do not)."""
        data = {k: v for k, v in to_dict(self).items()
                if k not in NOT_RECORDED and (self.driver is not None or k not in DRIVER_KEYS)
                and not (k in UNSET_UNKEYED and v == UNSET_UNKEYED[k])}
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:12]

    def recordings(self) -> list[RefinerDataConfig]:
        """The recordings a stage trains on: this one, and with `aggregate` the expert-driven recording of the same
        episodes (its key is the one a config without a driver has, so a stage that recorded it is reused)."""
        if not self.aggregate:
            return [self]
        return [self, replace(self, driver=None, driver_options={}, aggregate=False, nominal_executed=False,
                              driver_refiner=None, labels="plan")]


def _record_episode(env, init_state: int, max_steps: int | None, region_queries: int,
                    driver: Any = None, labels: str = "plan", action_noise: float = 0.0) -> dict[str, np.ndarray]:
    """One episode: the expert acts, or `driver` (a rynn-eval Policy) acts and the expert's shadow action is the
    label (`labels` 'state': the state labeller's). With `action_noise` the expert executes its action plus
    Gaussian noise on the translation (seeded by the init state) and its clean action is the label (DART)."""
    from rynn.sim.experts import make_expert
    from rynn.sim.experts.state_labels import StateLabeller

    expert, inner = (StateLabeller(env) if labels == "state" else make_expert(env)), env.unwrapped
    obs, _ = env.reset(seed=init_state, options={"init_state": init_state})
    expert.reset()
    if driver is not None:
        seed_policy(driver, init_state)
        driver.reset()
    noise = np.random.default_rng([DART_SEED, init_state])
    keys = ("images", "depth", "seg", "state", "action") + (() if driver is None else (EXECUTED,))
    steps: dict[str, list] = {k: [] for k in keys}
    done = False
    while not done and (max_steps is None or len(steps["action"]) < max_steps):
        action = expert.select_action(obs)
        executed = action
        if action_noise > 0:
            executed = noisy_action(action, ActionNoise(action_noise), noise)
        if driver is not None:
            executed = np.asarray(driver.select_action({**obs, TASK: inner.instruction}), dtype=np.float32)
            if executed.shape != action.shape or not np.all(np.isfinite(executed)):
                raise ValueError(f"driver action {executed.tolist()} at step {len(steps['action'])} of init state "
                                 f"{init_state}: expected {action.shape[0]} finite values")
        steps["images"].append(np.stack([obs[v] for v in VIEWS]))  # (V, S, S, 3)
        steps["depth"].append(np.stack([obs[f"{v}_depth"] for v in VIEWS]).astype(np.float16))
        steps["seg"].append(np.stack([obs[f"{v}_segmentation"] for v in VIEWS]).astype(np.uint8))
        steps["state"].append(obs["state"][:8])
        steps["action"].append(action)
        if driver is not None:
            steps[EXECUTED].append(executed)
        obs, _, terminated, truncated, _ = env.step(executed)
        done = terminated or truncated
    named = list(dict.fromkeys(a for p in inner.task_spec.goal for a in p.args))[:region_queries]
    regions = [inner.entity_names.index(n) + 1 for n in named] + [NO_REGION] * (region_queries - len(named))
    out = {k: np.stack(v) for k, v in steps.items()}
    out["regions"] = np.asarray(regions, np.int16)
    return out


def record(config: RefinerDataConfig, region_queries: int, path: Path, progress: bool = True,
           resolve: Callable[[str, Mapping[str, Any]], Callable[[Any], Any]] | None = None) -> Path:
    """Record the episodes of `config` to `path` (.npz), unless it is already there. `resolve(spec, options)` gives
    `config.driver`'s policy factory (rynn.eval.policies.resolve_policy, passed in by the entry point)."""
    if path.is_file():
        return path
    from rynn.sim import load_suite, make_env

    factory = None
    if config.driver is not None:
        if resolve is None:
            raise ConfigError(f"data.driver={config.driver!r} needs a policy resolver: run `python -m "
                              "rynn.refine.train`, or pass resolve=rynn.eval.policies.resolve_policy")
        factory = resolve(config.driver, dict(config.driver_options))
        if config.driver_refiner is not None:
            from rynn.refine.policy import refined_factory

            factory = refined_factory(factory, config.driver_refiner)
        trained = getattr(factory, "image_size", None)
        if trained is not None and trained != config.image_size:
            raise ConfigError(f"data.driver {config.driver!r} was trained on {trained} px renders, but "
                              f"data.image_size is {config.image_size}")
    suite = load_suite(config.suite)
    tasks = config.tasks if config.tasks is not None else tuple(range(len(suite.tasks)))
    episodes, texts = [], []
    who = "" if config.driver is None else f" (driver {config.driver}" + (
        f", refined by {config.driver_refiner})" if config.driver_refiner else ")")
    with tqdm(total=len(tasks) * config.episodes, desc=f"recording {config.suite}{who}",
              disable=not progress) as bar:
        for task in tasks:
            env = make_env(config.suite, task, image_size=config.image_size, depth=True, segmentation=True)
            driver = None if factory is None else factory(env)
            for i in range(config.episodes):
                episodes.append(_record_episode(env, config.first_init_state + i, config.max_steps, region_queries,
                                                driver, config.labels, config.action_noise))
                texts.append(suite.tasks[task].instruction)
                bar.update(1)
            env.close()
    lengths = np.asarray([len(e["action"]) for e in episodes])
    arrays = {k: np.concatenate([e[k] for e in episodes]) for k in episodes[0] if k != "regions"}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")  # per process: runs sharing a data_dir may race
    np.savez_compressed(tmp, lengths=lengths, texts=np.asarray(texts), regions=np.stack([e["regions"] for e in episodes]),
                        **arrays)
    tmp.rename(path)
    log.info("recorded %d episodes, %d steps to %s", len(episodes), lengths.sum(), path)
    return path


def executed_nominals(configs: Sequence[RefinerDataConfig], paths: Sequence[Path]) -> np.ndarray:
    """The driven recordings' executed actions (N, A) over `paths` in turn, NaN on an undriven recording's steps."""
    out = []
    for config, path in zip(configs, paths, strict=True):
        with np.load(path) as f:
            if config.driver is None:
                out.append(np.full(f["action"].shape, np.nan, np.float32))
            elif EXECUTED in f.files:
                out.append(f[EXECUTED].astype(np.float32))
            else:
                raise ValueError(f"{path} was recorded with driver {config.driver!r} before recordings kept the "
                                 f"driver's executed actions ({EXECUTED!r}); delete it to record it again")
    return np.concatenate(out)


class RefinerData:
    """The recorded episodes in memory, and batches for each stage (numpy, drawn from a passed-in generator).

    `base`: a base policy's nominal at every step (rynn.refine.base_chunks.base_predictions, or a driver's executed
    actions, `executed_nominals`), (N, K, A) for chunk_anchor 'start', (N, A) for 'end'; chunk_batch takes a
    `base_fraction` of its nominal chunks from it. Steps whose base is NaN (an expert-driven part of a DAgger union)
    always get synthetic ones.
    """

    def __init__(self, path: Path | Sequence[Path], config: RefinerConfig, base: np.ndarray | None = None,
                 base_fraction: float = 0.5) -> None:
        parts = []
        for p in [path] if isinstance(path, (str, Path)) else path:  # several recordings: their episodes in turn
            with np.load(p) as f:
                parts.append({k: f[k] for k in f.files})
        if not parts:
            raise ValueError("RefinerData needs at least one recording")
        common = [k for k in parts[0] if all(k in a for a in parts)]  # a driven part's `executed` is read apart
        self.arrays = {k: np.concatenate([a[k] for a in parts]) for k in common}
        self.config = config
        lengths = self.arrays["lengths"]
        self.starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
        self.episode_of_step = np.repeat(np.arange(len(lengths)), lengths)  # (N,)
        self.texts = [str(t) for t in self.arrays["texts"]]
        if base is not None:
            a = self.arrays["action"].shape[1]
            shape = (len(self), config.chunk_size, a) if config.chunk_anchor == "start" else (len(self), a)
            if base.shape != shape:
                raise ValueError(f"base predictions of shape {base.shape}, expected {shape} (steps, "
                                 f"{'K, ' if len(shape) == 3 else ''}action dim) for chunk_anchor "
                                 f"{config.chunk_anchor!r}")
        if not 0.0 <= base_fraction <= 1.0:
            raise ValueError(f"base_fraction must be in [0, 1], got {base_fraction}")
        self.base, self.base_fraction = base, base_fraction

    def __len__(self) -> int:
        return len(self.episode_of_step)

    def _observations(self, steps: np.ndarray) -> dict[str, np.ndarray]:
        images = self.arrays["images"][steps]  # (B, V, S, S, 3)
        views = {v: images[:, i] for i, v in enumerate(VIEWS)}
        episodes = self.episode_of_step[steps]
        return {"views": views, "state": self.arrays["state"][steps].astype(np.float32),
                "texts": [self.texts[e] for e in episodes]}

    def geometry_batch(self, rng: np.random.Generator, batch: int) -> dict:
        """Stage 1: views, depth (B, V, S, S) in depth_max, region coverage per patch (B, Nq, V, g, g) and which
        queries have a region (B, Nq)."""
        c = self.config
        steps = rng.integers(0, len(self), batch)
        out = self._observations(steps)
        out["depth"] = self.arrays["depth"][steps].astype(np.float32) / c.depth_max
        ids = self.arrays["regions"][self.episode_of_step[steps]]  # (B, Nq)
        seg = self.arrays["seg"][steps]  # (B, V, S, S)
        masks = (seg[:, None] == ids[:, :, None, None, None]).astype(np.float32)  # (B, Nq, V, S, S)
        b, q, v, s, _ = masks.shape
        g, p = c.grid, s // c.grid
        out["regions"] = masks.reshape(b, q, v, g, p, g, p).mean(axis=(4, 6))  # (B, Nq, V, g, g)
        out["region_valid"] = (ids != NO_REGION).astype(np.float32)
        return out

    def chunk_batch(self, rng: np.random.Generator, batch: int, errors: ActionErrorConfig) -> dict:
        """Stages 2-3: expert chunks (B, K, A) around a step, their nominal chunks and the observation at the chunk's
        anchor step (its first step for chunk_anchor 'start', its last for 'end'). With base predictions, each
        nominal is the base's with probability base_fraction (`from_base` (B,) says which), else synthetic."""
        c = self.config
        steps = rng.integers(0, len(self), batch)
        offsets = np.arange(c.chunk_size) - (c.chunk_size - 1 if c.chunk_anchor == "end" else 0)
        expert, nominal, from_base, windows = [], [], [], []
        for step in steps:
            e = self.episode_of_step[step]
            start, length = self.starts[e], self.arrays["lengths"][e]
            actions = self.arrays["action"][start:start + length]  # (T, A)
            index = np.clip(step - start + offsets, 0, length - 1)  # (K,), the episode's edges repeated
            windows.append(start + index)
            expert.append(actions[index])
            if self.base is not None:
                window = self.base[step] if c.chunk_anchor == "start" else self.base[start + index]
                from_base.append(rng.random() < self.base_fraction and bool(np.isfinite(window).all()))
                if from_base[-1]:
                    nominal.append(window)
                    continue
            if rng.random() < errors.clean_prob:
                nominal.append(actions[index].copy())
            else:
                nominal.append(perturb_window(actions, index, ActionErrors.draw(errors, rng), errors.noise, rng,
                                              errors.early))
        out = self._observations(steps)
        out["expert"], out["nominal"] = np.stack(expert).astype(np.float32), np.stack(nominal).astype(np.float32)
        if c.state_window:  # the state each window step was taken at (B, K, S), the episode's edges repeated
            out["window_states"] = self.arrays["state"][np.stack(windows)].astype(np.float32)
        if self.base is not None:
            out["from_base"] = np.asarray(from_base)
        return out
