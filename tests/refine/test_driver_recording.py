"""DAgger recordings (rynn.refine.data.record with data.driver): the driver acts, the expert's shadow action labels
each step, and the recording's key changes only when a driver is set."""

import numpy as np
import pytest

from rynn.config import ConfigError
from rynn.eval.policies import resolve_policy
from rynn.refine.data import RefinerDataConfig, record

STEPS = 10


def _record(tmp_path, name, region_queries, max_steps=STEPS, **driver):
    config = RefinerDataConfig(tasks=(0,), episodes=1, max_steps=max_steps, image_size=32, **driver)
    with np.load(record(config, region_queries, tmp_path / f"{name}.npz", progress=False,
                        resolve=resolve_policy)) as f:
        return {k: f[k] for k in f.files}


def test_an_expert_driver_records_the_expert_s_episode_and_a_still_one_keeps_its_states(tmp_path, tiny_config):
    q = tiny_config.region_queries
    expert = _record(tmp_path, "expert", q)
    shadowed = _record(tmp_path, "shadowed", q, driver="expert")  # a second expert drives: the same episode
    for k in ("images", "state", "action", "lengths"):
        assert np.array_equal(expert[k], shadowed[k]), k
    still = _record(tmp_path, "still", q, driver="noop")  # the driver never moves; the labels still approach
    assert np.array_equal(still["action"][0], expert["action"][0])  # the same first state, the same label
    assert np.abs(np.diff(still["state"][:, :3], axis=0)).max() < 0.01  # the gripper stays where it started
    assert np.abs(np.diff(expert["state"][:, :3], axis=0)).max() > 0.01
    assert np.abs(still["action"][:, :3]).max() > 0.2  # the expert keeps saying where to go


def test_the_key_names_a_driver_only_when_one_is_set(tmp_path):
    plain = RefinerDataConfig()
    assert plain.key() == RefinerDataConfig(driver_options={"mode": "discrete"}).key()  # no driver: as before
    assert RefinerDataConfig(driver="noop").key() not in (plain.key(), RefinerDataConfig(driver="random").key())
    with pytest.raises(ConfigError, match="data.driver='noop' needs a policy resolver"):
        record(RefinerDataConfig(tasks=(0,), episodes=1, max_steps=2, image_size=32, driver="noop"), 2,
               tmp_path / "d.npz", progress=False)


def test_aggregate_trains_on_the_driver_s_and_the_expert_s_episodes_together(tmp_path, tiny_config):
    from rynn.refine.data import RefinerData

    q = tiny_config.region_queries
    config = RefinerDataConfig(tasks=(0,), episodes=1, max_steps=STEPS, image_size=32, driver="noop", aggregate=True)
    driven, expert = config.recordings()
    assert driven is config and (expert.driver, expert.aggregate) == (None, False)
    assert expert.key() == RefinerDataConfig(tasks=(0,), episodes=1, max_steps=STEPS, image_size=32).key()
    assert config.key() == RefinerDataConfig(**{**config.__dict__, "aggregate": False}).key()  # the same recording
    paths = [record(c, q, tmp_path / f"{i}.npz", progress=False, resolve=resolve_policy)
             for i, c in enumerate(config.recordings())]
    data = RefinerData(paths, tiny_config)
    parts = [RefinerData(p, tiny_config) for p in paths]
    assert len(data) == sum(len(p) for p in parts) and data.texts == parts[0].texts + parts[1].texts
    assert np.array_equal(data.arrays["state"], np.concatenate([p.arrays["state"] for p in parts]))
    assert list(data.starts) == [0, len(parts[0])]  # the second recording's episodes follow the first's
    with pytest.raises(ConfigError, match="data.aggregate joins the expert's episodes to a driver's"):
        RefinerDataConfig(aggregate=True)


def test_the_driver_s_executed_actions_are_the_nominal_chunks_of_its_own_steps(tmp_path, tiny_config):
    from rynn.refine.data import EXECUTED, RefinerData, executed_nominals

    q = tiny_config.region_queries
    config = RefinerDataConfig(tasks=(0,), episodes=1, max_steps=STEPS, image_size=32, driver="noisy-expert",
                               aggregate=True, nominal_executed=True)
    assert config.key() == RefinerDataConfig(**{**config.__dict__, "nominal_executed": False}).key()
    paths = [record(c, q, tmp_path / f"{i}.npz", progress=False, resolve=resolve_policy)
             for i, c in enumerate(config.recordings())]
    with np.load(paths[0]) as driven, np.load(paths[1]) as expert:
        assert EXECUTED not in expert.files
        executed, labels = driven[EXECUTED], driven["action"]
    assert executed.shape == labels.shape and not np.allclose(executed, labels)  # the noisy expert's own errors
    base = executed_nominals(config.recordings(), paths)
    assert np.array_equal(base[:STEPS], executed) and np.isnan(base[STEPS:]).all()
    data = RefinerData(paths, tiny_config, base, base_fraction=1.0)
    assert EXECUTED not in data.arrays  # read apart, as the base
    batch = data.chunk_batch(np.random.default_rng(0), 64, config.errors)
    steps = np.random.default_rng(0).integers(0, len(data), 64)  # chunk_batch's first draw: the batch's steps
    assert np.array_equal(batch["from_base"], steps < STEPS)  # the driven steps, and never the expert's
    k = tiny_config.chunk_size
    for row in np.flatnonzero(batch["from_base"]):
        window = np.clip(steps[row] - np.arange(k)[::-1], 0, STEPS - 1)  # the last K steps, the first repeated
        assert np.array_equal(batch["nominal"][row], executed[window])
        assert np.array_equal(batch["expert"][row], labels[window])


def test_executed_nominals_needs_a_driver_and_a_recording_that_kept_them(tmp_path, tiny_config):
    from rynn.refine.data import executed_nominals

    with pytest.raises(ConfigError, match="data.nominal_executed takes nominal chunks from a driver's"):
        RefinerDataConfig(nominal_executed=True)
    with pytest.raises(ConfigError, match="two sources of base chunks"):
        RefinerDataConfig(driver="noop", nominal_executed=True, base_policy="expert")
    driven = RefinerDataConfig(tasks=(0,), episodes=1, max_steps=2, image_size=32, driver="noop")
    path = record(driven, tiny_config.region_queries, tmp_path / "d.npz", progress=False, resolve=resolve_policy)
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files if k != "executed"}
    np.savez(tmp_path / "old.npz", **arrays)  # a driven recording from before they were kept
    with pytest.raises(ValueError, match="old.npz was recorded with driver 'noop' before"):
        executed_nominals([driven], [tmp_path / "old.npz"])


def test_a_refined_driver_acts_through_its_refiner_and_keys_its_own_recording(tmp_path, tiny_config):
    import torch

    from rynn.refine.model import Refiner, save_refiner

    plain = RefinerDataConfig(driver="noisy-expert")
    refined = RefinerDataConfig(driver="noisy-expert", driver_refiner=str(tmp_path / "refiner"))
    assert plain.key() == RefinerDataConfig(driver="noisy-expert", driver_refiner=None).key()  # older keys kept
    assert refined.key() != plain.key()  # another driver, another recording
    union = RefinerDataConfig(**{**refined.__dict__, "aggregate": True}).recordings()
    assert union[1].driver is None and union[1].driver_refiner is None
    with pytest.raises(ConfigError, match="refines a driver: set data.driver too"):
        RefinerDataConfig(driver_refiner="r")
    with pytest.raises(ConfigError, match="would take the refined actions as the nominal chunks"):
        RefinerDataConfig(driver="noop", driver_refiner="r", nominal_executed=True)
    model = Refiner(tiny_config)
    with torch.no_grad():  # a refiner whose residual is its bound on x, whatever it sees
        model.residual_head[1][-1].bias[0] = 10.0
    save_refiner(model, tmp_path / "refiner")
    q = tiny_config.region_queries
    moved = _record(tmp_path, "moved", q, driver="noop", driver_refiner=str(tmp_path / "refiner"))
    still = _record(tmp_path, "still", q, driver="noop")
    assert np.abs(np.diff(still["state"][:, 0])).max() < 0.01  # the noop alone holds still
    assert np.diff(moved["state"][:, 0]).min() > 0.001  # refined, it moves along +x every step
    assert np.array_equal(moved["action"][0], still["action"][0])  # the expert labels the same first state alike


def test_state_labels_are_the_state_labeller_s_and_key_their_own_recording(tmp_path, tiny_config):
    from rynn.sim import make_env
    from rynn.sim.experts import make_expert
    from rynn.sim.experts.state_labels import StateLabeller

    plan = RefinerDataConfig(driver="noop")
    assert plan.key() == RefinerDataConfig(driver="noop", labels="plan").key() != \
        RefinerDataConfig(driver="noop", labels="state").key()
    with pytest.raises(ConfigError, match="labels a driver's states: set data.driver too"):
        RefinerDataConfig(labels="state")
    with pytest.raises(ConfigError, match="data.labels must be one of"):
        RefinerDataConfig(driver="noop", labels="corrective")
    state = _record(tmp_path, "state", tiny_config.region_queries, driver="expert", labels="state", max_steps=40)
    env = make_env("spatial", 0, image_size=32)  # the expert's episode again, the state labeller asked at every step
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    expert, labeller, expected = make_expert(env), StateLabeller(env), []
    for _ in range(len(state["action"])):
        expected.append(labeller.select_action(obs))
        obs, *_ = env.step(expert.select_action(obs))
    env.close()
    assert np.array_equal(state["action"], np.stack(expected))
    assert not np.array_equal(state["action"], _record(tmp_path, "plan", tiny_config.region_queries, driver="expert",
                                                       max_steps=40)["action"])  # they differ where phases end


def test_dart_noise_leaves_the_labels_clean_and_the_states_off_the_expert_s_path(tmp_path, tiny_config):
    from rynn.data.record import noisy_action
    from rynn.data.record_config import ActionNoise
    from rynn.refine.data import DART_SEED
    from rynn.sim import make_env
    from rynn.sim.experts import make_expert

    q = tiny_config.region_queries
    assert RefinerDataConfig(action_noise=0.0).key() == RefinerDataConfig().key() != \
        RefinerDataConfig(action_noise=0.2).key()
    with pytest.raises(ConfigError, match="a driver .* executes its own actions"):
        RefinerDataConfig(driver="noop", action_noise=0.2)
    with pytest.raises(ConfigError, match=r"data.action_noise must be in \[0, 1\]"):
        RefinerDataConfig(action_noise=-0.1)
    clean, noised = _record(tmp_path, "clean", q), _record(tmp_path, "dart", q, action_noise=0.3)
    assert np.array_equal(clean["state"][0], noised["state"][0])
    assert not np.allclose(clean["state"][1:, :3], noised["state"][1:, :3], atol=1e-3)  # the noise moved the arm
    env = make_env("spatial", 0, image_size=32)  # each label is the expert's clean action at the noised state
    obs, _ = env.reset(seed=0, options={"init_state": 0})
    expert, rng, labels = make_expert(env), np.random.default_rng([DART_SEED, 0]), []
    for _ in range(STEPS):
        labels.append(expert.select_action(obs))
        obs, *_ = env.step(noisy_action(labels[-1], ActionNoise(0.3), rng))
    env.close()
    assert np.array_equal(noised["action"], np.stack(labels))
    assert np.abs(noised["action"]).max() <= 1.0  # clean: the noise is in the execution only
    assert np.array_equal(_record(tmp_path, "dart2", q, action_noise=0.3)["state"], noised["state"])  # seeded
