"""Checkpoint folders behind `rynn-eval --policy DIR`: the registered loader, its picklable factory, and an
evaluation on a tiny checkpoint that writes results.json, the Markdown table, the chart and a video."""

from __future__ import annotations

import json
import os
import pickle

import pytest

from rynn.eval.checkpoint_policy import CheckpointPolicyFactory, checkpoint_loader
from rynn.eval.policies import resolve_policy
from rynn.runs import CHECKPOINTS_DIR, LAST
from rynn.policy import RynnPolicy

from fixtures.rynn_checkpoint import TINY_SPEC, one_torch_thread, tiny_checkpoint  # noqa: F401


@pytest.fixture(scope="module")
def checkpoint(tiny_checkpoint):
    return tiny_checkpoint


def test_resolve_policy_gives_a_picklable_factory(checkpoint):
    factory = resolve_policy(str(checkpoint), {"mode": "discrete", "device": "cpu", "n_action_steps": 2})
    assert isinstance(factory, CheckpointPolicyFactory)
    policy = pickle.loads(pickle.dumps(factory))(None)
    assert isinstance(policy, RynnPolicy)
    assert policy.config.mode == "discrete" and policy.config.n_action_steps == 2


def test_run_folder_resolves_to_its_last_checkpoint(checkpoint, tmp_path):
    root = tmp_path / "run" / CHECKPOINTS_DIR
    root.mkdir(parents=True)
    os.symlink(checkpoint, root / "step_000010", target_is_directory=True)
    os.symlink("step_000010", root / LAST, target_is_directory=True)
    factory = checkpoint_loader(tmp_path / "run", {})
    assert factory is not None and factory.folder == str(checkpoint.resolve())


def test_other_folders_are_declined_and_bad_options_refused(checkpoint, tmp_path):
    assert checkpoint_loader(tmp_path, {}) is None
    with pytest.raises(ValueError, match="cannot load a policy"):
        resolve_policy(str(tmp_path), {})
    with pytest.raises(ValueError, match="unknown checkpoint policy options"):
        checkpoint_loader(checkpoint, {"speed": "fast"})
    with pytest.raises(ValueError, match="mode"):
        checkpoint_loader(checkpoint, {"mode": "fast"})
    factory = checkpoint_loader(checkpoint, {"binarize_gripper": True})  # every PolicyConfig field is an option
    assert factory is not None and factory().config.binarize_gripper is True


def test_continuous_mode_needs_a_continuous_head(tmp_path):
    from rynn.model.rynn_model import RynnModel
    from rynn.testing import TinySpec, tiny_config, tiny_tokenizers

    tok = tiny_tokenizers(TinySpec())
    config = tiny_config(TinySpec(), tok)
    config.head.enabled = False
    RynnModel(config).save_pretrained(tmp_path / "ckpt", tok)
    with pytest.raises(ValueError, match="no continuous action head"):
        checkpoint_loader(tmp_path / "ckpt", {"mode": "continuous"})
    assert checkpoint_loader(tmp_path / "ckpt", {"mode": "discrete"}) is not None
    with pytest.raises(ValueError, match="needed by mode continuous"):  # one task routed to the missing head
        checkpoint_loader(tmp_path / "ckpt", {"mode": "discrete", "task_modes": {"open it": "continuous"}})


@pytest.mark.slow
def test_eval_on_a_checkpoint_writes_reports_and_video(checkpoint, tmp_path):
    from rynn.eval.evaluate import EvalConfig, evaluate
    from rynn.eval.report import RESULTS_JSON, RESULTS_MD, SUCCESS_PNG, VIDEOS_DIR

    out = tmp_path / "eval"
    config = EvalConfig(policy=str(checkpoint), out=out, suite="spatial", tasks=(0,), episodes=1, video=1,
                        policy_options={"mode": "continuous", "device": "cpu"})
    summary = evaluate(config, progress=False)
    results = json.loads((out / RESULTS_JSON).read_text())
    assert results["config"]["image_size"] == TINY_SPEC.image_size  # the size the checkpoint was trained on
    assert (out / RESULTS_MD).read_text().strip() and (out / SUCCESS_PNG).stat().st_size > 0
    assert len(list((out / VIDEOS_DIR).glob("*.mp4"))) == 1
    steps = sum(e["steps"] for e in results["episodes"])
    lat = summary["latency"]
    assert 0 < lat["per_chunk"]["n"] < lat["per_action"]["n"]  # the chunk counter reached the harness
    assert lat["per_action"]["n"] == steps and lat["per_chunk"]["n"] == -(-steps // TINY_SPEC.chunk_size)


def test_eval_renders_at_the_checkpoints_size_and_refuses_another(checkpoint, tmp_path):
    """v0 rendered at --image-size 128 whatever the checkpoint was trained on (a silent mismatch)."""
    from rynn.eval.checkpoint_policy import trained_image_size
    from rynn.eval.evaluate import EvalConfig, evaluate, render_size

    assert trained_image_size(checkpoint) == TINY_SPEC.image_size
    assert render_size(None, TINY_SPEC.image_size, "ckpt") == TINY_SPEC.image_size
    assert render_size(None, None, "expert") == 128 and render_size(48, None, "expert") == 48
    config = EvalConfig(policy=str(checkpoint), out=tmp_path / "e", suite="spatial", tasks=(0,), episodes=1,
                        image_size=128, policy_options={"device": "cpu"})
    with pytest.raises(ValueError, match=f"does not match the {TINY_SPEC.image_size} px images"):
        evaluate(config, progress=False)


def test_temporal_ensemble_reaches_the_policy_as_a_loader_option(checkpoint):
    factory = resolve_policy(str(checkpoint), {"device": "cpu", "temporal_ensemble": 0.01})
    policy = factory(None)
    assert policy.config.temporal_ensemble == 0.01  # test_policy.py runs the ensembling itself
    with pytest.raises(ValueError, match="n_action_steps must be unset or 1, got 5"):
        resolve_policy(str(checkpoint), {"device": "cpu", "temporal_ensemble": 0.01, "n_action_steps": 5})
