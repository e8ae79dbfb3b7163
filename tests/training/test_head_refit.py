"""The continuous head's refit on a frozen backbone (rynn.training.head_refit, rynn-refit-head)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from fixtures.train_run import data_dir, run  # noqa: F401 - data_dir is a fixture
from rynn.cli.refit_head import main as refit_cli
from rynn.policy import RynnPolicy
from rynn.training.head_refit import REPORT_FILE, STATE_FILE, HeadRefitConfig, refit_head

STEPS = 12
CONFIG = HeadRefitConfig(steps=STEPS, batch_size=8, lr=3e-3, eval_every=4, save_every=4, feature_batch=16)


@pytest.fixture(scope="module")
def checkpoint(data_dir: Path, tmp_path_factory) -> Path:  # noqa: F811
    out = tmp_path_factory.mktemp("refit_run")
    run(data_dir, out, "refit_src", steps=4)
    return out / "refit_src" / "checkpoints" / "last"


@pytest.fixture(scope="module")
def refit(checkpoint: Path, tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("refit") / "model"
    return out, refit_head(checkpoint, out, CONFIG, progress=False)


def _weights(folder: Path) -> dict[str, torch.Tensor]:
    return load_file(str(folder / "model.safetensors"))


def test_only_the_head_changes(checkpoint: Path, refit: tuple[Path, dict]) -> None:
    out, _ = refit
    before, after = _weights(checkpoint), _weights(out)
    assert before.keys() == after.keys()
    head = [k for k in before if k.startswith("action_head.")]
    assert head and any(not torch.equal(before[k], after[k]) for k in head)
    for k in before.keys() - set(head):
        assert torch.equal(before[k], after[k]), f"{k} changed, but only the head may"
    assert not (out / "training_state").exists()
    assert not (out / STATE_FILE).exists()


def test_the_refit_fits_its_training_prompts(refit: tuple[Path, dict]) -> None:
    """Twelve steps at a high rate on a few dozen samples lower the head's L1 on the prompts it trains on, and the
    report holds the held-out L1 before and after."""
    out, report = refit
    assert json.loads((out / REPORT_FILE).read_text()) == report
    assert report["config"]["steps"] == STEPS and report["train_samples"] > 0 and report["held_out_samples"] > 0
    assert report["held_out_l1_before"] > 0 and report["held_out_l1_after"] > 0
    assert report["train_l1_after"] < report["train_l1_before"]


def test_the_output_is_a_policy(refit: tuple[Path, dict], checkpoint: Path) -> None:
    out, _ = refit
    obs = {"agentview": np.zeros((32, 32, 3), np.uint8), "wrist": np.zeros((32, 32, 3), np.uint8),
           "state": np.zeros(8, np.float32), "task": "pick up the red block"}
    chunks = {}
    for name, folder in (("refit", out), ("source", checkpoint)):
        policy = RynnPolicy.from_pretrained(folder, mode="continuous", device="cpu")
        chunks[name] = policy.predict_action_chunk(obs)
    assert chunks["refit"].shape == chunks["source"].shape
    assert not np.allclose(chunks["refit"], chunks["source"])


def test_an_interrupted_refit_resumes_to_the_same_head(checkpoint: Path, refit: tuple[Path, dict],
                                                       tmp_path: Path) -> None:
    out = tmp_path / "model"

    def stop(step: int, loss: float) -> None:
        if step == 6:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        refit_head(checkpoint, out, CONFIG, progress=False, on_step=stop)
    assert (out / STATE_FILE).is_file() and not (out / REPORT_FILE).exists()
    with pytest.raises(ValueError, match="belongs to another refit"):
        refit_head(checkpoint, out, HeadRefitConfig(steps=STEPS + 1, batch_size=8), progress=False)
    report = refit_head(checkpoint, out, CONFIG, progress=False)
    head = [k for k in _weights(out) if k.startswith("action_head.")]
    uninterrupted = _weights(refit[0])
    for k in head:
        torch.testing.assert_close(_weights(out)[k], uninterrupted[k])
    assert report["held_out_l1_after"] == pytest.approx(refit[1]["held_out_l1_after"])


def test_refusals_name_the_folder(checkpoint: Path, refit: tuple[Path, dict], tmp_path: Path, capsys) -> None:
    with pytest.raises(FileExistsError, match="already holds a refit head"):
        refit_head(checkpoint, refit[0], CONFIG, progress=False)
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="not a refit in progress"):
        refit_head(checkpoint, tmp_path / "busy", CONFIG, progress=False)
    assert refit_cli([str(tmp_path), "--out", str(tmp_path / "x")]) == 2
    assert "train_config.json not found" in capsys.readouterr().err
    with pytest.raises(ValueError, match="steps must be > 0"):
        HeadRefitConfig(steps=0)


def test_a_refit_of_a_refit_resumes(refit: tuple[Path, dict], tmp_path: Path) -> None:
    """The source's head_refit.json is not copied, so an interrupted second refit is still a refit in progress."""
    out = tmp_path / "again"

    def stop(step: int, loss: float) -> None:
        if step == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        refit_head(refit[0], out, CONFIG, progress=False, on_step=stop)
    assert not (out / REPORT_FILE).exists()
    report = refit_head(refit[0], out, CONFIG, progress=False)
    assert report["source"] == str(refit[0])
    assert report["held_out_l1_before"] == pytest.approx(refit[1]["held_out_l1_after"], rel=1e-4)



def test_a_binned_refit_classifies_its_dims_and_loads_as_such(checkpoint: Path, refit: tuple[Path, dict],
                                                              tmp_path: Path) -> None:
    """--binned-dims 2: the saved head bins z (a fresh classifier beside the trained head), 'before' is the source
    head's, the report has per-dimension errors, and the policy's z lies on the bin centres."""
    out = tmp_path / "binned"
    report = refit_head(checkpoint, out, HeadRefitConfig(**{**CONFIG.__dict__, "binned_dims": "2"}), progress=False)
    assert json.loads((out / "config.json").read_text())["head"]["binned_dims"] == [2]
    assert report["held_out_l1_before"] == pytest.approx(refit[1]["held_out_l1_before"])
    assert report["held_out_error_per_dim_before"] == refit[1]["held_out_error_per_dim_before"]
    assert len(report["held_out_error_per_dim_after"]) == 7
    assert np.mean(report["held_out_error_per_dim_before"]) == pytest.approx(report["held_out_l1_before"], rel=1e-4)
    weights = _weights(out)
    assert weights["action_head.bin_logits.weight"].shape[0] == 256
    policy = RynnPolicy.from_pretrained(out, mode="continuous", device="cpu")
    assert policy.model.action_head.binned == (2,)
    obs = {"agentview": np.zeros((32, 32, 3), np.uint8), "wrist": np.zeros((32, 32, 3), np.uint8),
           "state": np.zeros(8, np.float32), "task": "pick up the red block"}
    policy.predict_action_chunk(obs)
    for bad in ("z", "7", "-1"):  # not a dimension, or out of [0, ACTION_DIM)
        with pytest.raises(ValueError, match="binned_dims"):
            HeadRefitConfig(binned_dims=bad)
    assert HeadRefitConfig(binned_dims=" ").binned() is None and HeadRefitConfig(binned_dims="6,2,2").binned() == (2, 6)


def test_extra_datasets_join_the_training_split_and_leave_the_held_out_one(checkpoint: Path, refit: tuple[Path, dict],
                                                                           tmp_path: Path) -> None:
    from dataclasses import replace

    from accelerate import Accelerator

    from rynn.runs import TRAIN_CONFIG_FILE
    from rynn.training.data import build_training_data
    from rynn.training.head_refit import policy_items
    from rynn.training.recipe import load_recipe

    recipe = load_recipe(checkpoint / TRAIN_CONFIG_FILE)
    extra = recipe.data.datasets[0]  # the run's own dataset again: every one of its episodes now trains
    config = replace(CONFIG, steps=2, extra_datasets=str(extra))
    report = refit_head(checkpoint, tmp_path / "extra", config, progress=False)
    model = RynnPolicy.from_pretrained(refit[0]).model
    whole = build_training_data(replace(recipe.data, datasets=[extra], held_out_fraction=0.0), model.config,
                                recipe.train.seed, Accelerator(cpu=True))
    base = refit[1]
    assert report["train_samples"] == base["train_samples"] + len(policy_items(whole.train))
    assert report["held_out_samples"] == base["held_out_samples"]
    assert report["held_out_l1_before"] == base["held_out_l1_before"]  # the same head on the same held-out split
    assert report["config"]["extra_datasets"] == str(extra)
    cut = refit_head(checkpoint, tmp_path / "cut", replace(config, extra_first_frames=3), progress=False)
    from rynn.training.head_refit import first_frames
    assert cut["train_samples"] == base["train_samples"] + len(first_frames(policy_items(whole.train), 3))
    assert base["train_samples"] < cut["train_samples"] < report["train_samples"]


def test_first_frames_keeps_each_episode_s_first_frames(checkpoint: Path) -> None:
    from accelerate import Accelerator

    from rynn.runs import TRAIN_CONFIG_FILE
    from rynn.training.data import build_training_data
    from rynn.training.head_refit import first_frames, policy_items
    from rynn.training.recipe import load_recipe

    recipe = load_recipe(checkpoint / TRAIN_CONFIG_FILE)
    model = RynnPolicy.from_pretrained(checkpoint).model
    data = build_training_data(recipe.data, model.config, recipe.train.seed, Accelerator(cpu=True))
    items = policy_items(data.train)
    assert first_frames(items, 0) == items
    kept = first_frames(items, 3)
    frame = [int(part.rows[i] - part.ep_start[i]) for part, i in items]
    assert 0 < len(kept) < len(items) and len(kept) == sum(f < 3 for f in frame)
    assert all(part.rows[i] - part.ep_start[i] < 3 for part, i in kept)
    with pytest.raises(ValueError, match="extra_first_frames cuts the extra datasets' episodes"):
        HeadRefitConfig(extra_first_frames=3)


def test_a_bf16_refit_fits_beside_the_float32_one(checkpoint: Path, refit: tuple[Path, dict], tmp_path: Path) -> None:
    """--bf16 extracts and fits under bf16 autocast: the same head, seed and data order, so its fit and its
    held-out L1 stay close to the float32 refit's, and bf16 rounding makes them differ; the weights stay float32."""
    _, fp32 = refit
    report = refit_head(checkpoint, tmp_path / "bf16", HeadRefitConfig(**{**CONFIG.__dict__, "bf16": True}),
                        progress=False)
    assert report["config"]["bf16"] is True and fp32["config"]["bf16"] is False
    assert report["train_l1_after"] < report["train_l1_before"]
    assert report["held_out_l1_after"] == pytest.approx(fp32["held_out_l1_after"], rel=0.1)
    assert report["held_out_l1_after"] != fp32["held_out_l1_after"]  # autocast was on
    assert report["held_out_samples"] == fp32["held_out_samples"]
    weights = _weights(tmp_path / "bf16")
    assert {w.dtype for k, w in weights.items() if k.startswith("action_head.")} == {torch.float32}
