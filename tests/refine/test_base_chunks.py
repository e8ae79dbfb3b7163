"""Stage 2's base-policy nominal chunks (rynn.refine.base_chunks): predictions, cache, and chunk_batch's mix."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rynn.config import ConfigError
from rynn.constants import ACTION_DIM, STATE_DIM, TASK, VIEWS
from rynn.eval.policies import resolve_policy
from rynn.pipeline.stages import load_pipeline
from rynn.refine.base_chunks import base_predictions, cache_path
from rynn.refine.data import RefinerData, RefinerDataConfig
from rynn.refine.errors import ActionErrorConfig, ActionErrors, perturb_window
from rynn.refine.train import load_recipe

from fixtures.rynn_checkpoint import one_torch_thread, tiny_checkpoint  # noqa: F401

ROOT = Path(__file__).resolve().parents[2]
LENGTHS = (5, 3)  # two episodes, the second shorter than K = 4: windows clip at both of its edges
TEXTS = ("put the bowl on the plate", "open the drawer")


def write_data(path: Path, size: int = 8, seed: int = 0) -> Path:
    """A recorded refiner dataset as rynn.refine.data.record writes it (the keys chunk_batch reads); state[0] is
    the global step index, so a batch's samples name their step."""
    rng = np.random.default_rng(seed)
    n = sum(LENGTHS)
    state = rng.normal(0, 0.3, (n, STATE_DIM)).astype(np.float32)
    state[:, 0] = np.arange(n)
    np.savez(path, images=rng.integers(0, 256, (n, len(VIEWS), size, size, 3), dtype=np.uint8), state=state,
             action=rng.uniform(-1, 1, (n, ACTION_DIM)).astype(np.float32), lengths=np.asarray(LENGTHS),
             texts=np.asarray(TEXTS))
    return path


class FakeChunkBase:
    """A deterministic chunk policy whose every value says what it saw: the step (state[0]), the steps since
    reset, its seed, the row of the chunk, both views' means and the instruction's length."""

    def __init__(self, length: int = 3, dim: int = ACTION_DIM, fail_at: int | None = None) -> None:
        self.length, self.dim, self.fail_at, self.calls, self._seed = length, dim, fail_at, 0, -1

    def seed(self, seed: int) -> None:
        self._seed = seed

    def reset(self) -> None:
        self.t, self.queue = 0, []

    def select_action(self, obs: dict) -> np.ndarray:
        """As RynnPolicy: the queued chunk played out, a new one predicted when it is empty."""
        if int(obs["state"][0]) == self.fail_at:
            raise KeyboardInterrupt
        if not self.queue:
            self.queue = list(self.predict_action_chunk(obs))
        return self.queue.pop(0)

    def predict_action_chunk(self, obs: dict) -> np.ndarray:
        if int(obs["state"][0]) == self.fail_at:
            raise KeyboardInterrupt
        self.t += 1
        self.calls += 1
        row = [obs["state"][0], self.t, self._seed, 0.0, obs[VIEWS[0]].mean(), obs[VIEWS[1]].mean(), len(obs[TASK])]
        rows = np.tile(np.asarray(row + [0.0] * (self.dim - len(row)), np.float32)[: self.dim], (self.length, 1))
        rows[:, 3] = np.arange(self.length)
        return rows


def factory_of(policy):
    """A resolver (spec, options) -> factory whose policy is `policy` whatever the spec."""
    return lambda spec, options: (lambda env: policy)


def window(step: int, k: int) -> np.ndarray:
    """The global steps of the end-anchored window at `step`: its episode's last k, the first one repeated."""
    starts = np.cumsum((0,) + LENGTHS[:-1])
    e = int(np.searchsorted(starts, step, side="right") - 1)
    return starts[e] + np.clip(step - starts[e] - np.arange(k)[::-1], 0, LENGTHS[e] - 1)


def direct_chunks(path: Path, length: int, call: str = "predict_action_chunk") -> list[np.ndarray]:
    """The fake base called on the recorded observations by hand, episodes in order: one chunk per step, or with
    call="select_action" one action per step as RefinedPolicy asks for it in evaluation."""
    policy, out = FakeChunkBase(length), []
    with np.load(path) as f:
        images, state, lengths = f["images"], f["state"], f["lengths"]
    step = 0
    for e, n in enumerate(lengths):
        policy.seed(e)
        policy.reset()
        for _ in range(n):
            obs = {VIEWS[0]: images[step, 0], VIEWS[1]: images[step, 1], "state": state[step], TASK: TEXTS[e]}
            out.append(getattr(policy, call)(obs))
            step += 1
    return out


@pytest.fixture
def data_path(tmp_path):
    return write_data(tmp_path / "data-spatial-abc-q2.npz")


@pytest.mark.parametrize("length", [3, 6])
def test_start_anchored_predictions_are_the_base_chunks_cut_or_padded_to_k(data_path, tiny_config, length):
    config = dataclasses.replace(tiny_config, chunk_anchor="start")
    got = base_predictions(data_path, "fake", {}, config, progress=False, resolve=factory_of(FakeChunkBase(length)))
    k = config.chunk_size
    want = np.stack([np.concatenate([c, np.repeat(c[-1:], k, axis=0)])[:k] for c in direct_chunks(data_path, length)])
    np.testing.assert_array_equal(got, want)
    data = RefinerData(data_path, config, got, base_fraction=1.0)
    batch = data.chunk_batch(np.random.default_rng(0), 32, ActionErrorConfig())
    steps = batch["state"][:, 0].astype(int)
    np.testing.assert_array_equal(batch["nominal"], want[steps])  # the chunk of the observation's step


def test_end_anchored_windows_are_assembled_like_the_expert_windows(data_path, tiny_config):
    got = base_predictions(data_path, "fake", {}, tiny_config, progress=False, resolve=factory_of(FakeChunkBase()))
    want = np.stack(direct_chunks(data_path, 3, "select_action"))  # a chunk base plays its chunk out
    assert want[:, 1].tolist() == [1, 1, 1, 2, 2, 1, 1, 1]  # re-planned after 3 steps, and at each reset
    np.testing.assert_array_equal(got, want)
    data = RefinerData(data_path, tiny_config, got, base_fraction=1.0)
    batch = data.chunk_batch(np.random.default_rng(0), 64, ActionErrorConfig())
    steps = batch["state"][:, 0].astype(int)
    assert {0, 5, 7} <= set(steps)  # both episodes' first steps and the last one's end are drawn
    for step, nominal, expert in zip(steps, batch["nominal"], batch["expert"]):
        index = window(step, tiny_config.chunk_size)
        np.testing.assert_array_equal(nominal, want[index])
        np.testing.assert_array_equal(expert, data.arrays["action"][index])


def test_base_fraction_sets_which_nominals_are_the_base_s(data_path, tiny_config):
    base = base_predictions(data_path, "fake", {}, tiny_config, progress=False, resolve=factory_of(FakeChunkBase()))
    errors = ActionErrorConfig(clean_prob=0.0)
    for fraction, expected in ((1.0, True), (0.0, False)):
        batch = RefinerData(data_path, tiny_config, base, fraction).chunk_batch(np.random.default_rng(1), 32, errors)
        assert batch["from_base"].tolist() == [expected] * 32
        from_base = [np.array_equal(n, base[window(step, tiny_config.chunk_size)])
                     for n, step in zip(batch["nominal"], batch["state"][:, 0].astype(int))]
        assert from_base == [expected] * 32
    mixed = RefinerData(data_path, tiny_config, base, 0.5).chunk_batch(np.random.default_rng(1), 64, errors)
    assert 0 < mixed["from_base"].sum() < 64


def test_without_a_base_the_batch_is_the_synthetic_one_drawn_as_before(data_path, tiny_config):
    errors = ActionErrorConfig()
    batch = RefinerData(data_path, tiny_config).chunk_batch(np.random.default_rng(3), 16, errors)
    assert "from_base" not in batch
    rng, data = np.random.default_rng(3), RefinerData(data_path, tiny_config)
    for step, nominal in zip(rng.integers(0, len(data), 16), batch["nominal"]):  # chunk_batch's draws, in order
        e = data.episode_of_step[step]
        start, n = data.starts[e], LENGTHS[e]
        actions = data.arrays["action"][start:start + n]
        index = np.clip(step - start + np.arange(tiny_config.chunk_size) - tiny_config.chunk_size + 1, 0, n - 1)
        want = (actions[index] if rng.random() < errors.clean_prob else
                perturb_window(actions, index, ActionErrors.draw(errors, rng), errors.noise, rng))
        np.testing.assert_array_equal(nominal, want)


def test_the_cache_is_reused_and_named_by_spec_options_and_anchor(data_path, tiny_config):
    first = FakeChunkBase()
    got = base_predictions(data_path, "fake", {"mode": "discrete"}, tiny_config, False, resolve=factory_of(first))
    again = FakeChunkBase()
    np.testing.assert_array_equal(
        base_predictions(data_path, "fake", {"mode": "discrete"}, tiny_config, False, resolve=factory_of(again)), got)
    assert first.calls == 3 and again.calls == 0  # chunks of 3: at steps 0 and 3, and at the second reset
    path = cache_path(data_path, "fake", {"mode": "discrete"}, "end", tiny_config.chunk_size)
    assert path.is_file() and path.parent == data_path.parent and path.name.startswith(data_path.stem)
    others = {cache_path(data_path, "other", {"mode": "discrete"}, "end", 4),
              cache_path(data_path, "fake", {"mode": "continuous"}, "end", 4),
              cache_path(data_path, "fake", {"mode": "discrete"}, "start", 4),
              cache_path(data_path, "fake", {"mode": "discrete"}, "end", 8),
              cache_path(data_path.with_name("data-other.npz"), "fake", {"mode": "discrete"}, "end", 4)}
    assert len(others) == 5 and path not in others


def test_an_interrupted_run_keeps_its_finished_episodes_and_goes_on(data_path, tiny_config):
    with pytest.raises(KeyboardInterrupt):  # in the second episode (steps 5-7)
        base_predictions(data_path, "fake", {}, tiny_config, False, resolve=factory_of(FakeChunkBase(fail_at=6)))
    assert not cache_path(data_path, "fake", {}, "end", 4).is_file()
    rest = FakeChunkBase()
    got = base_predictions(data_path, "fake", {}, tiny_config, False, resolve=factory_of(rest))
    assert rest.calls == 1  # only the second episode again: one 3-step chunk for its 3 steps
    np.testing.assert_array_equal(got, np.stack(direct_chunks(data_path, 3, "select_action")))
    assert [p.name for p in data_path.parent.iterdir() if "partial" in p.name or "tmp" in p.name] == []


def test_a_rynn_checkpoint_resolves_like_rynn_eval(tmp_path, tiny_config, tiny_checkpoint):
    from rynn.policy import RynnPolicy

    data_path = write_data(tmp_path / "data.npz", size=32)
    config = dataclasses.replace(tiny_config, chunk_anchor="start")
    got = base_predictions(data_path, str(tiny_checkpoint), {"mode": "continuous"}, config, progress=False,
                           resolve=resolve_policy)
    policy = RynnPolicy.from_pretrained(tiny_checkpoint, mode="continuous", device="cpu")
    with np.load(data_path) as f:
        images, state = f["images"], f["state"]
    policy.reset()
    for step in range(LENGTHS[0]):  # the first episode by hand
        chunk = policy.predict_action_chunk({VIEWS[0]: images[step, 0], VIEWS[1]: images[step, 1],
                                             "state": state[step], TASK: TEXTS[0]})
        np.testing.assert_allclose(got[step], np.concatenate([chunk, chunk[-1:]])[:4], atol=1e-5)
    with pytest.raises(ValueError, match="trained on 32 px renders.*8 px"):
        base_predictions(write_data(tmp_path / "small.npz"), str(tiny_checkpoint), {}, config, progress=False,
                         resolve=resolve_policy)


def test_bad_base_fraction_and_shapes_are_named(data_path, tiny_config):
    with pytest.raises(ValueError, match="base_fraction must be in \\[0, 1\\], got 1.5"):
        RefinerDataConfig(base_fraction=1.5)
    with pytest.raises(ConfigError, match="base_fraction"):
        load_recipe(ROOT / "recipes/refiner-stage2.yaml", ["data.base_fraction=-0.1"])
    with pytest.raises(ValueError, match=r"shape \(3, 6\).*expected \(K', 7\)"):
        base_predictions(data_path, "fake", {}, dataclasses.replace(tiny_config, chunk_anchor="start"), False,
                         resolve=factory_of(FakeChunkBase(dim=6)))
    with pytest.raises(ValueError, match=r"shape \(6,\) at step 0 \(episode 0\), expected \(7,\)"):
        base_predictions(data_path, "fake", {}, tiny_config, False, resolve=factory_of(FakeChunkBase(dim=6)))
    with pytest.raises(ValueError, match=r"shape \(8, 3\), expected \(8, 7\)"):
        RefinerData(data_path, tiny_config, np.zeros((8, 3), np.float32))
    with pytest.raises(ValueError, match="'noisy-expert'.*simulator"):
        base_predictions(data_path, "noisy-expert", {}, tiny_config, progress=False,
                         resolve=resolve_policy)


def test_the_recipe_stage_trains_on_the_rynn_base_with_stage2_long_s_episodes():
    p = load_pipeline(ROOT / "recipes/refiner-spatial.yaml")
    names = [s.name for s in p.stages]
    assert {"stage2_onpolicy", "eval_rynn_refined_onpolicy"} <= set(names)

    def recipe(name):
        argv = [p.fill(a) for a in next(s for s in p.stages if s.name == name).run]
        i = argv.index("rynn.refine.train")
        return load_recipe(ROOT / argv[i + 1], argv[i + 2:])

    onpolicy, long = recipe("stage2_onpolicy"), recipe("stage2_long")
    assert onpolicy.data.base_policy == p.vars["rynn_base"] and onpolicy.data.base_fraction == 0.5
    assert onpolicy.data.base_options == {"mode": p.vars["rynn_mode"]}
    assert onpolicy.data.key() == long.data.key() and long.data.base_policy is None  # the same recorded episodes
    assert onpolicy.stage == 2 and onpolicy.init_from == long.init_from and onpolicy.train == long.train
    evals = {s.name: [p.fill(a) for a in s.run] for s in p.stages if s.name.startswith("eval_rynn_refined")}
    on, lg = evals["eval_rynn_refined_onpolicy"], evals["eval_rynn_refined_long"]
    assert on[on.index("--out") + 1].endswith("rynn_refined_onpolicy")
    assert on[on.index("--refiner") + 1] == f"{onpolicy.out}/refiner"
    assert [a for a in on if a not in lg] == [f"{onpolicy.out}/refiner", on[on.index("--out") + 1]]


def test_stage_2_trains_on_a_built_in_base_s_predictions(tmp_path):
    from rynn.refine.train import train

    recipe = load_recipe(ROOT / "recipes/refiner-stage2.yaml", [
        f"out={tmp_path}", "init_from=null", "data.image_size=32", "data.base_policy=noop", "data.base_fraction=1.0",
        "train.steps=2", "train.batch_size=2", "model.hidden=32", "model.heads=2", "model.region_queries=2",
        "model.image_size=32"])
    data_path = write_data(tmp_path / f"data-spatial-{recipe.data.key()}-q2.npz", size=32)  # recorded already
    with pytest.raises(ConfigError, match="data.base_policy='noop' needs a policy resolver"):
        train(recipe, progress=False)
    train(recipe, progress=False, resolve_base=resolve_policy)
    cached = cache_path(data_path, "noop", {}, "end", 8)  # the default refiner: K = 8, end-anchored
    assert cached.is_file()
    with np.load(cached) as f:  # the noop base: no motion, the gripper open, at every step
        assert f["nominal"].shape == (sum(LENGTHS), ACTION_DIM) and not f["nominal"][:, :6].any()


def test_the_perturbed_rynn_pair_differs_in_the_refiner_only():
    p = load_pipeline(ROOT / "recipes/refiner-spatial.yaml")
    argv = {s.name: [p.fill(a) for a in s.run] for s in p.stages}
    base, refined = argv["eval_rynn_perturbed"], argv["eval_rynn_refined_onpolicy_perturbed"]
    assert base[base.index("--policy") + 1] == p.vars["rynn_base"] and "--refiner" not in base
    assert base[base.index("--perturb"):base.index("--perturb") + 4] == ["--perturb", "all", "--level", "2"]
    assert [a for a in refined if a not in base] == ["--refiner", "runs/refiner-spatial/stage2_onpolicy/refiner",
                                                     "runs/refiner-spatial/eval/rynn_refined_onpolicy_perturbed"]
    assert [a for a in base if a not in refined] == ["runs/refiner-spatial/eval/rynn_perturbed"]


def test_the_dagger_stage_is_the_onpolicy_stage_driven_by_its_base():
    p = load_pipeline(ROOT / "recipes/refiner-spatial.yaml")

    def recipe(name):
        argv = [p.fill(a) for a in next(s for s in p.stages if s.name == name).run]
        i = argv.index("rynn.refine.train")
        return load_recipe(ROOT / argv[i + 1], argv[i + 2:])

    dagger, onpolicy = recipe("stage2_dagger"), recipe("stage2_onpolicy")
    assert dagger.data.driver == dagger.data.base_policy == p.vars["rynn_base"] and onpolicy.data.driver is None
    assert dagger.data.driver_options == dagger.data.base_options == {"mode": p.vars["rynn_mode"]}
    assert dagger.data.episodes == p.vars["dagger_episodes"] and dagger.data.key() != onpolicy.data.key()
    assert (dagger.init_from, dagger.train, dagger.data.base_fraction) == (
        onpolicy.init_from, onpolicy.train, onpolicy.data.base_fraction)
    evals = {s.name: [p.fill(a) for a in s.run] for s in p.stages}
    on, dg = evals["eval_rynn_refined_onpolicy"], evals["eval_rynn_refined_dagger"]
    assert [a for a in dg if a not in on] == [f"{dagger.out}/refiner", "runs/refiner-spatial/eval/rynn_refined_dagger"]
