"""rynn-eval end to end on the real suite: reports, videos, errors, and bit-for-bit reproducibility."""

import json

import imageio.v2 as imageio
import pytest

from rynn.cli.eval import main
from rynn.eval.evaluate import check_episodes, plan_episodes, resolve_suites


def test_expert_eval_writes_reports_and_video(tmp_path, capsys):
    out = tmp_path / "eval"
    args = ["--policy", "expert", "--suite", "spatial", "--tasks", "0", "--episodes", "2", "--video", "1",
            "--image-size", "32", "--out", str(out), "--quiet"]
    assert main(args) == 0
    table = capsys.readouterr().out
    assert "| spatial | 0 |" in table and "suite mean" in table
    data = json.loads((out / "results.json").read_text())
    assert [(e["task"], e["init_state"]) for e in data["episodes"]] == [(0, 0), (0, 1)]
    assert all(e["success"] and e["failure"] is None and 0 < e["steps"] <= 220 for e in data["episodes"])
    assert data["summary"]["success_rate"] == 1.0
    assert (out / "results.md").read_text() in table
    assert (out / "success.png").stat().st_size > 0
    videos = sorted((out / "videos").glob("*.mp4"))
    assert [v.name for v in videos] == ["spatial_task00_init00.mp4"]
    reader = imageio.get_reader(videos[0])
    assert reader.count_frames() == data["episodes"][0]["steps"] + 1  # the reset frame and one per step
    assert reader.get_data(0).shape == (32, 64, 3)  # agentview | wrist


def test_random_eval_is_reproducible_across_workers(tmp_path):
    digests = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        args = ["--policy", "random", "--suite", "spatial", "--tasks", "1", "--episodes", "2", "--seed", "3",
                "--workers", str(workers), "--image-size", "32", "--out", str(out), "--quiet"]
        assert main(args) == 0
        episodes = json.loads((out / "results.json").read_text())["episodes"]
        digests.append([(e["digest"], e["steps"], e["success"]) for e in episodes])
    assert digests[0] == digests[1] and len({d for d, _, _ in digests[0]}) == 2


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--suite", "spatail"], "unknown suite 'spatail'; expected one of ['spatial', 'object', 'goal', 'long',"),
        (["--tasks", "0,99"], "unknown task id(s) [99] for suite 'spatial'; valid ids are 0..9"),
        (["--episodes", "51"], "expected --episodes <= 50"),
        (["--policy", "expret"], "unknown policy 'expret'"),
    ],
)
def test_bad_arguments_are_named(tmp_path, capsys, args, message):
    base = {"--policy": "noop", "--suite": "spatial", "--out": str(tmp_path / "x")}
    base.update(dict(zip(args[::2], args[1::2], strict=True)))
    assert main([x for kv in base.items() for x in kv] + ["--quiet"]) == 2
    assert message in capsys.readouterr().err


def test_checkpoint_folder_goes_through_a_registered_loader(tmp_path, monkeypatch):
    from fixtures.fake_env import ChunkingPolicy

    from rynn.eval import policies

    monkeypatch.setattr(policies, "_LOADERS", [])
    checkpoint = tmp_path / "checkpoints" / "last"
    checkpoint.mkdir(parents=True)
    calls = []

    def loader(path, options):
        calls.append((path, options))
        return lambda env: ChunkingPolicy(chunk=4)

    policies.register_policy_loader(loader)
    out = tmp_path / "eval"
    args = ["--policy", str(checkpoint), "--mode", "continuous", "--policy-option", "n_action_steps=4",
            "--policy-option", "decoding=parallel", "--suite", "spatial", "--tasks", "0",
            "--episodes", "1", "--first-init-state", "40", "--image-size", "32", "--out", str(out), "--quiet"]
    assert main(args) == 0
    assert calls == [(checkpoint, {"mode": "continuous", "n_action_steps": 4, "decoding": "parallel"})]
    data = json.loads((out / "results.json").read_text())
    assert [e["init_state"] for e in data["episodes"]] == [40] and data["config"]["first_init_state"] == 40
    latency = data["summary"]["latency"]
    steps = data["episodes"][0]["steps"]
    assert latency["per_chunk"]["n"] == -(-steps // 4) and latency["per_action"]["n"] == steps
    assert "| per chunk |" in (out / "results.md").read_text()


def test_plan_covers_every_suite_and_films_the_first_episodes(tmp_path):
    plan = resolve_suites("all", None)
    assert list(plan) == ["spatial", "object", "goal", "long"] and all(t == list(range(10)) for t in plan.values())
    specs = plan_episodes({"goal": [3]}, episodes=3, video=2, out=tmp_path)
    assert [(s.suite, s.task, s.init_state) for s in specs] == [("goal", 3, 0), ("goal", 3, 1), ("goal", 3, 2)]
    assert [s.video_path is not None for s in specs] == [True, True, False]
    assert specs[1].video_path.endswith("videos/goal_task03_init01.mp4")


def test_plan_can_start_past_the_recorded_init_states(tmp_path):
    specs = plan_episodes({"spatial": [0]}, episodes=2, video=1, out=tmp_path, first_init_state=40)
    assert [s.init_state for s in specs] == [40, 41]
    assert specs[0].video_path.endswith("videos/spatial_task00_init40.mp4")
    with pytest.raises(ValueError, match=r"--first-init-state \+ --episodes <= 50.*got 45 \+ 10"):
        check_episodes(10, first_init_state=45)


@pytest.mark.slow
def test_sigterm_stops_a_parallel_run_promptly(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import threading
    import time

    args = [sys.executable, "-m", "rynn.cli.eval", "--policy", "random", "--suite", "all", "--episodes", "50",
            "--workers", "2", "--out", str(tmp_path / "eval")]
    child = subprocess.Popen(args, env=os.environ.copy(), stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)
    err: list[bytes] = []
    reader = threading.Thread(target=lambda: err.extend(iter(lambda: child.stderr.read1(4096), b"")), daemon=True)
    reader.start()
    deadline = time.monotonic() + 180  # a loaded machine imports slowly: wait for the progress bar, not a fixed time
    while b"episodes:" not in b"".join(err) and time.monotonic() < deadline and child.poll() is None:
        time.sleep(0.2)
    time.sleep(2)  # workers spawned and rolling out (the whole run takes minutes)
    assert child.poll() is None
    start = time.monotonic()
    child.send_signal(signal.SIGTERM)
    child.wait(timeout=60)
    reader.join(timeout=10)
    assert child.returncode == 130 and "interrupted" in b"".join(err).decode()
    assert time.monotonic() - start < 30  # queued episodes were cancelled, not run
