"""Reading LeRobotDatasets: frames of each view, state and action columns, task strings, episode boundaries.

The whole dataset is opened (no episode filter), so a row index is the frame's global index. Frames stored as
images are read from parquet in batches; frames stored as video are decoded per episode.

Feature names: rynn's datasets store view `v` as `observation.images.<v>`, the state as `observation.state` and the
action as `action`. A dataset recorded elsewhere is read through a feature mapping (the recipe's `data.features`)
from rynn's names, the model's view names plus `state` and `action`, to the dataset's feature keys; names the
mapping leaves out keep rynn's own. A LIBERO-format LeRobotDataset is read by
`{agentview: observation.images.image, wrist: observation.images.wrist_image}`, a one-camera SO-100 dataset by a
model with `views: [agentview]` and `{agentview: observation.images.laptop}`.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

from rynn.constants import ACTION, OBS_STATE, VIEWS, image_key
from rynn.data.record_progress import check_recording

INFO_FILE = ("meta", "info.json")
STATE_NAME, ACTION_NAME = "state", "action"  # the mapping's names of the state and action features
# Columns every LeRobotDataset has: left out when a message lists a dataset's features.
_BOOKKEEPING = ("timestamp", "frame_index", "episode_index", "index", "task_index")


class DatasetFeatureError(ValueError):
    """The dataset lacks a feature rynn needs, or stores it in an unexpected shape."""


def resolve_features(views: tuple[str, ...], features: Mapping[str, str] | None = None) -> dict[str, str]:
    """The dataset feature key that each of `views`, `state` and `action` is read from: `features` where it names
    them, rynn's own keys otherwise. A name that is neither a view nor state/action is refused (a typo)."""
    features = dict(features or {})
    if {STATE_NAME, ACTION_NAME} & set(views):
        raise DatasetFeatureError(f"a view may not be named {STATE_NAME!r} or {ACTION_NAME!r}, got views {list(views)}")
    known = (*views, STATE_NAME, ACTION_NAME)
    unknown = sorted(set(features) - set(known))
    if unknown:
        raise DatasetFeatureError(f"feature mapping names {unknown}, which are neither the views {list(views)} nor "
                                  f"{STATE_NAME!r} / {ACTION_NAME!r}; it maps names among {list(known)} to dataset "
                                  "feature keys")
    bad = {k: v for k, v in features.items() if not isinstance(v, str) or not v}
    if bad:
        raise DatasetFeatureError(f"feature mapping values must be dataset feature keys (strings), got {bad}")
    default = {**{v: image_key(v) for v in views}, STATE_NAME: OBS_STATE, ACTION_NAME: ACTION}
    return {name: features.get(name, key) for name, key in default.items()}


def parse_features(items: list[str] | None) -> dict[str, str]:
    """`NAME=KEY` command-line items (e.g. `agentview=observation.images.image`) as a feature mapping."""
    out = {}
    for item in items or []:
        name, sep, key = item.partition("=")
        if not sep or not name or not key:
            raise ValueError(f"expected a feature mapping item NAME=KEY (e.g. agentview=observation.images.image), "
                             f"got {item!r}")
        out[name] = key
    return out


class LeRobotSource:
    """Columns of a local LeRobotDataset as numpy arrays, plus batched access to its frames."""

    def __init__(self, root: str | Path, views: tuple[str, ...] = VIEWS, need_images: bool = True,
                 features: Mapping[str, str] | None = None):
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        self.root = Path(root)
        if not self.root.joinpath(*INFO_FILE).is_file():
            raise FileNotFoundError(f"not a LeRobotDataset: {self.root.joinpath(*INFO_FILE)} does not exist")
        self.views = tuple(views)
        self.feature_map = resolve_features(self.views, features)  # view / state / action -> dataset feature key
        state_key, action_key = self.feature_map[STATE_NAME], self.feature_map[ACTION_NAME]
        # A rynn-record folder that crashed mid-recording, or whose parts disagree, gets rynn's own message here,
        # not lerobot's offline-hub or parquet error (an interrupted but finalized recording is usable).
        check_recording(self.root, allow_interrupted=True)
        self.dataset = LeRobotDataset(f"local/{self.root.name}", root=self.root)
        self.features = self.dataset.meta.features
        self._check_features(need_images)
        cols = self.dataset.hf_dataset.select_columns(
            [state_key, action_key, "episode_index", "frame_index", "timestamp", "task_index"]
        ).with_format("numpy")[:]
        self.states = np.asarray(cols[state_key], np.float32)  # (N, S)
        self.actions = np.asarray(cols[action_key], np.float32)  # (N, A)
        self.episode_index = np.asarray(cols["episode_index"], np.int64)  # (N,)
        self.frame_index = np.asarray(cols["frame_index"], np.int64)  # (N,)
        self.timestamps = np.asarray(cols["timestamp"], np.float64)  # (N,)
        task_index = np.asarray(cols["task_index"], np.int64)
        tasks = self.dataset.meta.tasks
        by_index = dict(zip(tasks["task_index"].tolist(), tasks.index.tolist(), strict=True))
        self.task_strings = [by_index[i] for i in sorted(by_index)]
        self._task_pos = {ti: pos for pos, ti in enumerate(sorted(by_index))}
        self.task_index = np.asarray([self._task_pos[i] for i in task_index], np.int64)  # (N,) into task_strings
        self.episode_bounds = self._episode_bounds()

    # ---- structure ----------------------------------------------------------------------------------------
    @property
    def num_frames(self) -> int:
        return int(self.episode_index.shape[0])

    @property
    def num_episodes(self) -> int:
        return int(self.episode_bounds.shape[0])

    @property
    def fps(self) -> int:
        return int(self.dataset.meta.fps)

    def task(self, row: int) -> str:
        """Task string of a frame."""
        return self.task_strings[int(self.task_index[row])]

    def episode_tasks(self) -> list[str]:
        """Task string of each episode, in episode order."""
        return [self.task(int(start)) for start, _ in self.episode_bounds]

    def image_shape(self, view: str) -> tuple[int, ...]:
        return tuple(self.features[self._image_key(view)]["shape"])

    def view_features(self) -> dict[str, str]:
        """The dataset feature key each of this source's views is read from."""
        return {v: self.feature_map[v] for v in self.views}

    def fingerprint(self) -> str:
        """Hash of the dataset's structure (features, episode lengths): a cache built from it must match."""
        h = hashlib.sha256()
        h.update(json.dumps({k: str(v) for k, v in sorted(self.features.items())}).encode())
        h.update(self.episode_bounds.tobytes())
        return h.hexdigest()[:16]

    # ---- frames -------------------------------------------------------------------------------------------
    def frames(self, view: str, rows: np.ndarray) -> np.ndarray:
        """uint8 frames (len(rows), H, W, 3) of one view at the given global rows."""
        key = self._image_key(view)
        rows = np.asarray(rows, np.int64)
        if key in self.dataset.meta.video_keys:
            return self._video_frames(key, rows)
        batch = self.dataset.hf_dataset.select_columns([key]).with_format("numpy")[rows.tolist()][key]
        return _as_hwc_uint8(np.asarray(batch), key)

    def iter_frames(self, view: str, batch_size: int = 64, rows: np.ndarray | None = None
                    ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Yield (rows, uint8 frames (b, H, W, 3)) over `rows` (default: every frame) in batches."""
        rows = np.arange(self.num_frames) if rows is None else np.asarray(rows, np.int64)
        for i in range(0, len(rows), batch_size):
            chunk = rows[i : i + batch_size]
            yield chunk, self.frames(view, chunk)

    def rows_of_episodes(self, episodes: list[int] | np.ndarray) -> np.ndarray:
        """Global rows of the frames of the given episodes (episode positions 0..num_episodes-1)."""
        parts = [np.arange(*self.episode_bounds[e]) for e in episodes]
        return np.concatenate(parts) if parts else np.zeros(0, np.int64)

    # ---- helpers ------------------------------------------------------------------------------------------
    def _image_key(self, view: str) -> str:
        key = self.feature_map.get(view, image_key(view))
        if key not in self.features:
            raise DatasetFeatureError(f"dataset {self.root} has no view {view!r} (feature {key!r}); "
                                      f"its features: {self.describe_features()}")
        return key

    def describe_features(self) -> str:
        """The dataset's own features with dtype and shape, e.g. `observation.state (float32, [8])`."""
        return ", ".join(f"{k} ({ft.get('dtype')}, {list(ft.get('shape') or [])})"
                         for k, ft in sorted(self.features.items()) if k not in _BOOKKEEPING)

    def _check_features(self, need_images: bool) -> None:
        names = [STATE_NAME, ACTION_NAME] + (list(self.views) if need_images else [])
        missing = {n: self.feature_map[n] for n in names if self.feature_map[n] not in self.features}
        if missing:
            lacks = ", ".join(f"{n!r} -> {k!r}" for n, k in missing.items())
            raise DatasetFeatureError(
                f"dataset {self.root} lacks feature(s) {list(missing.values())} (mapped from {lacks}); the dataset's "
                f"features: {self.describe_features()}. Map rynn's names to them with data.features (recipe) or "
                f"--features NAME=KEY, e.g. {{{self.views[0]}: observation.images.<camera>}}"
            )
        for n in (STATE_NAME, ACTION_NAME):
            key, ft = self.feature_map[n], self.features[self.feature_map[n]]
            if len(ft.get("shape") or ()) != 1 or ft["dtype"] in ("image", "video", "string"):
                raise DatasetFeatureError(f"dataset {self.root}: the {n} feature {key!r} must be a 1-D numeric vector, "
                                          f"got {ft['dtype']} of shape {list(ft.get('shape') or [])}")
        for v in self.views if need_images else ():
            key = self.feature_map[v]
            ft = self.features[key]
            if ft["dtype"] not in ("image", "video") or len(ft["shape"]) != 3:
                raise DatasetFeatureError(f"feature {key!r} (view {v!r}) must be an image or video, got {ft}")

    def _episode_bounds(self) -> np.ndarray:
        """(E, 2) [start, stop) rows per episode; requires each episode's frames to be contiguous."""
        ep = self.episode_index
        change = np.flatnonzero(np.diff(ep)) + 1
        starts = np.concatenate([[0], change]) if len(ep) else np.zeros(0, np.int64)
        stops = np.concatenate([change, [len(ep)]]) if len(ep) else np.zeros(0, np.int64)
        if len(np.unique(ep)) != len(starts):
            raise DatasetFeatureError(f"dataset {self.root}: episode frames are not contiguous")
        return np.stack([starts, stops], axis=1).astype(np.int64)

    def _video_frames(self, key: str, rows: np.ndarray) -> np.ndarray:
        """Decode video frames episode by episode (one decoder call per episode touched)."""
        from lerobot.datasets.video_utils import decode_video_frames

        meta = self.dataset.meta
        out = np.empty((len(rows), *self._hwc(key)), np.uint8)
        eps = self.episode_index[rows]
        for ep in np.unique(eps):
            sel = np.flatnonzero(eps == ep)
            info = meta.episodes[int(ep)]
            path = self.root / meta.get_video_file_path(int(ep), key)
            ts = (info[f"videos/{key}/from_timestamp"] + self.timestamps[rows[sel]]).tolist()
            frames = decode_video_frames(path, ts, self.dataset.tolerance_s, return_uint8=True)
            out[sel] = _as_hwc_uint8(np.asarray(frames), key)
        return out

    def _hwc(self, key: str) -> tuple[int, int, int]:
        shape = tuple(self.features[key]["shape"])
        names = self.features[key].get("names") or []
        if len(shape) == 3 and names and names[0] == "channels":
            return shape[1], shape[2], shape[0]
        return shape  # type: ignore[return-value]


def _as_hwc_uint8(frames: np.ndarray, key: str) -> np.ndarray:
    """Frames (B, H, W, 3) or (B, 3, H, W), uint8 or float in [0, 1] -> uint8 (B, H, W, 3)."""
    if frames.ndim != 4:
        raise DatasetFeatureError(f"expected a batch of images for {key!r}, got shape {frames.shape}")
    if frames.shape[1] == 3 and frames.shape[-1] != 3:
        frames = frames.transpose(0, 2, 3, 1)  # (B, H, W, 3)
    if frames.dtype != np.uint8:
        frames = (np.clip(frames, 0.0, 1.0) * 255.0).round().astype(np.uint8)
    return np.ascontiguousarray(frames)
