"""Train a GeoRefiner stage: `accelerate launch -m rynn.refine.train recipes/refiner-stage{1,2,3}.yaml [key=value]`.

- Stage 1, geometry pretraining: the text and geometry encoders, the region Q-Former and the depth and region heads
  train on smooth-L1 depth + BCE/Dice region (rynn.refine.losses; the seed's DINOv2 alignment term is dropped);
  the rest is frozen.
- Stage 2, the full refiner (all but the stage-1 heads): nominal chunks are synthetic perturbations of the expert's
  (rynn.refine.errors) and, with `data.base_policy` set, for a `data.base_fraction` of them, the base policy's own
  predictions on the recorded states (rynn.refine.base_chunks, computed once and cached beside the data); the loss
  is Eq. 6. With `data.driver` the recording is DAgger's (rynn.refine.data), and with `data.aggregate` the expert's
  own recording of the same episodes joins it: DAgger trains on the union of the two. With `data.nominal_executed`
  the driver's executed actions are the nominal chunks of a `data.base_fraction` of its own steps.
- Stage 3, adapter only: everything but the benchmark adapter's MLPs is frozen, trained on the action loss alone,
  on another suite's trajectories.

Outputs under `out`: data-*.npz (the recorded episodes), data-*-base-*.npz (the base's predictions; both under
`data_dir` instead when it is set), refiner/
(config.json + model.safetensors, written at the end and on Ctrl-C), train_state.pt (optimizer and step: the same
command resumes) and recipe.json.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from rynn.config import ConfigError, apply_overrides, from_dict, load_yaml, save_json, to_dict
from rynn.refine.adapter import view_adapter
from rynn.refine.base_chunks import Resolver, base_predictions
from rynn.refine.config import RefinerConfig
from rynn.refine.data import RefinerData, RefinerDataConfig, executed_nominals, record
from rynn.refine.encoder import encode_text
from rynn.refine.losses import action_loss, depth_loss, region_loss, stage2_loss
from rynn.refine.model import Refiner, is_refiner_folder, load_refiner, save_refiner

STAGES = (1, 2, 3)
REFINER_DIR, STATE_FILE, RECIPE_FILE = "refiner", "train_state.pt", "recipe.json"
NEW_BY_CONFIG = ("action_encoder.window.",)  # parameters a recipe's model keys may add to init_from's (state_window)
STAGE1_MODULES = ("text", "geometry", "region_qformer", "depth_head", "region_head")
STAGE2_FROZEN = ("depth_head", "region_head")  # temporary stage-1 heads


@dataclass
class RefinerTrainConfig:
    """Optimisation settings."""

    steps: int = 300
    batch_size: int = 16
    lr: float = 1e-3
    weight_decay: float = 0.0
    grad_clip: float = 1.0
    seed: int = 0
    log_every: int = 10

    def __post_init__(self) -> None:
        for name in ("steps", "batch_size", "log_every"):
            if getattr(self, name) < 1:
                raise ConfigError(f"train.{name} must be >= 1, got {getattr(self, name)}")
        if not self.lr > 0:
            raise ConfigError(f"train.lr must be > 0, got {self.lr}")


@dataclass
class RefinerRecipe:
    """One stage's run. With `init_from` (the previous stage's refiner/ folder) the model starts from it, its
    config updated by the recipe's `model` keys (loss weights, say; a key that changes a tensor's shape fails).
    `data_dir` is where the recorded episodes (and the base's cached predictions) are kept, `out` if unset: runs
    that differ only in the model or the steps, such as ablations, then share one recording."""

    name: str = "refiner"
    stage: int = 2
    out: str = "runs/refiner"
    init_from: str | None = None
    data_dir: str | None = None
    model: dict = field(default_factory=dict)
    data: RefinerDataConfig = field(default_factory=RefinerDataConfig)
    train: RefinerTrainConfig = field(default_factory=RefinerTrainConfig)

    def __post_init__(self) -> None:
        if self.stage not in STAGES:
            raise ConfigError(f"stage must be one of {STAGES}, got {self.stage}")
        if self.stage == 3 and not self.init_from:
            raise ConfigError("stage 3 tunes the adapter of a trained refiner: set init_from to a stage-2 refiner/")


def load_recipe(path: str | Path, overrides: list[str] | None = None) -> RefinerRecipe:
    """A recipe from YAML plus `a.b=value` overrides."""
    data = apply_overrides(load_yaml(path), list(overrides or []))
    return from_dict(RefinerRecipe, data)


def build_model(recipe: RefinerRecipe) -> Refiner:
    """A fresh refiner, or the `init_from` one with the recipe's model keys applied."""
    if not recipe.init_from:
        return Refiner(RefinerConfig.from_dict(recipe.model))
    if not is_refiner_folder(recipe.init_from):
        raise FileNotFoundError(f"init_from {recipe.init_from!r} is not a refiner folder (config.json + "
                                "model.safetensors); train the previous stage first")
    start = load_refiner(recipe.init_from)
    config = RefinerConfig.from_dict({**start.config.to_dict(), **recipe.model})
    model = Refiner(config)
    missing, unexpected = model.load_state_dict(start.state_dict(), strict=False)
    new = [k for k in missing if not k.startswith(NEW_BY_CONFIG)]
    if new or unexpected:
        raise ValueError(f"init_from {recipe.init_from!r} does not match the recipe's model: missing {new[:5]}, "
                         f"unexpected {unexpected[:5]}")
    return model


def set_trainable(model: Refiner, stage: int) -> list[torch.nn.Parameter]:
    """Freeze what `stage` does not train; return the parameters it does."""
    for name, p in model.named_parameters():
        module = name.split(".")[0]
        if stage == 1:
            p.requires_grad_(module in STAGE1_MODULES)
        elif stage == 2:
            p.requires_grad_(module not in STAGE2_FROZEN)
        else:
            p.requires_grad_(module == "adapter")
    return [p for p in model.parameters() if p.requires_grad]


def to_inputs(batch: dict, config: RefinerConfig, device: torch.device) -> tuple[torch.Tensor, ...]:
    """(views (B, V, 3, S, S), byte ids (B, L), states (B, S)) of a numpy batch."""
    images = view_adapter(batch["views"], config, device)
    text = torch.as_tensor(encode_text(batch["texts"], config.text_len), device=device)
    return images, text, torch.as_tensor(batch["state"], device=device)


def stage_loss(model: Refiner, data: RefinerData, stage: int, rng: np.random.Generator, recipe: RefinerRecipe,
               device: torch.device) -> tuple[torch.Tensor, dict]:
    """One batch's loss for `stage` and its logged parts."""
    c, b = model.config, recipe.train.batch_size
    if stage == 1:
        batch = data.geometry_batch(rng, b)
        images, text, _ = to_inputs(batch, c, device)
        ctx = model.encode(images, text)
        depth = depth_loss(model.depth_head(ctx.geometry), torch.as_tensor(batch["depth"], device=device))
        region = region_loss(model.region_head(ctx.regions, ctx.geometry),
                             torch.as_tensor(batch["regions"], device=device),
                             torch.as_tensor(batch["region_valid"], device=device))
        return depth + region, {"depth": depth.item(), "region": region.item()}
    batch = data.chunk_batch(rng, b, recipe.data.errors)
    images, text, state = to_inputs(batch, c, device)
    expert = torch.as_tensor(batch["expert"], device=device)
    window = batch.get("window_states")
    out = model(images, text, torch.as_tensor(batch["nominal"], device=device), state,
                None if window is None else torch.as_tensor(window, device=device))
    baseline = action_loss(torch.as_tensor(batch["nominal"], device=device), expert, c).item()
    if stage == 3:
        loss = action_loss(out.refined, expert, c)
        return loss, {"action": loss.item(), "nominal": baseline}
    loss, parts = stage2_loss(out, expert, c)
    return loss, {**parts, "nominal": baseline}


def train(recipe: RefinerRecipe, progress: bool = True, resolve_base: Resolver | None = None) -> Path:
    """Run the recipe's stage; return the refiner folder it wrote. `resolve_base` resolves `data.base_policy` and
    `data.driver` (rynn.eval.policies.resolve_policy, which `python -m rynn.refine.train` passes)."""
    from accelerate import Accelerator
    from accelerate.utils import set_seed

    acc = Accelerator()
    set_seed(recipe.train.seed)
    out = Path(recipe.out)
    model = build_model(recipe)
    c = model.config
    if recipe.data.image_size != c.image_size:
        raise ConfigError(f"data.image_size ({recipe.data.image_size}) must equal the refiner's image_size "
                          f"({c.image_size}): the depth and region targets are at that size")
    paths = [Path(recipe.data_dir or out) / f"data-{d.suite}-{d.key()}-q{c.region_queries}.npz"
             for d in recipe.data.recordings()]  # with data.aggregate, the expert's recording joins the driver's
    with acc.main_process_first():
        for config, path in zip(recipe.data.recordings(), paths, strict=True):
            record(config, c.region_queries, path, progress and acc.is_main_process, resolve=resolve_base)
    base = None
    if recipe.stage != 1 and recipe.data.base_policy:  # stage 1 trains on geometry alone
        if resolve_base is None:
            raise ConfigError(f"data.base_policy={recipe.data.base_policy!r} needs a policy resolver: run "
                              "`python -m rynn.refine.train`, or pass resolve_base=rynn.eval.policies.resolve_policy")
        with acc.main_process_first():
            base = np.concatenate([base_predictions(path, recipe.data.base_policy, recipe.data.base_options, c,
                                                    progress and acc.is_main_process, resolve=resolve_base)
                                   for path in paths])
    if recipe.stage != 1 and recipe.data.nominal_executed:
        if c.chunk_anchor != "end":
            raise ConfigError("data.nominal_executed gives one executed action a step, the nominal windows of "
                              f"chunk_anchor 'end'; the refiner's chunk_anchor is {c.chunk_anchor!r}")
        base = executed_nominals(recipe.data.recordings(), paths)
    data = RefinerData(paths, c, base, recipe.data.base_fraction)
    params = set_trainable(model, recipe.stage)
    optimizer = torch.optim.AdamW(params, lr=recipe.train.lr, weight_decay=recipe.train.weight_decay)
    step = _resume(out, model, optimizer, recipe)
    model, optimizer = acc.prepare(model, optimizer)
    rng = np.random.default_rng([recipe.train.seed, step, acc.process_index])
    if acc.is_main_process:
        out.mkdir(parents=True, exist_ok=True)
        save_json(to_dict(recipe), out / RECIPE_FILE)
    bar = tqdm(total=recipe.train.steps, initial=step, desc=recipe.name, disable=not (progress and acc.is_main_process))
    try:
        model.train()
        while step < recipe.train.steps:
            loss, logs = stage_loss(acc.unwrap_model(model), data, recipe.stage, rng, recipe, acc.device)
            if not torch.isfinite(loss):
                raise FloatingPointError(f"non-finite loss {loss.item()} at step {step} ({logs})")
            optimizer.zero_grad(set_to_none=True)
            acc.backward(loss)
            acc.clip_grad_norm_(params, recipe.train.grad_clip)
            optimizer.step()
            step += 1
            if step % recipe.train.log_every == 0 or step == recipe.train.steps:
                bar.set_postfix({k: f"{v:.4f}" for k, v in logs.items()})
            bar.update(1)
    except KeyboardInterrupt:
        acc.print(f"interrupted: saving step {step}")
        raise
    finally:
        bar.close()
        if acc.is_main_process:
            _save(out, acc.unwrap_model(model), optimizer, step)
    return out / REFINER_DIR


def _save(out: Path, model: Refiner, optimizer: torch.optim.Optimizer, step: int) -> None:
    save_refiner(model, out / REFINER_DIR)
    torch.save({"step": step, "optimizer": optimizer.state_dict()}, out / STATE_FILE)


def _resume(out: Path, model: Refiner, optimizer: torch.optim.Optimizer, recipe: RefinerRecipe) -> int:
    """The step to start from: that of out/train_state.pt (its weights and optimizer loaded) if the run was
    started before with the same recipe, else 0."""
    state_path, recipe_path = out / STATE_FILE, out / RECIPE_FILE
    if not (state_path.is_file() and is_refiner_folder(out / REFINER_DIR) and recipe_path.is_file()):
        return 0
    saved = to_dict(from_dict(RefinerRecipe, json.loads(recipe_path.read_text())))  # keys added since: defaults
    now = to_dict(recipe)
    if {k: v for k, v in saved.items() if k != "train"} != {k: v for k, v in now.items() if k != "train"}:
        raise ValueError(f"{out} holds a run of another recipe ({recipe_path}); use another `out` or delete it")
    state = torch.load(state_path, map_location="cpu", weights_only=True)
    model.load_state_dict(load_refiner(out / REFINER_DIR).state_dict())
    optimizer.load_state_dict(state["optimizer"])
    return int(state["step"])


if __name__ == "__main__":  # `python -m rynn.refine.train RECIPE [key=value ...]`: the command lives in rynn.cli
    from rynn.cli.refine import main

    sys.exit(main())
