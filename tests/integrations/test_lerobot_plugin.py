"""rynn as a LeRobot plugin: the `rynn` env (env.py) and the `rynn` / `rynn_expert` policies (configuration_rynn,
modeling_rynn, processor_rynn, export), end to end through the `lerobot-eval` command."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("lerobot")

PLUGIN = "rynn.integrations.lerobot"
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1",
       "HF_HUB_OFFLINE": "1"}


def lerobot_eval(out: Path, *args: str, episodes: int = 2) -> dict:
    """Run the lerobot-eval command on task 0 of the spatial suite at 32 px; its eval_info.json."""
    command = [str(Path(sys.executable).with_name("lerobot-eval")), "--env.type=rynn", "--env.task=spatial",
               "--env.task_ids=[0]", "--env.image_size=32", f"--env.discover_packages_path={PLUGIN}",
               "--policy.device=cpu", f"--eval.n_episodes={episodes}", f"--eval.batch_size={episodes}",
               "--eval.use_async_envs=false", f"--output_dir={out}", *args]
    done = subprocess.run(command, capture_output=True, text=True, timeout=900, env=ENV, cwd=out.parent)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads((out / "eval_info.json").read_text())


def test_env_config_errors_name_the_bad_value():
    from rynn.integrations.lerobot.env import RynnEnvConfig

    with pytest.raises(ValueError, match="nope"):
        RynnEnvConfig(task="nope").suites()
    with pytest.raises(ValueError, match=r"\[99\]"):
        RynnEnvConfig(task_ids=[99]).suites()
    with pytest.raises(ValueError, match="wobble"):
        RynnEnvConfig(perturb=["wobble"])


def test_the_policy_config_passes_rynns_inference_options_through():
    from rynn.integrations.lerobot.configuration_rynn import RynnConfig

    options = {"mode": "discrete", "n_action_steps": 1, "decoding": "sequential", "temperature": 0.5, "top_k": 3,
               "binarize_gripper": True, "exact_zero": True, "temporal_ensemble": 0.01}
    pc = RynnConfig(device="cpu", **options).policy_config()
    assert {k: getattr(pc, k) for k in options} == options
    with pytest.raises(ValueError, match="n_action_steps must be unset or 1"):
        RynnConfig(device="cpu", n_action_steps=2, temporal_ensemble=0.01)


def test_create_envs_gives_lerobots_observation_keys_and_init_states():
    from lerobot.envs.factory import make_env
    from lerobot.envs.utils import env_to_policy_features, preprocess_observation

    from rynn.integrations.lerobot.env import RynnEnvConfig

    config = RynnEnvConfig(task="spatial", task_ids=[1], image_size=16, first_init_state=3,
                           perturb=["light"], level=1)
    envs = make_env(config, n_envs=2)
    assert list(envs) == ["spatial"] and list(envs["spatial"]) == [1]
    vec = envs["spatial"][1]
    obs, info = vec.reset(seed=[1000, 1001])
    assert list(info["init_state"]) == [3, 4]  # (first_init_state + seed) mod 50
    batch = preprocess_observation(obs)
    features = env_to_policy_features(config)
    assert set(batch) == {k for k in features if k != "action"}
    assert batch["observation.images.agentview"].shape == (2, 3, 16, 16)
    assert batch["observation.state"].shape == (2, 8)
    assert list(vec.call("task_description"))[0] and vec.call("_max_episode_steps")[0] > 0
    vec.close()


def test_lerobot_eval_runs_the_expert_and_matches_rynn_eval(tmp_path):
    from rynn.eval.episode import EpisodeSpec
    from rynn.eval.harness import SimEnvFactory, run_episodes
    from rynn.eval.policies import BuiltinPolicyFactory

    info = lerobot_eval(tmp_path / "eval", "--env.expert_action=true", "--policy.type=rynn_expert", "--seed=1000")
    lerobot = info["per_task"][0]["metrics"]["successes"]
    specs = [EpisodeSpec("spatial", 0, init) for init in (0, 1)]  # lerobot-eval's seeds 1000, 1001
    rynn = [r.success for r in run_episodes(specs, BuiltinPolicyFactory("expert"), SimEnvFactory(render=False),
                                            progress=False)]
    assert lerobot == rynn
    assert info["overall"]["pc_success"] == pytest.approx(100.0 * np.mean(rynn))


def test_lerobot_eval_loads_an_exported_rynn_checkpoint(tmp_path):
    from rynn.integrations.lerobot.export import export_for_lerobot
    from rynn.testing import build_tiny_checkpoint

    checkpoint = build_tiny_checkpoint(tmp_path / "ckpt")
    folder = export_for_lerobot(checkpoint)
    assert folder == checkpoint / "lerobot"
    assert json.loads((folder / "config.json").read_text())["type"] == "rynn"
    info = lerobot_eval(tmp_path / "eval", f"--policy.path={folder}", "--policy.mode=discrete",
                        "--env.episode_length=4", episodes=1)
    assert info["overall"]["n_episodes"] == 1 and info["overall"]["pc_success"] == 0.0  # random weights, 4 steps
