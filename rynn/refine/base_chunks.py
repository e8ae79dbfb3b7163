"""Stage 2's second source of nominal chunks: a base policy's own predictions on the recorded expert states.

The seed (Method, stage 2) labels real base-policy predictions with the expert's chunk, so that the refiner sees
the base's errors and not only the synthetic ones of rynn.refine.errors. For every step of a recorded refiner
dataset (rynn.refine.data.record) the base, resolved as `rynn-eval --policy SPEC --mode ... --policy-option k=v`
resolves it (rynn.eval.policies.resolve_policy, `options` = {"mode": ..., k: v}), is shown that step's observation
(both views, `state`, `task`: what the evaluation harness passes) in episode order, reset (and seeded with the
episode's index, when it has `seed`) at every episode start. What is kept depends on the refiner's `chunk_anchor`:

- `start`: the base's chunk at the step, its first K actions (the last one repeated when the chunk is shorter):
  (N, K, A);
- `end`: the base's `select_action` at the step, as RefinedPolicy calls it every step in evaluation (a chunk base
  plays its chunk out open loop and re-plans when it is done): (N, A); RefinerData assembles the window of the last
  K of them at batch time exactly as it does the expert's.

The result is cached beside the data as `<data stem>-base-<hash>.npz`, the hash over (data file name, spec,
options, anchor, K); the spec is hashed as written, so a base retrained in the same folder needs the cache deleted.
Episodes done so far are saved to a `.partial.npz` every PARTIAL_EVERY_S seconds and on an interrupt or error, and
a re-run goes on from there; every file is written to a temporary name and renamed.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from rynn.constants import TASK, VIEWS
from rynn.refine.config import RefinerConfig

log = logging.getLogger(__name__)
# (spec, options) -> a rynn-eval policy factory: rynn.eval.policies.resolve_policy, which sits a layer above this
# package (tests/test_import_layers.py), so the entry point passes it in (rynn.cli.refine)
Resolver = Callable[[str, Mapping[str, Any]], Callable[[Any], Any]]
SIM_ONLY_BASES = ("expert", "noisy-expert")  # built-ins that read the simulator, which recorded steps do not have
PARTIAL_EVERY_S = 60.0


def seed_policy(policy: Any, seed: int) -> None:
    """Seed `policy` through the Policy contract's optional seed(seed), when it has one."""
    seeder = getattr(policy, "seed", None)
    if callable(seeder):
        seeder(seed)


def cache_key(data_path: str | Path, spec: str, options: Mapping[str, Any] | None, anchor: str,
              chunk_size: int) -> dict[str, Any]:
    """What the predictions depend on (stored in the cache and hashed into its name)."""
    return {"data": Path(data_path).name, "policy": str(spec), "options": dict(sorted((options or {}).items())),
            "chunk_anchor": anchor, "chunk_size": int(chunk_size)}


def cache_path(data_path: str | Path, spec: str, options: Mapping[str, Any] | None, anchor: str,
               chunk_size: int) -> Path:
    """The predictions' file beside the data: `<data stem>-base-<12 hex digits>.npz`."""
    key = json.dumps(cache_key(data_path, spec, options, anchor, chunk_size), sort_keys=True, default=str)
    data_path = Path(data_path)
    return data_path.with_name(f"{data_path.stem}-base-{hashlib.sha256(key.encode()).hexdigest()[:12]}.npz")


def _save_atomic(path: Path, **arrays: Any) -> None:
    tmp = path.with_name(path.name.removesuffix(".npz") + ".tmp.npz")
    np.savez(tmp, **arrays)
    tmp.replace(path)


def _check_factory(factory: Any, spec: str, image_size: int, state_dim: int) -> None:
    """The base reads renders of the data's size and no more state than was recorded."""
    trained = getattr(factory, "image_size", None)
    if trained is not None and trained != image_size:
        raise ValueError(f"base policy {spec!r} was trained on {trained} px renders, but the recorded data has "
                         f"{image_size} px views (data.image_size): record the data at {trained} px")
    wanted = getattr(factory, "state_dim", None)
    if wanted is not None and wanted > state_dim:
        raise ValueError(f"base policy {spec!r} reads a state of {wanted} values, but the data records {state_dim}")


def base_action(base: Any, observation: Mapping[str, Any], anchor: str, chunk_size: int, action_dim: int,
                where: str) -> np.ndarray:
    """The base's nominal at one observation: its chunk (K, A) for `start`; for `end`, its `select_action`, the
    call RefinedPolicy makes every step in evaluation (a chunk base then plays its queued chunk out, re-planning
    when it is empty, so the window holds what the refiner will be shown)."""
    if anchor == "start":
        if not callable(getattr(base, "predict_action_chunk", None)):
            raise ValueError(f"chunk_anchor 'start' needs a base with predict_action_chunk(observation), got "
                             f"{type(base).__name__}")
        out = np.asarray(base.predict_action_chunk(observation), dtype=np.float32)
        if out.ndim != 2 or out.shape[0] < 1 or out.shape[1] != action_dim:
            raise ValueError(f"base chunk of shape {out.shape} {where}, expected (K', {action_dim}) with K' >= 1 "
                             f"(the data's action dim {action_dim})")
        out = np.concatenate([out, np.repeat(out[-1:], max(0, chunk_size - len(out)), axis=0)])[:chunk_size]
    else:
        out = np.asarray(base.select_action(observation), dtype=np.float32)
        if out.shape != (action_dim,):
            raise ValueError(f"base action of shape {out.shape} {where}, expected ({action_dim},) (the data's "
                             "action dim)")
    if not np.all(np.isfinite(out)):
        raise ValueError(f"base returned a non-finite nominal {where}: {out.tolist()}")
    return out


def _load(path: Path, key: dict[str, Any], steps: int) -> tuple[np.ndarray, int]:
    """(nominal, episodes done) of a cache or partial file made for `key`."""
    with np.load(path) as f:
        saved, nominal, done = json.loads(str(f["key"])), f["nominal"], int(f["episodes"])
    if saved != json.loads(json.dumps(key, default=str)) or len(nominal) > steps:
        raise ValueError(f"{path} holds base predictions of {saved}, expected {key}: delete it")
    return nominal, done


def base_predictions(data_path: str | Path, spec: str, options: Mapping[str, Any] | None, config: RefinerConfig,
                     progress: bool = True, *, resolve: Resolver) -> np.ndarray:
    """The base's nominal for every recorded step (module docstring): (N, K, A) or (N, A), cached.

    `resolve(spec, options)` gives the base's policy factory (rynn.eval.policies.resolve_policy, or a test's own);
    it is only called when the predictions are not cached yet.
    """
    data_path = Path(data_path)
    anchor, k = config.chunk_anchor, config.chunk_size
    key = cache_key(data_path, spec, options, anchor, k)
    path = cache_path(data_path, spec, options, anchor, k)
    with np.load(data_path) as f:
        lengths, texts = f["lengths"], [str(t) for t in f["texts"]]
        if path.is_file():
            nominal, _ = _load(path, key, int(lengths.sum()))
            return nominal
        images, state, actions = f["images"], f["state"].astype(np.float32), f["action"]
    if spec in SIM_ONLY_BASES:
        raise ValueError(f"base policy {spec!r} acts from the simulator's state, which recorded steps do not have; "
                         "use a checkpoint folder (or random, noop)")
    if images.shape[1] != len(VIEWS):
        raise ValueError(f"{data_path} has {images.shape[1]} views per step, expected {len(VIEWS)} ({list(VIEWS)})")
    factory = resolve(spec, dict(options or {}))
    _check_factory(factory, spec, images.shape[2], state.shape[1])
    base = factory(None)
    action_dim, starts = actions.shape[1], np.concatenate([[0], np.cumsum(lengths)[:-1]])
    partial = path.with_name(path.name.removesuffix(".npz") + ".partial.npz")
    done, nominal = 0, []
    if partial.is_file():
        saved, done = _load(partial, key, int(lengths.sum()))
        nominal = list(saved)
        log.info("going on from %s: %d of %d episodes done", partial, done, len(lengths))
    saved_at, finished = time.monotonic(), False
    try:
        with tqdm(total=len(lengths), initial=done, desc=f"base {spec}", disable=not progress) as bar:
            for e in range(done, len(lengths)):
                seed_policy(base, e)
                base.reset()
                for step in range(starts[e], starts[e] + lengths[e]):
                    obs = {v: images[step, i] for i, v in enumerate(VIEWS)}
                    obs.update(state=state[step], **{TASK: texts[e]})
                    nominal.append(base_action(base, obs, anchor, k, action_dim, f"at step {step} (episode {e})"))
                done = e + 1
                bar.update(1)
                if time.monotonic() - saved_at > PARTIAL_EVERY_S:
                    _save_atomic(partial, key=json.dumps(key, default=str), episodes=done, nominal=np.stack(nominal))
                    saved_at = time.monotonic()
        finished = True
    finally:
        if not finished and done:  # an interrupt or an error: keep the episodes done
            _save_atomic(partial, key=json.dumps(key, default=str), episodes=done,
                         nominal=np.stack(nominal[: int(starts[done - 1] + lengths[done - 1])]))
    out = np.stack(nominal).astype(np.float32)
    _save_atomic(path, key=json.dumps(key, default=str), episodes=len(lengths), nominal=out)
    partial.unlink(missing_ok=True)
    log.info("base %s: %d nominals of shape %s to %s", spec, len(out), out.shape[1:], path)
    return out
