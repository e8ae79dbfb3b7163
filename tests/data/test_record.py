"""rynn-record: no-op filtering, LeRobotDataset round trip with delta_timestamps, interruption and --resume."""

import multiprocessing

import numpy as np
import pytest
from fixtures.record_fakes import IMAGE, CrashingExpertFactory, make_env, make_expert, record_then_crash

from rynn.constants import ACTION, OBS_STATE, TASK, image_key
from rynn.data.record import RecordConfig, is_noop, record
from rynn.data.record_progress import IncompleteRecordingError, Progress, check_recording

AGENT = image_key("agentview")
DELTAS = {ACTION: [0.0, 0.05, 0.1], AGENT: [-0.05, 0.0]}


def load(root, **kwargs):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    return LeRobotDataset("rynn/fake", root=root, **kwargs)


def fake_config(out, **kwargs):
    return RecordConfig(suite="fake", out=out, image_size=IMAGE, **kwargs)


def episode_inits(ds):
    """The init state of every episode, read back from the state column (fake state[1] = init state)."""
    states = np.stack([ds[i][OBS_STATE].numpy() for i in range(len(ds))])
    episodes = np.array([int(ds[i]["episode_index"]) for i in range(len(ds))])
    return [int(states[episodes == e][0, 1]) for e in np.unique(episodes)]


def test_is_noop():
    move = np.array([0.1, 0, 0, 0, 0, 0, -1.0])
    still = np.array([0, 0, 0, 0, 0, 0, -1.0])
    assert not is_noop(still, None)
    assert is_noop(still, move)
    assert not is_noop(still * [1, 1, 1, 1, 1, 1, -1], move)  # gripper command changes
    assert not is_noop(move, still)


def test_record_keeps_successes_drops_noops_and_round_trips(tmp_path):
    out = tmp_path / "ds"
    summary = record(fake_config(out, episodes_per_task=2), make_env, make_expert, plan={"fake": [0, 1]},
                     progress_bar=False)
    assert summary["episodes"] == 2 and summary["state"] == "complete"
    assert summary["tasks"]["fake/1"]["attempted"] == 2 and summary["tasks"]["fake/1"]["saved"] == 0
    assert summary["tasks"]["fake/0"]["frames"] == 6 and summary["tasks"]["fake/0"]["noops_dropped"] == 6
    check_recording(out)
    ds = load(out, delta_timestamps=DELTAS)
    assert ds.num_episodes == 2 and len(ds) == 6 and ds.fps == 20
    item = ds[0]
    assert item[ACTION].shape == (3, 7) and item[AGENT].shape == (2, 3, IMAGE, IMAGE)
    assert item[f"{AGENT}_is_pad"].tolist() == [True, False]
    assert item[TASK] == "fake instruction 0"
    # kept frames are steps 0, 2, 4 of the rollout (odd steps were no-ops)
    assert [float(ds[i][OBS_STATE][0]) for i in range(3)] == [0.0, 2.0, 4.0]
    assert episode_inits(ds) == [0, 1]


def test_existing_output_needs_resume_and_same_settings(tmp_path):
    out = tmp_path / "ds"
    record(fake_config(out, episodes_per_task=1), make_env, make_expert, plan={"fake": [0]}, progress_bar=False)
    with pytest.raises(FileExistsError, match="pass --resume"):
        record(fake_config(out, episodes_per_task=1), make_env, make_expert, plan={"fake": [0]})
    with pytest.raises(ValueError, match=r"'seed': \(0, 1\)"):
        record(fake_config(out, resume=True, seed=1), make_env, make_expert, plan={"fake": [0]})


def test_resume_reads_a_progress_file_older_than_the_noise_dims(tmp_path):
    """Before --action-noise-dims, DART noise went on all six motion dimensions and the key was not written."""
    import json

    from rynn.data.record_progress import PROGRESS_FILE

    out = tmp_path / "ds"
    record(fake_config(out, episodes_per_task=1, action_noise=0.1), make_env, make_expert, plan={"fake": [0]},
           progress_bar=False)
    progress = json.loads((out / PROGRESS_FILE).read_text())
    del progress["config"]["action_noise_dims"]
    (out / PROGRESS_FILE).write_text(json.dumps(progress))
    with pytest.raises(ValueError, match=r"'action_noise_dims': \(\[0, 1, 2, 3, 4, 5\], \[0, 1, 2\]\)"):
        record(fake_config(out, resume=True, action_noise=0.1), make_env, make_expert, plan={"fake": [0]})
    record(fake_config(out, episodes_per_task=2, resume=True, action_noise=0.1, action_noise_dims=(0, 1, 2, 3, 4, 5)),
           make_env, make_expert, plan={"fake": [0]}, progress_bar=False)


def test_interrupt_finalizes_and_resume_continues(tmp_path):
    out = tmp_path / "ds"
    with pytest.raises(KeyboardInterrupt):
        record(fake_config(out, episodes_per_task=4), make_env, CrashingExpertFactory(3, hard=False),
               plan={"fake": [0]}, progress_bar=False)
    assert load(out).num_episodes == 2  # what was saved was finalized
    with pytest.raises(IncompleteRecordingError, match="was interrupted.*2 demonstrations.*--resume"):
        check_recording(out)
    check_recording(out, allow_interrupted=True)
    record(fake_config(out, episodes_per_task=4, resume=True), make_env, make_expert, plan={"fake": [0]},
           progress_bar=False)
    check_recording(out)
    assert episode_inits(load(out)) == [0, 1, 2, 3]


@pytest.mark.slow
def test_hard_crash_rolls_back_to_last_commit(tmp_path):
    out = tmp_path / "ds"
    child = multiprocessing.get_context("spawn").Process(target=record_then_crash, args=(str(out), 4, 2))
    child.start()
    child.join(120)
    assert child.exitcode == 3
    progress = Progress.load(out)
    assert progress.state == "recording" and progress.saved_episodes == 2  # episode 3 was written, not committed
    with pytest.raises(IncompleteRecordingError, match="crashed or is still being written"):
        check_recording(out)
    from rynn.data.lerobot_io import LeRobotSource

    with pytest.raises(IncompleteRecordingError, match="--resume to finish it"):  # rynn's message, not lerobot's
        LeRobotSource(out)
    record(fake_config(out, episodes_per_task=4, resume=True), make_env, make_expert, plan={"fake": [0]},
           progress_bar=False)
    ds = load(out, delta_timestamps=DELTAS)
    assert episode_inits(ds) == [0, 1, 2, 3] and len(ds) == 12


@pytest.mark.slow
@pytest.mark.parametrize("videos", [False, True])
def test_rynn_record_on_the_suite_round_trips(tmp_path, videos):
    from rynn.cli.record import main

    out = tmp_path / "spatial"
    args = ["--suite", "spatial", "--tasks", "0", "--episodes-per-task", "2", "--image-size", "32", "--out", str(out),
            "--quiet"] + (["--videos"] if videos else [])
    assert main(args) == 0
    check_recording(out)
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("rynn/spatial", root=out, delta_timestamps=DELTAS)
    assert ds.num_episodes == 2 and ds.features[AGENT]["dtype"] == ("video" if videos else "image")
    item = ds[len(ds) // 2]
    assert item[ACTION].shape == (3, 7) and item[AGENT].shape == (2, 3, 32, 32)
    assert item[OBS_STATE].shape == (8,) and item[TASK].startswith("pick up the red block")
    assert float(item[AGENT].max()) <= 1.0 and float(item[AGENT].std()) > 0.01  # a real, normalised image
    assert not out.joinpath("images").exists()  # staging folders cleaned up


def test_two_workers_write_the_same_dataset(tmp_path):
    frames = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        record(fake_config(out, episodes_per_task=3, workers=workers), make_env, make_expert, plan={"fake": [0, 1]},
               progress_bar=False)
        ds = load(out)
        frames.append([(ds[i][OBS_STATE].tolist(), ds[i][ACTION].tolist()) for i in range(len(ds))])
    assert frames[0] == frames[1] and len(frames[0]) == 9


def test_cli_refuses_to_overwrite(tmp_path, capsys):
    from rynn.cli.record import main

    out = tmp_path / "exists"
    out.mkdir()
    assert main(["--suite", "spatial", "--out", str(out), "--quiet"]) == 2
    assert "exists; pass --resume" in capsys.readouterr().err


@pytest.mark.slow
def test_sigterm_finalizes_and_resume_finishes(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "spatial"
    args = [sys.executable, "-m", "rynn.cli.record", "--suite", "spatial", "--tasks", "0", "--image-size", "32",
            "--out", str(out), "--commit-every", "2", "--quiet"]
    child = subprocess.Popen(args + ["--episodes-per-task", "50"], env=os.environ.copy(), stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and child.poll() is None:
        progress = Progress.load(out) if out.exists() else None
        if progress is not None and progress.saved_episodes >= 2:
            break
        time.sleep(0.2)
    child.send_signal(signal.SIGTERM)
    _, err = child.communicate(timeout=120)
    assert child.returncode == 130, err.decode()[-2000:]
    progress = Progress.load(out)
    assert progress.state == "interrupted" and 2 <= progress.saved_episodes < 50
    assert load(out).num_episodes == progress.saved_episodes
    done = len(progress.done)
    resumed = subprocess.run(args + ["--episodes-per-task", str(done + 1), "--resume"], env=os.environ.copy())
    assert resumed.returncode == 0
    check_recording(out)
    final = Progress.load(out)
    assert len(final.done) == done + 1 and load(out).num_episodes == final.saved_episodes > progress.saved_episodes


def test_dart_noise_moves_the_env_but_the_label_is_the_clean_action():
    """rynn-record --action-noise: the env executes the expert's action plus noise; the frame keeps the clean
    action the expert chose at that (drifted) state, so the dataset holds corrections."""
    import rynn.sim as rs
    from rynn.data.record import ActionNoise, noisy_action, rollout_demo
    from rynn.sim.experts import make_expert

    class Spy:
        def __init__(self, inner):
            self.inner, self.chosen = inner, []

        def reset(self):
            self.inner.reset()

        def select_action(self, obs):
            a = np.asarray(self.inner.select_action(obs), np.float32)
            self.chosen.append(a)
            return a

    class Executed:
        def __init__(self, env):
            self.env, self.actions, self.unwrapped = env, [], env.unwrapped

        def reset(self, **kw):
            return self.env.reset(**kw)

        def step(self, a):
            self.actions.append(np.asarray(a))
            return self.env.step(a)

    env = Executed(rs.make_env("spatial", 0, image_size=16))
    expert = Spy(make_expert(env.unwrapped))
    demo = rollout_demo(env, expert, "spatial", 0, 0, seed=0, action_noise=ActionNoise(0.2))
    assert demo.success
    executed, chosen = np.stack(env.actions), np.stack(expert.chosen)
    assert np.abs(executed[:, :3] - chosen[:, :3]).mean() > 0.05  # noise was executed on the translation ...
    np.testing.assert_array_equal(executed[:, 3:], chosen[:, 3:])  # ... by default never on rotation or gripper
    kept = [i for i in range(len(chosen)) if not is_noop(chosen[i], chosen[i - 1] if i else None)]
    np.testing.assert_array_equal(demo.frames[ACTION], chosen[kept])  # the labels are the clean actions
    rng = np.random.default_rng(0)
    assert np.array_equal(noisy_action(chosen[0], ActionNoise(0.0), rng), chosen[0])
    rotation_too = noisy_action(chosen[0], ActionNoise(0.2, (0, 1, 2, 3, 4, 5)), rng)
    assert (rotation_too[3:6] != chosen[0][3:6]).all() and rotation_too[6] == chosen[0][6]
    with pytest.raises(ValueError, match="action_noise in"):
        RecordConfig(suite="spatial", out="x", action_noise=-0.1)
    with pytest.raises(ValueError, match="action_noise_dims among the motion dimensions"):
        RecordConfig(suite="spatial", out="x", action_noise=0.2, action_noise_dims=(2, 6))
    identity = RecordConfig(suite="spatial", out="x", action_noise=0.2).identity()
    assert identity["action_noise_dims"] == [0, 1, 2]  # as record_progress.json stores it, so --resume matches


@pytest.mark.slow
def test_perturbed_recording_stores_the_perturbation_and_resume_checks_it(tmp_path, capsys):
    """rynn-record --perturb: one tiny real demo; the paraphrase is the recorded task; --resume must match."""
    import json

    from rynn.cli.record import main
    from rynn.data.record_progress import PROGRESS_FILE
    from rynn.sim import load_suite

    out = tmp_path / "perturbed"
    args = ["--suite", "spatial", "--tasks", "0", "--episodes-per-task", "1", "--image-size", "16", "--out", str(out),
            "--quiet", "--perturb", "language,distractors", "--level", "3", "--seed", "4"]
    assert main(args) == 0
    config = json.loads((out / PROGRESS_FILE).read_text())["config"]
    assert config["perturbation"] == {"factors": ["language", "distractors"], "level": 3, "seed": 4}
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("rynn/spatial", root=out)
    assert ds.num_episodes == 1 and ds[0][TASK] == load_suite("spatial").task(0).paraphrases[2]
    capsys.readouterr()
    assert main([a if a != "3" else "2" for a in args] + ["--resume"]) != 0
    assert "'perturbation': ({'factors': ['language', 'distractors'], 'level': 3, 'seed': 4}, " \
           "{'factors': ['language', 'distractors'], 'level': 2, 'seed': 4})" in capsys.readouterr().err
    clean = tmp_path / "clean"
    record(fake_config(clean, episodes_per_task=1), make_env, make_expert, plan={"fake": [0]}, progress_bar=False)
    with pytest.raises(ValueError, match=r"'perturbation': \(None, \{'factors': \['camera'\], 'level': 2"):
        record(fake_config(clean, resume=True, perturb="camera"), plan={"fake": [0]})


def test_perturb_settings_are_checked_before_recording():
    with pytest.raises(ValueError, match="unknown perturbation factor"):
        RecordConfig(suite="spatial", out="x", perturb="camra")
    with pytest.raises(ValueError, match="level must be an int in 0..3"):
        RecordConfig(suite="spatial", out="x", perturb="camera", level=5)
    with pytest.raises(ValueError, match="an env factory that applies"):
        record(fake_config("x", perturb="camera"), make_env, make_expert, plan={"fake": [0]})
    assert RecordConfig(suite="spatial", out="x").identity()["perturbation"] is None


class _StillDriver:
    """A driver policy that never moves and keeps the gripper open; counts its resets."""

    def __init__(self):
        self.resets, self.seen = 0, []

    def reset(self):
        self.resets += 1

    def select_action(self, obs):
        self.seen.append(obs[TASK])
        return np.array([0, 0, 0, 0, 0, 0, -1.0], np.float32)


def test_a_driver_acts_the_expert_labels_and_failed_episodes_are_kept(tmp_path):
    """rynn-record --driver (DAgger): the env executes the driver's actions, each frame keeps the expert's action at
    the state the driver reached, and an episode that does not succeed is kept too (its states are the point)."""
    from rynn.data.record import rollout_demo

    class Executed:
        def __init__(self, env):
            self.env, self.actions, self.unwrapped = env, [], env

        def reset(self, **kw):
            return self.env.reset(**kw)

        def step(self, a):
            self.actions.append(np.asarray(a))
            return self.env.step(a)

    env, driver = Executed(make_env("fake", 1)), _StillDriver()  # task 1 never succeeds: truncated after 12 steps
    demo = rollout_demo(env, make_expert(env), "fake", 1, 0, seed=0, driver=driver)
    assert not demo.success and demo.saved and demo.length > 0 and driver.resets == 1
    assert np.abs(np.stack(env.actions)[:, :6]).max() == 0  # the driver's still actions were executed
    assert (demo.frames[ACTION][:, 0] == 0.5).all()  # the labels are the expert's (its moving steps; no-ops dropped)
    assert driver.seen[0] == "fake instruction 1"
    assert demo.summary()["success"] is False and demo.summary()["saved"] is True
    plain = rollout_demo(make_env("fake", 1), make_expert(None), "fake", 1, 0, seed=0)
    assert not plain.saved and "success" not in plain.summary()  # without a driver a failure is dropped, as before

    out = tmp_path / "dagger"
    summary = record(fake_config(out, episodes_per_task=2, driver="still"), make_env, make_expert,
                     plan={"fake": [0, 1]}, progress_bar=False, driver_factory=lambda env: _StillDriver())
    assert summary["episodes"] == 4  # task 1's two failures are kept
    assert Progress.load(out).config["driver"] == "still"
    with pytest.raises(ValueError, match="a driven recording needs both"):
        record(fake_config(tmp_path / "x", driver="still"), make_env, make_expert, plan={"fake": [0]})
    with pytest.raises(ValueError, match="pick one"):
        RecordConfig(suite="spatial", out="x", driver="expert", action_noise=0.2)
    with pytest.raises(ValueError, match="need a --driver"):
        RecordConfig(suite="spatial", out="x", driver_mode="discrete")
    with pytest.raises(ValueError, match="need a --driver"):
        RecordConfig(suite="spatial", out="x", driver_labels="corrective")
    with pytest.raises(ValueError, match="driver_labels among"):
        RecordConfig(suite="spatial", out="x", driver="expert", driver_labels="local")
    assert RecordConfig(suite="spatial", out="x", driver="expert", driver_labels="corrective").identity()[
        "driver_labels"] == "corrective"
    assert "driver" not in RecordConfig(suite="spatial", out="x").identity()  # older recordings resume as before
