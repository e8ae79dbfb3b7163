"""The training loop: exact resume, Ctrl-C, NaN stop, checkpoint layout, recipes, and the real entry point."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from rynn.config import ConfigError, apply_overrides, from_dict, load_yaml
from rynn.data.lerobot_io import DatasetFeatureError
from rynn.model.pretrained import CheckpointMismatchError, load_pretrained
from rynn.model.rynn_model import RynnModel
from rynn.tokenizers import TokenizerSet
import rynn.training.loop as rt
from fixtures.train_run import data_dir, recipe_dict, run  # noqa: F401 - data_dir is a fixture
from rynn.runs import latest
from rynn.training.data import StepBatches
from rynn.training.loop import NonFiniteLossError
from rynn.training.recipe import Recipe, load_recipe

REPO = Path(__file__).resolve().parents[1]


def test_interrupted_run_resumes_to_the_same_losses(data_dir, tmp_path):
    full = run(data_dir, tmp_path, "full")
    with pytest.raises(KeyboardInterrupt):
        run(data_dir, tmp_path, "cut", stop_at=1)  # Ctrl-C after step 1: saves step 1 before exiting
    assert latest(tmp_path / "cut").name == "step_000001"
    resumed = run(data_dir, tmp_path, "cut")
    assert sorted(resumed) == [2, 3, 4]
    for step in (2, 3, 4):
        for key in ("loss/total", "loss/action_ce", "loss/image_ce", "loss/action_l1", "train/lr"):
            assert resumed[step][key] == pytest.approx(full[step][key], rel=1e-6, abs=1e-7), (step, key)
    assert full[4]["loss/total"] != full[1]["loss/total"]  # the model did train


def test_checkpoint_folder_layout_pruning_and_reload(data_dir, tmp_path):
    run(data_dir, tmp_path, "layout", steps=3, save_every=1, keep_last=2)
    root = tmp_path / "layout" / "checkpoints"
    assert sorted(p.name for p in root.iterdir()) == ["last", "step_000002", "step_000003"]
    assert (root / "last").is_symlink() and (root / "last").resolve().name == "step_000003"
    step = root / "step_000003"
    for name in ("config.json", "model.safetensors", "train_config.json", "vocab.json", "tokenizers",
                 "training_state/progress.json"):
        assert (step / name).exists(), name
    saved = from_dict(Recipe, load_yaml(step / "train_config.json"))
    assert saved.train.steps == 3 and saved.model.vocab_size > 0  # the resolved recipe, vocab filled in
    model, tokenizers = load_pretrained(step)
    assert len(tokenizers.vocab) == model.config.vocab_size
    assert not list(root.glob(".tmp*"))
    # LeRobot's files are written at save time and point at the checkpoint itself, so the folder loads in LeRobot
    from rynn.integrations.lerobot.modeling_rynn import RynnPolicy as LeRobotRynnPolicy

    policy = LeRobotRynnPolicy.from_pretrained(root / "last" / "lerobot")
    assert Path(policy.checkpoint).resolve() == step.resolve()
    assert set(policy.config.input_features) == {"observation.images.agentview", "observation.images.wrist",
                                                 "observation.state"}


def test_resume_refuses_a_run_trained_with_other_tokenizers(data_dir, tmp_path):
    run(data_dir, tmp_path, "tok", steps=1, save_every=1)
    other = tmp_path / "other_tok"
    shutil.copytree(data_dir / "tok", other)
    tokenizers = TokenizerSet.load(other)
    torch.nn.init.normal_(next(tokenizers.vq.parameters()))  # same sizes, different weights
    tokenizers.save(other)
    d = recipe_dict(data_dir, tmp_path, "tok", steps=2)
    d["data"]["tokenizers"], d["data"]["cache_dir"] = str(other), str(tmp_path / "other_cache")
    with pytest.raises(CheckpointMismatchError, match="tokenizers"):
        rt.train(from_dict(Recipe, d))


def test_nonfinite_loss_stops_and_keeps_the_last_good_checkpoint(data_dir, tmp_path, monkeypatch):
    real_forward = RynnModel.forward
    calls = {"n": 0}

    def forward(self, batch):
        calls["n"] += self.training  # count training micro-batches only (not held-out evaluation)
        loss, logs = real_forward(self, batch)
        if calls["n"] > 2 * 2:  # poison step 3 (2 micro-batches per step)
            loss, logs = loss * float("nan"), dict(logs, **{"loss/total": float("nan")})
        return loss, logs

    monkeypatch.setattr(RynnModel, "forward", forward)
    with pytest.raises(NonFiniteLossError, match=r"step 3 .*loss/action_ce="):
        run(data_dir, tmp_path, "nan", eval_every=100)
    root = tmp_path / "nan" / "checkpoints"
    assert latest(tmp_path / "nan").name == "step_000002"
    assert not (root / "step_000003").exists()
    model, _ = load_pretrained(root / "last")
    assert all(torch.isfinite(p).all() for p in model.parameters())


def test_step_batches_are_seeded_sharded_and_cover_each_epoch():
    a = StepBatches(10, batch_size=2, seed=3, start=0, rank=0, world=2)
    b = StepBatches(10, batch_size=2, seed=3, start=0, rank=1, world=2)
    first_epoch = [i for g in range(3) for s in (a, b) for i in s.batch(g)][:10]
    assert sorted(first_epoch) == list(range(10))
    assert a.batch(7) == StepBatches(10, 2, seed=3, start=7, rank=0, world=2).batch(7)
    assert next(iter(StepBatches(10, 2, seed=3, start=7, rank=0, world=2))) == a.batch(7)
    assert a.batch(0) != StepBatches(10, 2, seed=4, start=0, rank=0, world=2).batch(0)


@pytest.mark.parametrize("name", ["tiny-cpu", "base-gpu", "chameleon-7b"])
def test_shipped_recipes_parse(name):
    overrides = ["model.backbone.pretrained_path=/some/local/chameleon"] if name == "chameleon-7b" else []
    recipe = load_recipe(REPO / "recipes" / f"{name}.yaml", overrides)
    assert recipe.name == name and recipe.data.datasets


def test_unknown_recipe_keys_are_named():
    with pytest.raises(ConfigError, match="stepz"):
        load_recipe(REPO / "recipes" / "tiny-cpu.yaml", ["train.stepz=3"])
    with pytest.raises(ConfigError, match="bogus"):
        from_dict(Recipe, apply_overrides({}, ["model.head.bogus=1"]))


def test_missing_dataset_feature_is_named(data_dir, tmp_path):
    d = recipe_dict(data_dir, tmp_path, "views")
    d["model"]["views"] = ["agentview", "top"]
    with pytest.raises(DatasetFeatureError, match="top"):
        rt.train(from_dict(Recipe, d))


@pytest.mark.slow
def test_accelerate_launch_runs_two_steps(data_dir, tmp_path):
    """The real entry point, as the README runs it, in a fresh process under `accelerate launch` on CPU."""
    recipe = tmp_path / "recipe.yaml"
    import yaml

    recipe.write_text(yaml.safe_dump(recipe_dict(data_dir, tmp_path, "launch", steps=2, save_every=2)))
    accelerate = shutil.which("accelerate", path=str(Path(sys.executable).parent)) or "accelerate"
    cmd = [accelerate, "launch", "--config_file", str(REPO / "recipes" / "accelerate" / "cpu.yaml"),
           "-m", "rynn.train", str(recipe), "train.grad_accum=1", "train.mixed_precision=no"]
    env = dict(os.environ, HF_HUB_OFFLINE="1", OMP_NUM_THREADS="1")
    out = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert latest(tmp_path / "launch").name == "step_000002"
    saved = load_yaml(tmp_path / "launch" / "checkpoints" / "last" / "train_config.json")
    assert saved["train"]["grad_accum"] == 1  # the command-line override reached the saved config
    model, _ = load_pretrained(tmp_path / "launch" / "checkpoints" / "last")
    assert np.isfinite(model.action_head.queries.sum().item())


@pytest.mark.slow
def test_sigterm_saves_the_current_step_and_exits(data_dir, tmp_path):
    """A preempted job (SIGTERM) checkpoints where it stopped, like Ctrl-C, and the next run resumes there."""
    import signal
    import time

    import yaml

    recipe = tmp_path / "recipe.yaml"
    recipe.write_text(yaml.safe_dump(recipe_dict(data_dir, tmp_path, "term", steps=100000, save_every=100000,
                                                 eval_every=100000, log_every=100000)))
    env = dict(os.environ, HF_HUB_OFFLINE="1", OMP_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-m", "rynn.train", str(recipe)], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not (tmp_path / "term" / "tensorboard").exists() and time.time() < deadline:
        time.sleep(0.5)
    time.sleep(6)  # past the step-0 evaluation, into the training steps
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=120) == 130
    last = latest(tmp_path / "term")
    assert last is not None and 0 < int(last.name.removeprefix("step_")) < 100000


def test_grouped_batches_hold_one_kind_and_still_cover_every_item_each_epoch():
    kinds = np.array([0] * 37 + [1] * 11)  # 37 VLA items, 11 world-model items
    n, b = len(kinds), 4
    for world in (1, 2):
        samplers = [StepBatches(n, b, seed=5, start=0, rank=r, world=world, kinds=kinds) for r in range(world)]
        per_epoch = n // (b * world)
        windows = [sum((s.batch(g) for s in samplers), []) for g in range(per_epoch)]
        mixed = [w for w in windows if len(set(kinds[w])) > 1]
        assert len(mixed) <= 1  # only the leftovers of the two kinds share a window
        assert sorted(sum(windows, [])) == sorted(samplers[0]._perm(0)[: per_epoch * b * world].tolist())
        assert sorted(samplers[0]._perm(0).tolist()) == list(range(n))  # a permutation: every item once
    a = StepBatches(n, b, seed=5, start=0, rank=0, world=1, kinds=kinds)
    assert a.batch(3) == StepBatches(n, b, seed=5, start=3, rank=0, world=1, kinds=kinds).batch(3)
    assert a.batch(0) != StepBatches(n, b, seed=6, start=0, rank=0, world=1, kinds=kinds).batch(0)
    with pytest.raises(ValueError, match="kinds must give the kind of each of the 48 items"):
        StepBatches(n, b, seed=5, start=0, rank=0, world=1, kinds=kinds[:-1])


def test_head_lr_scale_gives_the_continuous_head_its_own_rate_through_the_schedule():
    """train.head_lr_scale: the head's groups start at lr * scale, the rest at lr, and the schedule keeps the ratio."""
    from transformers import get_cosine_with_min_lr_schedule_with_warmup

    from rynn.testing import TinySpec, tiny_config, tiny_tokenizers
    from rynn.training.recipe import TrainConfig

    spec = TinySpec()
    model = RynnModel(tiny_config(spec, tiny_tokenizers(spec)))
    cfg = TrainConfig(lr=1e-3, head_lr_scale=4.0, warmup_steps=2, steps=10, fused_adamw=False)
    opt = rt.build_optimizer(model, cfg)
    head = {id(p) for p in model.action_head.parameters()}
    seen = set()
    for group in opt.param_groups:
        ids = {id(p) for p in group["params"]}
        assert ids <= head or not ids & head, "a group mixes head and backbone parameters"
        assert group["lr"] == pytest.approx(4e-3 if ids <= head else 1e-3)
        assert group["weight_decay"] == (0.0 if all(p.ndim < 2 for p in group["params"]) else cfg.weight_decay)
        seen |= ids
    assert seen == {id(p) for p in model.parameters()}  # every parameter is optimised, once
    sched = get_cosine_with_min_lr_schedule_with_warmup(opt, 2, 10, min_lr_rate=0.1)
    for _ in range(5):
        opt.step()
        sched.step()
        lrs = sorted({round(g["lr"] / sched.get_last_lr()[0], 6) for g in opt.param_groups})
        assert lrs == [1.0, 4.0]
    with pytest.raises(ConfigError, match="head_lr_scale"):
        TrainConfig(head_lr_scale=0.0)
    plain = rt.build_optimizer(model, TrainConfig(lr=1e-3, fused_adamw=False))  # the two groups of before
    assert [g["weight_decay"] for g in plain.param_groups] == [0.05, 0.0]


def test_bf16_autocast_trains_beside_float32_and_keeps_float32_weights(data_dir, tmp_path):
    """train.mixed_precision=bf16 (section 28's faster step on a CPU with AVX512-BF16): the forward pass runs under
    bf16 autocast, so its losses differ from float32's by rounding only, and the saved weights stay float32."""
    from accelerate.state import AcceleratorState

    fp32 = run(data_dir, tmp_path, "fp32", mixed_precision="no", grad_accum=1)
    AcceleratorState._reset_state(reset_partial_state=True)  # one process holds one precision: a new run's, here
    try:
        bf16 = run(data_dir, tmp_path, "bf16", mixed_precision="bf16", grad_accum=1)
    finally:
        AcceleratorState._reset_state(reset_partial_state=True)  # the next test's runs start from float32 again
    first = ("loss/total", "loss/action_ce", "loss/image_ce", "loss/action_l1")
    for key in first:  # the same initial weights and batch: rounding apart, the same first loss
        assert bf16[1][key] == pytest.approx(fp32[1][key], rel=0.05), key
    assert bf16[1]["loss/total"] != fp32[1]["loss/total"]  # autocast was on: bf16 rounding shows
    assert all(np.isfinite(bf16[s]["loss/total"]) for s in bf16)
    model, _ = load_pretrained(latest(tmp_path / "bf16"))
    assert {p.dtype for p in model.parameters()} == {torch.float32}
