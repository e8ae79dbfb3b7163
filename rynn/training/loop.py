"""The training loop: one Recipe -> a RynnModel trained with accelerate, checkpointed and resumable.

One optimizer step = `grad_accum` micro-batches of `batch_size` samples on every process. `setup` builds the
accelerator, data, model, optimizer and schedule (restoring the last checkpoint); `train` runs it to train.steps,
logging, evaluating on held-out episodes and checkpointing on schedule; Ctrl-C or SIGTERM saves, then stops.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from accelerate import Accelerator, PartialState
from accelerate.utils import DistributedType, FullyShardedDataParallelPlugin, set_seed
from accelerate.utils.imports import get_torch_accelerator_backend
from tqdm.auto import tqdm
from transformers import get_cosine_with_min_lr_schedule_with_warmup

from rynn.constants import SEG_PAD, SEGMENT_IDS
from rynn.model.image_embed import codebook_vectors, with_tokenizer_layout
from rynn.model.rynn_model import RynnModel
from rynn.runs import latest
from rynn.training import checkpoints as ckpt
from rynn.training.data import StepBatches, TrainingData, build_training_data, dataset_kinds, make_loader, to_device
from rynn.training.recipe import Recipe, TrainConfig


HEAD_PREFIX = "action_head."  # RynnModel's continuous head (train.head_lr_scale)


class NonFiniteLossError(RuntimeError):
    """Training produced a NaN or infinite loss; the last good checkpoint is left as it was."""


def build_optimizer(model: torch.nn.Module, cfg: TrainConfig) -> torch.optim.Optimizer:
    """AdamW with weight decay on matrices only (not on norm gains or biases). With head_lr_scale != 1 the
    continuous action head's parameters (`action_head.*`) get their own groups at lr * head_lr_scale; the schedule
    scales every group alike. At 1 the groups are the two of a run without the option, so its state resumes."""
    named = [(n, p) for n, p in model.named_parameters() if p.requires_grad]
    if cfg.head_lr_scale == 1.0:
        parts = [[p for _, p in named]]
    else:
        head = [n.startswith(HEAD_PREFIX) for n, _ in named]
        parts = [[p for (_, p), h in zip(named, head) if not h], [p for (_, p), h in zip(named, head) if h]]
    groups = []
    for params, lr in zip(parts, (cfg.lr, cfg.lr * cfg.head_lr_scale)):
        groups += [
            {"params": [p for p in params if p.ndim >= 2], "weight_decay": cfg.weight_decay, "lr": lr},
            {"params": [p for p in params if p.ndim < 2], "weight_decay": 0.0, "lr": lr},
        ]
    groups = [g for g in groups if g["params"]]
    # fused: one kernel for all parameters (on 2 CPU cores the foreach version took a third of each step)
    return torch.optim.AdamW(groups, lr=cfg.lr, betas=cfg.betas, fused=cfg.fused_adamw)


def make_accelerator(recipe: Recipe) -> Accelerator:
    """The run's Accelerator, from the launch environment; an FSDP launch on a machine without a GPU is made FSDP.

    accelerate (1.16) turns FSDP on only for GPU-like devices: under `accelerate launch` with an FSDP config on a
    CPU-only machine every process finds no accelerator, becomes a one-process run (DistributedType.NO) and trains
    alone, all of them writing the same run folder (`use_cpu: true` in the config does not reach the processes of
    an FSDP launch). Here such a launch gets a gloo process group (cpu=True, accelerate's MULTI_CPU setup) and then
    the FSDP plugin the launcher described, so the model is sharded and the training state saved sharded.
    """
    cfg = recipe.train
    kwargs = {} if cfg.mixed_precision is None else {"mixed_precision": cfg.mixed_precision}
    kwargs.update(log_with="tensorboard", project_dir=str(recipe.run_dir))
    if not _fsdp_launch_without_accelerator():
        return Accelerator(**kwargs)
    plugin = FullyShardedDataParallelPlugin()  # from the launcher's FSDP_* variables (the config's fsdp_config)
    acc = Accelerator(cpu=True, fsdp_plugin=plugin, **kwargs)
    if acc.mixed_precision == "fp16":  # accelerate built a non-FSDP gradient scaler before the switch below
        raise ValueError("FSDP on CPU supports mixed_precision 'no' or 'bf16', not 'fp16'")
    if acc.mixed_precision != "no":
        plugin.set_mixed_precision(acc.mixed_precision)
    acc.state.fsdp_plugin = plugin
    acc.state.distributed_type = PartialState._shared_state["distributed_type"] = DistributedType.FSDP
    return acc


def _fsdp_launch_without_accelerator() -> bool:
    """Several processes launched with an FSDP config (accelerate sets ACCELERATE_USE_FSDP) and no GPU here."""
    return (os.environ.get("ACCELERATE_USE_FSDP", "false").lower() == "true"
            and int(os.environ.get("WORLD_SIZE", "1")) > 1
            and get_torch_accelerator_backend()[0] is None)


@dataclass
class Run:
    """Everything a training loop touches, built once by `setup`."""

    recipe: Recipe
    accelerator: Accelerator
    model: torch.nn.Module
    optimizer: torch.optim.Optimizer
    scheduler: Any
    data: TrainingData
    step: int = 0


def setup(recipe: Recipe) -> Run:
    """Accelerator, tokenizers and data, model, optimizer and schedule; restores the last checkpoint if any."""
    cfg = recipe.train
    acc = make_accelerator(recipe)
    set_seed(cfg.seed)
    data = build_training_data(recipe.data, recipe.model, cfg.seed, acc)
    recipe.model = recipe.model.with_vocab(len(data.tokenizers.vocab), data.tokenizers.fingerprint())
    recipe.model = with_tokenizer_layout(recipe.model, data.tokenizers)
    recipe.model = recipe.model.with_layout(recipe.data.use_state, recipe.data.max_text_tokens,
                                            data.tokenizers.vq.config.image_size)  # the folder says how to feed it
    set_seed(cfg.seed)  # the same initial weights however much randomness building the data used
    model = RynnModel(recipe.model)
    model.set_codebook(codebook_vectors(data.tokenizers.vq))
    optimizer = build_optimizer(model, cfg)
    scheduler = get_cosine_with_min_lr_schedule_with_warmup(
        optimizer, cfg.warmup_steps, cfg.steps, min_lr_rate=cfg.min_lr_ratio
    )
    model, optimizer = acc.prepare(model, optimizer)
    # The scheduler is not prepared (it steps once per optimizer step on every process) and not registered for
    # accelerate's checkpointing, which would pickle it: checkpoints.save writes it as JSON.
    run = Run(recipe, acc, model, optimizer, scheduler, data)
    last = latest(recipe.run_dir)
    if cfg.resume and last is not None:
        run.step = ckpt.restore(acc, last, recipe.model.tokenizer_fingerprint, scheduler)
        acc.print(f"resumed from {last} at step {run.step}")
    return run


# ----- the loop --------------------------------------------------------------------------------------------


def train_step(run: Run, batches: Iterator[dict]) -> tuple[dict[str, float], int]:
    """One optimizer step over grad_accum micro-batches; returns mean logs and the non-pad tokens seen here."""
    acc, cfg = run.accelerator, run.recipe.train
    sums: dict[str, float] = {}
    tokens = 0
    for micro in range(cfg.grad_accum):
        batch = to_device(next(batches), acc.device)
        tokens += int((batch[SEGMENT_IDS] != SEG_PAD).sum())
        sync = micro == cfg.grad_accum - 1
        with acc.no_sync(run.model) if not sync else nullcontext():
            loss, logs = run.model(batch)
            acc.backward(loss / cfg.grad_accum)
        for k, v in logs.items():
            sums[k] = sums.get(k, 0.0) + v / cfg.grad_accum
    _raise_if_not_finite(acc, sums, run.step + 1)
    sums["train/grad_norm"] = float(acc.clip_grad_norm_(run.model.parameters(), cfg.grad_clip))
    run.optimizer.step()
    run.scheduler.step()
    run.optimizer.zero_grad(set_to_none=True)
    run.step += 1
    sums["train/lr"] = run.scheduler.get_last_lr()[0]
    return sums, tokens


def _raise_if_not_finite(acc: Accelerator, logs: dict[str, float], step: int) -> None:
    """Stop every process together when any of them saw a non-finite loss (nothing is saved)."""
    bad = torch.tensor([0.0 if math.isfinite(logs["loss/total"]) else 1.0], device=acc.device)
    if float(acc.reduce(bad, reduction="sum")) > 0:
        terms = ", ".join(f"{k}={v:.4g}" for k, v in sorted(logs.items()))
        raise NonFiniteLossError(f"non-finite loss at step {step} ({terms}); last good checkpoint left intact")


@torch.no_grad()
def evaluate(run: Run) -> dict[str, float]:
    """Mean loss terms over the first eval_batches held-out batches (a fixed set, sharded over processes)."""
    acc, cfg = run.accelerator, run.recipe.train
    if len(run.data.held_out) == 0:
        return {}
    sampler = StepBatches(len(run.data.held_out), cfg.batch_size, seed=cfg.seed, start=0,
                          rank=acc.process_index, world=acc.num_processes)
    loader = iter(make_loader(run.data.held_out, sampler, run.data, 0))
    run.model.eval()
    sums: dict[str, float] = {}
    for _ in range(cfg.eval_batches):
        _, logs = run.model(to_device(next(loader), acc.device))
        for k, v in logs.items():
            sums[k] = sums.get(k, 0.0) + v / cfg.eval_batches
    run.model.train()
    keys = sorted(sums)
    mean = acc.reduce(torch.tensor([sums[k] for k in keys], device=acc.device), reduction="mean")
    return {f"eval/{k}": float(v) for k, v in zip(keys, mean.tolist(), strict=True)}


def save(run: Run) -> Path:
    """Checkpoint the current step (model folder + training state), atomically."""
    acc = run.accelerator
    return ckpt.save(
        acc, run.recipe.run_dir, run.step, model=acc.unwrap_model(run.model), state_dict=acc.get_state_dict(run.model),
        tokenizers=run.data.tokenizers, recipe=run.recipe, keep_last=run.recipe.train.keep_last,
        scheduler=run.scheduler,
    )


def _due(run: Run, every: int) -> bool:
    return run.step % every == 0 or run.step == run.recipe.train.steps


def _log_and_evaluate(run: Run, logs: dict[str, float], tokens: int, seconds: float, bar: tqdm) -> dict[str, float]:
    """At log steps: tokens/s (all processes) to TensorBoard and the bar; at eval steps: held-out losses."""
    acc, cfg = run.accelerator, run.recipe.train
    out = dict(logs)
    if _due(run, cfg.log_every):
        total = float(acc.reduce(torch.tensor([float(tokens)], device=acc.device), reduction="sum"))
        out["train/tokens_per_s"] = total / max(seconds, 1e-9)
        acc.log(out, step=run.step)
        bar.set_postfix(loss=f"{out['loss/total']:.3f}", tok_s=f"{out['train/tokens_per_s']:.0f}")
    if _due(run, cfg.eval_every):
        out.update(_report_eval(run, bar))
    return out


def _report_eval(run: Run, bar: tqdm) -> dict[str, float]:
    """Held-out losses to TensorBoard and the console."""
    ev = evaluate(run)
    run.accelerator.log(ev, step=run.step)
    if ev and run.accelerator.is_main_process:
        bar.write(f"step {run.step}: held-out " + ", ".join(f"{k}={v:.4f}" for k, v in ev.items()))
    return ev


def train(recipe: Recipe, on_step: Callable[[int, dict[str, float]], None] | None = None) -> dict[str, float]:
    """Run a recipe to train.steps (resuming if a checkpoint exists); returns the last train and eval logs.

    on_step(step, logs) is called after every optimizer step (tests use it to record or interrupt a run).
    """
    run = setup(recipe)
    acc, cfg = run.accelerator, recipe.train
    acc.init_trackers("tensorboard")
    with _sigterm_as_interrupt():
        return _loop(run, on_step)


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Treat SIGTERM (a scheduler preempting the job) like Ctrl-C: save, then exit."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _loop(run: Run, on_step: Callable[[int, dict[str, float]], None] | None) -> dict[str, float]:
    """Train from run.step to train.steps, logging, evaluating and checkpointing on schedule."""
    acc, recipe, cfg = run.accelerator, run.recipe, run.recipe.train
    kinds = dataset_kinds(run.data.train) if recipe.data.group_by_kind else None
    sampler = StepBatches(len(run.data.train), cfg.batch_size, cfg.seed, start=run.step * cfg.grad_accum,
                          rank=acc.process_index, world=acc.num_processes, kinds=kinds)
    batches = iter(make_loader(run.data.train, sampler, run.data, recipe.data.num_workers))
    bar = tqdm(total=cfg.steps, initial=run.step, disable=not acc.is_main_process, desc=recipe.name)
    last: dict[str, float] = {}
    if run.step == 0:
        last.update(_report_eval(run, bar))  # the starting point of the held-out curves
    saved_step, tokens, seconds = run.step, 0, 0.0
    try:
        while run.step < cfg.steps:
            t0 = time.perf_counter()
            logs, n = train_step(run, batches)
            tokens, seconds = tokens + n, seconds + time.perf_counter() - t0  # data + compute, not eval/save
            if on_step is not None:
                on_step(run.step, logs)
            last.update(_log_and_evaluate(run, logs, tokens, seconds, bar))
            if _due(run, cfg.log_every):
                tokens, seconds = 0, 0.0
            if _due(run, cfg.save_every):
                save(run)
                saved_step = run.step
            bar.update(1)
    except KeyboardInterrupt:
        if run.step > saved_step:
            acc.print(f"interrupted: saving step {run.step}")
            save(run)
        raise
    finally:
        bar.close()
        acc.end_training()
    return last
