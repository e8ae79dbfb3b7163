"""LeRobot policies as rynn-eval policies: a built-in loader of `rynn.eval.policies` (BUILTIN_LOADERS).

The loader accepts a LeRobot policy folder (`pretrained_model/`: config.json with a `type`, model.safetensors and
the policy_preprocessor / policy_postprocessor pipelines that lerobot-train saves beside them), a lerobot-train
checkpoint folder (`checkpoints/<step>`) or a lerobot-train output folder (its `checkpoints/last`). Anything else
gets None, so other loaders can try it. The policy is loaded the way lerobot-eval loads it: LeRobot's own config
(`PreTrainedConfig.from_pretrained`), the policy class of its type, and the saved processors
(`make_pre_post_processors(pretrained_path=...)`), once per worker process.

Each step the observation (uint8 HxWx3 views, float32 (8,) state, the instruction) becomes a LeRobot batch
(float32 1x3xHxW images in [0, 1] under `observation.images.<view>`, a (1, 8) `observation.state`, `task` [str]),
then preprocessor -> policy.select_action -> postprocessor gives the (7,) action. The loader checks in the parent,
from config.json alone (importing LeRobot takes seconds), that the policy asks only for features the suite gives.

Options: device, threads (torch intra-op threads; default 1 inside a worker process), and any field of the
policy's config to override at inference (e.g. `--policy-option n_action_steps=5` or, for ACT,
`temporal_ensemble_coeff=0.01` with `n_action_steps=1`), as lerobot-eval's `--policy.<field>` does.
"""

from __future__ import annotations

import dataclasses
import json
import multiprocessing
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from rynn.constants import ACTION, ACTION_DIM, OBS_IMAGES, OBS_STATE, STATE_DIM, TASK, VIEWS, image_key
from rynn.eval.policies import CHUNK_COUNTER_ATTR

# LeRobot's file and folder names (lerobot.utils.constants, lerobot.configs.policies), spelled out because importing
# LeRobot to read them takes seconds and the loader must decline foreign folders cheaply.
CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"
PREPROCESSOR_FILE = "policy_preprocessor.json"
POSTPROCESSOR_FILE = "policy_postprocessor.json"
PRETRAINED_MODEL_DIR = "pretrained_model"
CHECKPOINTS_DIR = "checkpoints"
LAST_CHECKPOINT = "last"

LOADER_KEYS = ("device", "threads")  # options of the loader itself; the rest override fields of the policy config
VISUAL, STATE = "VISUAL", "STATE"  # LeRobot FeatureType names as config.json spells them


def _read_config(folder: Path) -> dict[str, Any] | None:
    """The config.json of a LeRobot policy folder (a JSON object with a string `type` and model weights), else None."""
    path = folder / CONFIG_FILE
    if not path.is_file() or not (folder / WEIGHTS_FILE).is_file():
        return None
    try:
        config = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(config, dict) or not isinstance(config.get("type"), str) or "input_features" not in config:
        return None
    return config


def find_policy_folder(path: Path) -> Path | None:
    """The LeRobot policy folder `path` names: itself, its `pretrained_model/` (a checkpoint folder), or
    `checkpoints/last/pretrained_model/` (a lerobot-train output folder); None if there is none."""
    path = Path(path)
    run_last = path / CHECKPOINTS_DIR / LAST_CHECKPOINT / PRETRAINED_MODEL_DIR
    for candidate in (path, path / PRETRAINED_MODEL_DIR, run_last):
        if _read_config(candidate) is not None:
            return candidate
    return None


def suite_features() -> dict[str, str]:
    """What the rynn suite gives a policy, as `key: type shape` (S: the render size; for error messages)."""
    features = {image_key(view): f"{VISUAL} (3, S, S)" for view in VIEWS}
    features[OBS_STATE] = f"{STATE} ({STATE_DIM},)"
    return features


def _describe(features: Mapping[str, Any]) -> dict[str, str]:
    return {k: f"{ft.get('type')} {tuple(ft.get('shape') or ())}" for k, ft in features.items()}


def check_features(config: Mapping[str, Any], folder: Path) -> int | None:
    """Check that the policy asks only for observations the suite gives and outputs its 7-d action; return the
    (square) image size its camera inputs were trained on, or None for a policy without images.

    A policy may use a subset of the suite's inputs (e.g. one view); an input the suite does not have, a shape the
    suite cannot give, or a different action is a ValueError naming the expected and the found features."""
    inputs = config.get("input_features") or {}
    outputs = config.get("output_features") or {}
    problems, sizes = [], set()
    for key, ft in inputs.items():
        kind, shape = ft.get("type"), tuple(ft.get("shape") or ())
        if key in map(image_key, VIEWS) and kind == VISUAL:
            if len(shape) != 3 or shape[0] != 3 or shape[1] != shape[2]:
                problems.append(f"{key} has shape {shape}, expected (3, S, S)")
            else:
                sizes.add(int(shape[1]))
        elif key == OBS_STATE and kind == STATE:
            if shape != (STATE_DIM,):
                problems.append(f"{key} has shape {shape}, expected ({STATE_DIM},)")
        else:
            problems.append(f"the suite has no input {key} ({kind})")
    action = outputs.get(ACTION)
    if set(outputs) != {ACTION} or tuple(action.get("shape") or ()) != (ACTION_DIM,):
        problems.append(f"expected one output {ACTION} of shape ({ACTION_DIM},)")
    if len(sizes) > 1:
        problems.append(f"camera inputs of different sizes {sorted(sizes)}; the suite renders every view at one size")
    if problems:
        raise ValueError(
            f"{folder}: the LeRobot {config.get('type')} policy's features do not match the rynn suite: "
            f"{'; '.join(problems)}. Expected inputs among {suite_features()} and output {ACTION} ({ACTION_DIM},); "
            f"found inputs {_describe(inputs)} and outputs {_describe(outputs)}")
    return sizes.pop() if sizes else None


def _set_threads(threads: int | None) -> None:
    """Intra-op threads of this process: as asked, else 1 in a worker process (N workers already share the cores),
    else torch's default (as rynn.eval.checkpoint_policy does)."""
    import torch

    if threads is None and multiprocessing.parent_process() is not None:
        threads = 1
    if threads is not None:
        torch.set_num_threads(int(threads))


@lru_cache(maxsize=4)
def _load(folder: str, device: str | None, overrides: tuple[tuple[str, Any], ...]) -> tuple[Any, Any, Any]:
    """(policy, preprocessor, postprocessor) of a LeRobot policy folder, loaded once per process."""
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    config = PreTrainedConfig.from_pretrained(folder)
    changes = dict(overrides)
    if device is not None:
        changes["device"] = device
    if getattr(config, "pretrained_backbone_weights", None) is not None:
        changes["pretrained_backbone_weights"] = None  # the checkpoint holds the weights: download nothing
    if changes:
        config = dataclasses.replace(config, **changes)  # re-runs the config's own validation
    config.pretrained_path = Path(folder)
    # strict: a checkpoint that lacks weights of its own architecture is an error, not a silently random layer
    policy = get_policy_class(config.type).from_pretrained(folder, config=config, strict=True)
    preprocessor, postprocessor = make_pre_post_processors(
        config, pretrained_path=folder, preprocessor_overrides={"device_processor": {"device": str(config.device)}})
    return policy, preprocessor, postprocessor


class LeRobotPolicy:
    """A LeRobot policy and its processors behind the rynn policy contract (`reset`, `select_action`)."""

    def __init__(self, policy: Any, preprocessor: Any, postprocessor: Any, image_size: int | None = None) -> None:
        self.policy, self.preprocessor, self.postprocessor = policy, preprocessor, postprocessor
        self.image_size = image_size
        config = policy.config
        self.image_keys = list(config.image_features)
        self.uses_state = OBS_STATE in (config.input_features or {})
        # Chunk counting where it can be seen: ACT-style policies refill `_action_queue` when it runs dry, and ACT's
        # temporal ensembling predicts a chunk every step. Elsewhere the counter is absent (no per-chunk latency).
        self._ensembles = getattr(config, "temporal_ensemble_coeff", None) is not None
        if self._ensembles or hasattr(policy, "_action_queue"):
            setattr(self, CHUNK_COUNTER_ATTR, 0)

    def reset(self) -> None:
        """Forget the queued actions of the last episode."""
        self.policy.reset()

    def to_batch(self, observation: Mapping[str, Any]) -> dict[str, Any]:
        """The LeRobot batch of one observation (what lerobot-eval's preprocess_observation makes of an env's)."""
        import torch

        batch: dict[str, Any] = {}
        for key in self.image_keys:
            view = key[len(OBS_IMAGES) + 1:]
            if view not in observation:
                raise ValueError(f"the observation has no {view!r} image, which the policy needs ({key}); "
                                 "evaluate with rendering on")
            image = np.asarray(observation[view])
            expected = (self.image_size, self.image_size, 3)
            if image.dtype != np.uint8 or (self.image_size is not None and image.shape != expected):
                raise ValueError(f"{view} image is {image.dtype} {image.shape}, expected uint8 {expected}: the "
                                 "policy was trained on images of that size")
            batch[key] = torch.from_numpy(image).permute(2, 0, 1).unsqueeze(0).to(torch.float32).div_(255.0)
        if self.uses_state:
            state = np.asarray(observation["state"], dtype=np.float32).reshape(1, STATE_DIM)
            batch[OBS_STATE] = torch.from_numpy(state.copy())
        batch[TASK] = [str(observation.get(TASK, ""))]
        return batch

    def select_action(self, observation: Mapping[str, Any]) -> np.ndarray:
        """preprocessor -> policy.select_action -> postprocessor: the (7,) float32 action."""
        import torch

        queue = getattr(self.policy, "_action_queue", None)
        predicts = self._ensembles or (queue is not None and len(queue) == 0)
        with torch.inference_mode():
            batch = self.preprocessor(self.to_batch(observation))
            action = self.postprocessor(self.policy.select_action(batch))
        if predicts:
            setattr(self, CHUNK_COUNTER_ATTR, getattr(self, CHUNK_COUNTER_ATTR) + 1)
        return action.reshape(-1).to("cpu", torch.float32).numpy()


@dataclass(frozen=True)
class LeRobotPolicyFactory:
    """Picklable `factory(env) -> LeRobotPolicy` for a LeRobot policy folder."""

    folder: str
    options: tuple[tuple[str, Any], ...] = ()
    image_size: int | None = None  # the camera size the policy was trained on (rynn-eval renders at it)

    def __call__(self, env: Any = None) -> LeRobotPolicy:
        opts = dict(self.options)
        device = opts.pop("device", None)
        _set_threads(opts.pop("threads", None))
        policy, preprocessor, postprocessor = _load(self.folder, device, tuple(sorted(opts.items())))
        return LeRobotPolicy(policy, preprocessor, postprocessor, self.image_size)


def lerobot_loader(path: Path, options: Mapping[str, Any]) -> LeRobotPolicyFactory | None:
    """A factory for a LeRobot policy folder (or a lerobot-train checkpoint / output folder); None for anything else."""
    folder = find_policy_folder(Path(path))
    if folder is None:
        return None
    config = _read_config(folder)
    assert config is not None
    missing = [name for name in (PREPROCESSOR_FILE, POSTPROCESSOR_FILE) if not (folder / name).is_file()]
    if missing:
        raise ValueError(f"{folder} is a LeRobot {config['type']} policy without {missing}: rynn-eval runs a policy "
                         "with the processors lerobot-train saved beside it (older checkpoints can be converted with "
                         "lerobot's processor/migrate_policy_normalization.py)")
    image_size = check_features(config, folder)
    fields = sorted(k for k in config if k != "type")
    unknown = sorted(set(options) - set(LOADER_KEYS) - set(fields))
    if unknown:
        raise ValueError(f"unknown options {unknown} for the LeRobot {config['type']} policy {folder}; expected some "
                         f"of {list(LOADER_KEYS)} or fields of its config: {fields}")
    opts = tuple(sorted((k, v) for k, v in options.items() if v is not None))
    return LeRobotPolicyFactory(str(folder.resolve()), opts, image_size)
