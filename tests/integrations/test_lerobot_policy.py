"""LeRobot policies behind `rynn-eval --policy DIR`: the loader's folder detection, feature checks and options
(on stand-in folders, without importing LeRobot), and end to end: a tiny rynn recording, ACT trained on it by
`lerobot-train`, and an evaluation of the trained folder at the size it was trained on."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rynn.eval import policies
from rynn.eval.checkpoint_policy import checkpoint_loader
from rynn.eval.policies import resolve_policy
from rynn.integrations.lerobot import policy_loader
from rynn.integrations.lerobot.policy_loader import LeRobotPolicyFactory, lerobot_loader

MODULE = "rynn.integrations.lerobot.policy_loader"
IMAGE_SIZE = 32


@pytest.fixture
def fresh_loaders(monkeypatch):
    """The loaders of a fresh rynn-eval process: the built-ins only (another test may have registered one)."""
    monkeypatch.setattr(policies, "_LOADERS", [])


def act_config(inputs: dict | None = None, action_shape=(7,)) -> dict:
    """A config.json as lerobot-train writes it for ACT on a rynn dataset (the fields the loader reads)."""
    views = {f"observation.images.{v}": {"type": "VISUAL", "shape": [3, IMAGE_SIZE, IMAGE_SIZE]}
             for v in ("agentview", "wrist")}
    default = {**views, "observation.state": {"type": "STATE", "shape": [8]}}
    return {"type": "act", "n_obs_steps": 1, "input_features": default if inputs is None else inputs,
            "output_features": {"action": {"type": "ACTION", "shape": list(action_shape)}},
            "device": "cpu", "chunk_size": 10, "n_action_steps": 10, "temporal_ensemble_coeff": None}


def fake_policy_folder(folder: Path, config: dict | None = None, processors: bool = True) -> Path:
    """A stand-in LeRobot pretrained_model folder: the files the loader looks at, no real weights."""
    folder.mkdir(parents=True)
    (folder / "config.json").write_text(json.dumps(config or act_config()))
    (folder / "model.safetensors").write_bytes(b"")
    if processors:
        for name in ("policy_preprocessor.json", "policy_postprocessor.json"):
            (folder / name).write_text("{}")
    return folder


def test_file_names_are_lerobots():
    from lerobot.utils import constants

    assert policy_loader.PRETRAINED_MODEL_DIR == constants.PRETRAINED_MODEL_DIR
    assert policy_loader.CHECKPOINTS_DIR == constants.CHECKPOINTS_DIR
    assert policy_loader.LAST_CHECKPOINT == constants.LAST_CHECKPOINT_LINK
    assert policy_loader.PREPROCESSOR_FILE == f"{constants.POLICY_PREPROCESSOR_DEFAULT_NAME}.json"
    assert policy_loader.POSTPROCESSOR_FILE == f"{constants.POLICY_POSTPROCESSOR_DEFAULT_NAME}.json"


def test_rynn_eval_tries_the_lerobot_loader_before_the_rynn_one():
    assert policies.builtin_policy_loaders() == ([lerobot_loader, checkpoint_loader], [])


@pytest.mark.slow
def test_a_fresh_process_finds_the_loader(tmp_path):
    folder = fake_policy_folder(tmp_path / "pretrained_model")
    code = ("from rynn.eval.policies import resolve_policy; import sys; f = resolve_policy(sys.argv[1]); "
            "print(type(f).__name__, f.image_size, 'lerobot' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "OMP_NUM_THREADS": "1"}, check=True).stdout.split()
    assert out == ["LeRobotPolicyFactory", str(IMAGE_SIZE), "False"]  # the parent reads JSON, imports no LeRobot


def test_folder_and_run_folders_give_a_picklable_factory(tmp_path, fresh_loaders):
    folder = fake_policy_folder(tmp_path / "run" / "checkpoints" / "000002" / "pretrained_model")
    os.symlink("000002", tmp_path / "run" / "checkpoints" / "last", target_is_directory=True)
    for spec in (folder, folder.parent, tmp_path / "run"):
        factory = resolve_policy(str(spec), {"device": "cpu", "n_action_steps": 5})
        assert isinstance(factory, LeRobotPolicyFactory)
        assert factory.folder == str(folder.resolve()) and factory.image_size == IMAGE_SIZE
        assert dict(factory.options) == {"device": "cpu", "n_action_steps": 5}
        assert pickle.loads(pickle.dumps(factory)) == factory


def test_not_a_policy_folder_gives_the_usual_error(tmp_path, fresh_loaders, capsys):
    from rynn.cli.eval import main

    (tmp_path / "config.json").write_text("[not, json")
    assert lerobot_loader(tmp_path, {}) is None
    with pytest.raises(ValueError, match=r"cannot load a policy from checkpoint folder .*no loader "
                                         r"accepted it \(tried \['lerobot_loader', 'checkpoint_loader'\]\)"):
        resolve_policy(str(tmp_path))
    builtins = r"\['expert', 'random', 'noop', 'noisy-expert'\]"
    with pytest.raises(ValueError, match=r"unknown policy .*expected one of " + builtins):
        resolve_policy(str(tmp_path / "missing"))
    assert main(["--policy", str(tmp_path), "--suite", "spatial", "--out", str(tmp_path / "eval"), "--quiet"]) == 2
    assert "rynn-eval: error: cannot load a policy from checkpoint folder" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("inputs", "action", "message"),
    [
        ({"observation.images.top": {"type": "VISUAL", "shape": [3, 32, 32]},
          "observation.state": {"type": "STATE", "shape": [8]}}, (7,),
         r"the suite has no input observation.images.top \(VISUAL\)"),
        ({"observation.images.agentview": {"type": "VISUAL", "shape": [3, 32, 32]},
          "observation.state": {"type": "STATE", "shape": [14]}}, (7,),
         r"observation.state has shape \(14,\), expected \(8,\)"),
        ({"observation.images.agentview": {"type": "VISUAL", "shape": [3, 32, 48]}}, (7,),
         r"observation.images.agentview has shape \(3, 32, 48\), expected \(3, S, S\)"),
        ({"observation.environment_state": {"type": "ENV", "shape": [20]}}, (7,),
         r"the suite has no input observation.environment_state \(ENV\)"),
        (None, (14,), r"expected one output action of shape \(7,\)"),
    ],
)
def test_features_the_suite_cannot_give_are_named(tmp_path, inputs, action, message):
    folder = fake_policy_folder(tmp_path / "p", act_config(inputs, action))
    with pytest.raises(ValueError, match=message) as info:
        lerobot_loader(folder, {})
    text = str(info.value)
    assert "Expected inputs among {'observation.images.agentview': 'VISUAL (3, S, S)', " in text
    assert "'observation.state': 'STATE (8,)'}" in text and "found inputs {" in text


def test_a_subset_of_the_views_is_fine(tmp_path):
    inputs = {"observation.images.wrist": {"type": "VISUAL", "shape": [3, 64, 64]}}
    assert lerobot_loader(fake_policy_folder(tmp_path / "p", act_config(inputs)), {}).image_size == 64


def test_unknown_options_and_missing_processors_are_errors(tmp_path):
    folder = fake_policy_folder(tmp_path / "p")
    with pytest.raises(ValueError, match=r"unknown options \['mode'\] for the LeRobot act policy .*'n_action_steps'"):
        lerobot_loader(folder, {"mode": "continuous"})
    bare = fake_policy_folder(tmp_path / "bare", processors=False)
    with pytest.raises(ValueError, match=r"without \['policy_preprocessor.json', 'policy_postprocessor.json'\]"):
        lerobot_loader(bare, {})


# --- end to end: record -> lerobot-train ACT -> rynn-eval ---------------------------------------------------------

TINY_ACT = ["--policy.type=act", "--policy.pretrained_backbone_weights=null", "--policy.device=cpu",
            "--policy.push_to_hub=false", "--policy.use_amp=false", "--policy.dim_model=32", "--policy.n_heads=2",
            "--policy.dim_feedforward=64", "--policy.n_encoder_layers=1", "--policy.n_decoder_layers=1",
            "--policy.n_vae_encoder_layers=1", "--policy.chunk_size=10", "--policy.n_action_steps=10"]


@pytest.fixture(scope="module")
def act_run(tmp_path_factory) -> Path:
    """A lerobot-train output folder: ACT, 2 steps, on 2 recorded demos of spatial task 0 at 32 px."""
    from rynn.data.record import RecordConfig, record

    root = tmp_path_factory.mktemp("lerobot_act")
    record(RecordConfig(suite="spatial", tasks=(0,), episodes_per_task=2, image_size=IMAGE_SIZE, out=root / "ds"),
           progress_bar=False)
    cmd = [str(Path(sys.executable).parent / "lerobot-train"), "--dataset.repo_id=rynn/spatial",
           f"--dataset.root={root / 'ds'}", "--dataset.use_imagenet_stats=false", *TINY_ACT, "--steps=2",
           "--batch_size=2", "--num_workers=0", "--save_freq=2", f"--output_dir={root / 'act'}",
           "--wandb.enable=false"]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1"}
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return root / "act"


@pytest.mark.slow
def test_act_trained_by_lerobot_is_evaluated_at_its_size(act_run, tmp_path, fresh_loaders):
    import torch
    from lerobot.envs.utils import preprocess_observation

    from rynn.eval.episode import FAIL_TERMINATED, FAIL_TIMEOUT
    from rynn.eval.evaluate import EvalConfig, evaluate

    folder = act_run / "checkpoints" / "last" / "pretrained_model"
    config = EvalConfig(policy=str(folder), suite="spatial", tasks=(0,), episodes=1, first_init_state=40,
                        out=tmp_path / "eval")
    summary = evaluate(config, progress=False)
    data = json.loads((tmp_path / "eval" / "results.json").read_text())
    assert data["config"]["image_size"] == IMAGE_SIZE
    [episode] = data["episodes"]
    # an exception (a non-finite or mis-shaped action included) would be the episode's failure reason
    assert episode["steps"] > 0 and episode["failure"] in (None, FAIL_TIMEOUT, FAIL_TERMINATED)
    assert summary["latency"]["per_chunk"]["n"] == -(-episode["steps"] // 10)
    assert summary["latency"]["per_action"]["n"] == episode["steps"]

    # The batch is what lerobot-eval makes of an env observation, and actions are finite 7-d float32.
    policy = resolve_policy(str(act_run))(None)
    rng = np.random.default_rng(0)
    obs = {v: rng.integers(0, 256, (IMAGE_SIZE, IMAGE_SIZE, 3), dtype=np.uint8) for v in ("agentview", "wrist")}
    obs["state"] = rng.normal(size=8).astype(np.float32)
    reference = preprocess_observation({"pixels": {v: obs[v] for v in ("agentview", "wrist")},
                                        "agent_pos": obs["state"]})
    batch = policy.to_batch({**obs, "task": "pick it"})
    assert set(batch) == {*reference, "task"} and batch["task"] == ["pick it"]
    for key, value in reference.items():
        assert torch.equal(batch[key], value), key
    policy.reset()
    actions = np.stack([policy.select_action({**obs, "task": "pick it"}) for _ in range(3)])
    assert actions.shape == (3, 7) and actions.dtype == np.float32 and np.all(np.isfinite(actions))
    assert policy.num_chunks_predicted == 1
    with pytest.raises(ValueError, match=r"expected uint8 \(32, 32, 3\)"):
        policy.select_action({**obs, "agentview": np.zeros((64, 64, 3), np.uint8)})


def test_the_rynn_loader_declines_a_lerobot_folder(tmp_path):
    """Whatever the loader order, a LeRobot folder (config.json with a policy `type`) is not a rynn model folder."""
    from rynn.eval.checkpoint_policy import is_model_folder

    folder = fake_policy_folder(tmp_path / "pretrained_model")
    assert not is_model_folder(folder)
    assert checkpoint_loader(folder, {}) is None
