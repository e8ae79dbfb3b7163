"""Refit the continuous action head on a frozen backbone: a cheap second stage after training.

When a run ends, its continuous head is behind its own backbone: on the demos' frames the discrete head of the same
backbone follows the actions more closely (docs/RESULTS.md section 12, `benchmarks/action_probe.py --modes
continuous,discrete`). The head only sees the backbone's last-layer prompt states, and in the main run it learns
while those move under it, with its L1 as one term of the unified loss.

Here the backbone runs once, without gradients, over every policy sample of the run's own training and held-out
splits (the checkpoint's `train_config.json` names the datasets, caches and split seed). Its prompt hidden states
are kept in fp16 and only the head trains on them, with the L1 of the main loss, AdamW and a cosine schedule from
the trained head's weights. `extra_datasets` adds every policy sample of other datasets (a DAgger recording of the
policy's own states) to the training split, or with `extra_first_frames` only the first frames of each of their
episodes; the held-out split stays the run's. The backbone, the LM head and the
tokenizers are unchanged, so the discrete head of the output folder is the checkpoint's.

`binned_dims` gives the refit head a classifier over bins for those dimensions (model.head.binned_dims,
rynn/model/continuous_head.py), started fresh beside the checkpoint's trained head. `bf16` runs the extraction
and the fit under bf16 autocast (the weights stay float32), the refit's side of `train.mixed_precision=bf16`.

The output is the checkpoint folder (without its training state) with the refit head's weights and
`head_refit.json` (the source, the settings, the held-out L1 before and after, overall and per action
dimension). The data order is a pure function of (seed, step); an interrupted refit saves its state in the output
folder and the same command resumes it.
"""

from __future__ import annotations

import json
import math
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import Dataset
from tqdm import tqdm

from rynn.config import option
from rynn.constants import ACTION_MASK, ACTIONS, INPUT_IDS, SEGMENT_IDS, parse_action_dims
from rynn.model.rynn_model import prompt_prefix
from rynn.runs import TRAIN_CONFIG_FILE
from rynn.training.data import StepBatches

REPORT_FILE = "head_refit.json"
TRAIN_PROBE = 4096  # training samples (evenly spaced) on which the report measures the fit before and after
STATE_FILE = "head_refit_state.pt"


@dataclass
class HeadRefitConfig:
    """Optimisation of the refit; the head's architecture is the checkpoint's."""

    steps: int = option(2000, help="optimiser steps on the cached prompt states")
    batch_size: int = option(64, help="samples per step")
    lr: float = option(3e-4, help="peak learning rate (the schedule is a cosine from it, no warm-up)")
    min_lr_ratio: float = option(0.1, help="the last step's learning rate as a fraction of lr")
    weight_decay: float = option(0.01, help="AdamW weight decay")
    grad_clip: float = option(1.0, help="gradient-norm clip")
    seed: int = option(0, help="seed of the data order")
    eval_every: int = option(200, help="steps between held-out L1 measurements")
    save_every: int = option(200, help="steps between saves of the refit's state (an interrupt also saves it)")
    feature_batch: int = option(64, help="samples per backbone forward while extracting the prompt states")
    shifted: bool = option(False, help="of an augmented run (data.shifts > 0), also extract the shifted variants of "
                                       "its training frames: (shifts + 1) x the extraction time and memory")
    extra_datasets: str = option("", help="comma-separated LeRobot datasets (e.g. a rynn-record --driver recording) "
                                          "whose every policy sample joins the training split, tokenised into the "
                                          "run's cache_dir; the held-out split stays the run's")
    binned_dims: str = option("", help="comma-separated action dimensions (e.g. 2: z) the refit head classifies into "
                                       "bins instead of regressing (model.head.binned_dims; its classifier starts "
                                       "fresh, the rest of the head from the checkpoint's); empty: the checkpoint's "
                                       "head as it is")
    extra_first_frames: int = option(0, help="of the extra datasets, keep only the samples of each episode's first "
                                             "N frames (a driven episode's approach and first grasp, not the "
                                             "retries after a failed one); 0: every frame")
    bf16: bool = option(False, help="extract the prompt states and fit the head under bf16 autocast (faster where "
                                    "the CPU multiplies bf16 natively, e.g. AVX512-BF16; the held-out L1 of the "
                                    "report is measured in float32), as train.mixed_precision=bf16 trains")

    def __post_init__(self) -> None:
        for name in ("steps", "batch_size", "eval_every", "save_every", "feature_batch"):
            if getattr(self, name) <= 0:
                raise ValueError(f"head refit: {name} must be > 0, got {getattr(self, name)}")
        if self.extra_first_frames < 0:
            raise ValueError(f"head refit: extra_first_frames must be >= 0 (0: every frame), got "
                             f"{self.extra_first_frames}")
        if self.extra_first_frames and not self.extra_datasets:
            raise ValueError("head refit: extra_first_frames cuts the extra datasets' episodes; set extra_datasets")
        self.binned()  # raises on a bad value
        if self.lr <= 0 or not 0 <= self.min_lr_ratio <= 1:
            raise ValueError(f"head refit: lr must be > 0 and min_lr_ratio in [0, 1], got {self.lr}, "
                             f"{self.min_lr_ratio}")

    def binned(self) -> tuple[int, ...] | None:
        """The dimensions to bin, or None to keep the checkpoint's head."""
        if not self.binned_dims.strip():
            return None
        return parse_action_dims(self.binned_dims, "head refit: binned_dims (comma-separated)")

    def lr_at(self, step: int) -> float:
        """Cosine from lr to lr * min_lr_ratio over `steps` (no warm-up: the head starts trained)."""
        cos = 0.5 * (1.0 + math.cos(math.pi * min(step, self.steps) / self.steps))
        return self.lr * (self.min_lr_ratio + (1.0 - self.min_lr_ratio) * cos)


@dataclass
class PromptFeatures:
    """The frozen backbone's prompt states of N policy samples and their targets, padded to the longest prompt."""

    hidden: torch.Tensor  # (N, P, D) fp16
    mask: torch.Tensor  # (N, P) bool, True on real prompt tokens
    actions: torch.Tensor  # (N, K, A) normalised targets
    action_mask: torch.Tensor  # (N, K) bool, True on real chunk steps

    def __len__(self) -> int:
        return int(self.hidden.shape[0])

    def subset(self, n: int) -> PromptFeatures:
        """At most n samples, evenly spaced (all of them when there are fewer)."""
        idx = torch.linspace(0, len(self) - 1, min(n, len(self))).round().long().unique()
        return PromptFeatures(self.hidden[idx], self.mask[idx], self.actions[idx], self.action_mask[idx])

    def rows(self, idx: torch.Tensor | slice) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        return self.hidden[idx].float(), self.mask[idx], self.actions[idx], self.action_mask[idx]


def policy_items(dataset: Dataset, shifted: bool = False) -> list[tuple[Dataset, int]]:
    """(part, index) of every policy (VLA) item of a MixedDataset or a ConcatDataset of them; of an augmented
    dataset (rynn/data/cache.py's shifted variants) only the recorded frames unless `shifted`."""
    parts = getattr(dataset, "datasets", [dataset])
    keep = [~np.asarray(part.is_wm) & (shifted | (np.asarray(part.variant) == 0)) for part in parts]
    return [(part, int(i)) for part, k in zip(parts, keep) for i in np.flatnonzero(k)]


def first_frames(items: Sequence[tuple[Dataset, int]], frames: int) -> list[tuple[Dataset, int]]:
    """The items (see policy_items) whose frame is among the first `frames` of its episode; 0 keeps every one."""
    if frames == 0:
        return list(items)
    return [(part, i) for part, i in items if part.rows[i] - part.ep_start[i] < frames]


@torch.no_grad()
def prompt_features(model: torch.nn.Module, items: Sequence[tuple[Dataset, int]], collate: Callable,
                    batch_size: int, desc: str = "prompt states", progress: bool = True,
                    bf16: bool = False) -> PromptFeatures:
    """Run the backbone over `items` (see policy_items) and keep the hidden states of their prompts; `bf16` runs
    the backbone under bf16 autocast."""
    if not items:
        raise ValueError(f"{desc}: no policy samples to extract (is data.wm_ratio 1?)")
    model.eval()
    chunks: list[tuple[torch.Tensor, ...]] = []
    for s in tqdm(range(0, len(items), batch_size), desc=desc, unit="batch", disable=not progress):
        batch = collate([part[i] for part, i in items[s:s + batch_size]])
        with _autocast(model, bf16):
            hidden = model.hidden_states(batch[INPUT_IDS], batch[SEGMENT_IDS])  # (B, T, D)
        prompt, p = prompt_prefix(batch[SEGMENT_IDS])  # what the continuous head reads
        chunks.append((hidden[:, :p].half(), prompt[:, :p], batch[ACTIONS].float(), batch[ACTION_MASK]))
    longest = max(c[0].shape[1] for c in chunks)

    def pad(x: torch.Tensor) -> torch.Tensor:
        extra = longest - x.shape[1]
        return torch.nn.functional.pad(x, (0, 0, 0, extra) if x.ndim == 3 else (0, extra))

    return PromptFeatures(torch.cat([pad(c[0]) for c in chunks]), torch.cat([pad(c[1]) for c in chunks]),
                          torch.cat([c[2] for c in chunks]), torch.cat([c[3] for c in chunks]))


def _autocast(module: torch.nn.Module, bf16: bool) -> torch.autocast:
    """bf16 autocast on `module`'s device when `bf16`, else a context that changes nothing."""
    return torch.autocast(next(module.parameters()).device.type, dtype=torch.bfloat16, enabled=bf16)


@torch.no_grad()
def head_errors(head: torch.nn.Module, feats: PromptFeatures, batch_size: int = 256) -> np.ndarray:
    """The head's mean absolute error (A,) per action dimension over every real chunk step of `feats` (binned
    dimensions at their argmax bin's centre, as the policy acts)."""
    was_training = head.training
    head.eval()
    total, count = 0.0, 0
    for s in range(0, len(feats), batch_size):
        hidden, mask, actions, step_mask = feats.rows(slice(s, s + batch_size))
        err = (head(hidden, mask).float() - actions).abs()  # (B, K, A)
        total = total + err[step_mask].sum(dim=0).double()
        count += int(step_mask.sum())
    head.train(was_training)
    return (total / max(count, 1)).numpy() if count else np.zeros(feats.actions.shape[-1])


def head_l1(head: torch.nn.Module, feats: PromptFeatures, batch_size: int = 256) -> float:
    """The head's mean L1 over every real chunk step and action dimension of `feats` (the main loss's L1)."""
    return float(head_errors(head, feats, batch_size).mean())


def binned_head(model: torch.nn.Module, dims: tuple[int, ...]) -> None:
    """Give `model` a continuous head that bins `dims`: the same architecture and weights, a fresh bin classifier
    (model.config.head records it, so the saved folder loads as such)."""
    from rynn.model.continuous_head import ContinuousActionHead

    old = model.action_head
    model.config.head = replace(model.config.head, binned_dims=dims)
    head = ContinuousActionHead(model.config.head, old.proj.in_features, old.chunk_size, old.action_dim)
    weights = {k: v for k, v in old.state_dict().items() if not k.startswith("bin_logits.")}
    missing, unexpected = head.load_state_dict(weights, strict=False)
    if unexpected or any(not k.startswith("bin_logits.") for k in missing):
        raise RuntimeError(f"binned head: unexpected {unexpected}, missing {missing}")
    model.action_head = head.to(old.proj.weight.device)


def refit_head(checkpoint: str | Path, out: str | Path, config: HeadRefitConfig | None = None,
               progress: bool = True, on_step: Callable[[int, float], None] | None = None) -> dict[str, Any]:
    """Refit `checkpoint`'s continuous head into the folder `out`; returns the report written to head_refit.json.

    `on_step(step, loss)` is called after every optimiser step (tests interrupt through it).
    """
    from accelerate import Accelerator

    from rynn.loading import load_for_inference
    from rynn.training.data import build_training_data
    from rynn.training.recipe import load_recipe

    cfg = config or HeadRefitConfig()
    checkpoint, out = Path(checkpoint), Path(out)
    recipe_file = checkpoint / TRAIN_CONFIG_FILE
    if not recipe_file.is_file():
        raise FileNotFoundError(f"{recipe_file} not found: a head refit reads the run's datasets and split from the "
                                "training checkpoint's train_config.json (a folder from save_pretrained has none)")
    if (out / REPORT_FILE).is_file():
        raise FileExistsError(f"{out} already holds a refit head ({REPORT_FILE}); pick another --out or delete it")
    bundle = load_for_inference(checkpoint)
    model = bundle.model
    if model.action_head is None:
        raise ValueError(f"{checkpoint} has no continuous head (model.head.enabled is false): nothing to refit")
    recipe = load_recipe(recipe_file)
    data = build_training_data(recipe.data, model.config, recipe.train.seed, Accelerator(cpu=True))
    t0 = time.perf_counter()
    items = policy_items(data.train, cfg.shifted)
    extras = [d for d in cfg.extra_datasets.split(",") if d]
    if extras:  # all of their episodes train (held_out_fraction 0), with the run's tokenizers and sample layout
        extra = build_training_data(replace(recipe.data, datasets=extras, held_out_fraction=0.0), model.config,
                                    recipe.train.seed, Accelerator(cpu=True))
        items += first_frames(policy_items(extra.train), cfg.extra_first_frames)
    train = prompt_features(model, items, data.collate, cfg.feature_batch, "train prompts", progress, cfg.bf16)
    held = prompt_features(model, policy_items(data.held_out), data.collate, cfg.feature_batch, "held-out prompts",
                           progress, cfg.bf16)
    extract_s = time.perf_counter() - t0

    source_head = model.action_head  # "before" is the checkpoint's head, as it acts, also when the refit bins
    if cfg.binned() is not None and cfg.binned() != tuple(model.config.head.binned_dims):
        binned_head(model, cfg.binned())
    head = model.action_head
    head.train()
    for p in model.parameters():
        p.requires_grad_(False)
    for p in head.parameters():
        p.requires_grad_(True)
    optimizer = torch.optim.AdamW(head.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    state_path = out / STATE_FILE
    probe = train.subset(TRAIN_PROBE)
    step, before, fit_before, fit_s, dims_before = 0, None, None, 0.0, None
    rng = torch.Generator().manual_seed(cfg.seed).get_state()  # the head's dropout draws, saved with the state
    if state_path.is_file():
        state = torch.load(state_path, weights_only=True)
        if state["checkpoint"] != str(checkpoint.resolve()) or state["config"] != asdict(cfg):
            raise ValueError(f"{state_path} belongs to another refit (checkpoint {state['checkpoint']}, settings "
                             f"{state['config']}); delete it or pass the same checkpoint and settings")
        head.load_state_dict(state["head"])
        optimizer.load_state_dict(state["optimizer"])
        step, fit_s = int(state["step"]), float(state["fit_s"])
        before, fit_before = float(state["held_out_l1_before"]), float(state["train_l1_before"])
        dims_before, rng = list(state["held_out_error_per_dim_before"]), state["rng"]
    else:
        if out.exists() and any(out.iterdir()):
            raise FileExistsError(f"{out} exists and is not a refit in progress; pick another --out or delete it")
        # a refit of a refit folder leaves out the source's report and state: they describe the source's refit
        shutil.copytree(checkpoint, out, ignore=shutil.ignore_patterns("training_state", REPORT_FILE, STATE_FILE),
                        dirs_exist_ok=True)
        dims_before = [round(float(e), 6) for e in head_errors(source_head, held)]
        before, fit_before = head_l1(source_head, held), head_l1(source_head, probe)

    def save_state() -> None:
        tmp = state_path.with_suffix(".tmp")
        torch.save({"checkpoint": str(checkpoint.resolve()), "config": asdict(cfg), "step": step,
                    "head": head.state_dict(), "optimizer": optimizer.state_dict(), "rng": torch.get_rng_state(),
                    "held_out_l1_before": before, "train_l1_before": fit_before, "fit_s": fit_s,
                    "held_out_error_per_dim_before": dims_before}, tmp)
        tmp.replace(state_path)

    order = StepBatches(len(train), cfg.batch_size, cfg.seed, start=0, rank=0, world=1)
    bar = tqdm(total=cfg.steps, initial=step, desc="head refit", unit="step", disable=not progress)
    held_l1, t1 = before, time.perf_counter()
    with torch.random.fork_rng(devices=[]):  # the caller's global RNG is left as it was
        torch.set_rng_state(rng)
        if not state_path.is_file():
            save_state()  # step 0: from here on the output folder is a refit in progress, which a rerun resumes
        try:
            while step < cfg.steps:
                for group in optimizer.param_groups:
                    group["lr"] = cfg.lr_at(step)
                hidden, mask, actions, step_mask = train.rows(torch.tensor(order.batch(step)))
                with _autocast(head, cfg.bf16):
                    loss, _ = head.loss(hidden, mask, actions, step_mask)
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(head.parameters(), cfg.grad_clip)
                optimizer.step()
                step += 1
                if step % cfg.eval_every == 0 or step == cfg.steps:
                    held_l1 = head_l1(head, held)
                value = loss.item()
                bar.set_postfix(l1=f"{value:.4f}", held_out=f"{held_l1:.4f}")
                bar.update(1)
                if on_step is not None:
                    on_step(step, value)
                if step % cfg.save_every == 0 and step < cfg.steps:
                    fit_s += time.perf_counter() - t1
                    t1 = time.perf_counter()
                    save_state()
        except BaseException:
            fit_s += time.perf_counter() - t1
            save_state()
            raise
        finally:
            bar.close()
    fit_s += time.perf_counter() - t1
    model.save_pretrained(out)  # config and weights; tokenizers, layout and LeRobot files are the checkpoint's
    report = {"source": str(checkpoint), "config": asdict(cfg), "train_samples": len(train),
              "held_out_samples": len(held), "held_out_l1_before": round(before, 6),
              "held_out_l1_after": round(held_l1, 6),
              "held_out_error_per_dim_before": dims_before,
              "held_out_error_per_dim_after": [round(float(e), 6) for e in head_errors(head, held)],
              "train_probe_samples": len(probe),
              "train_l1_before": round(fit_before, 6), "train_l1_after": round(head_l1(head, probe), 6),
              "extract_seconds": round(extract_s, 1),
              "fit_seconds": round(fit_s, 1)}
    (out / REPORT_FILE).write_text(json.dumps(report, indent=1) + "\n")
    state_path.unlink(missing_ok=True)
    return report
