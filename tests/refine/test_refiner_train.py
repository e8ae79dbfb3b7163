"""Each stage's recipe runs 2 steps; stage 3 trains the adapter and nothing else."""

from pathlib import Path

import pytest
import torch

from rynn.refine.model import Refiner, load_refiner
from rynn.refine.train import load_recipe, set_trainable, train

RECIPES = Path(__file__).resolve().parents[2] / "recipes"
TINY = ["data.tasks=[0]", "data.episodes=1", "data.max_steps=10", "train.steps=2", "train.batch_size=2",
        "model.hidden=32", "model.heads=2", "model.region_queries=2"]


def _run(tmp_path, stage, init_from=None):
    overrides = TINY + [f"out={tmp_path / f's{stage}'}"]
    if init_from is not None:
        overrides = [o for o in overrides if not o.startswith("model.")] + [f"init_from={init_from}"]
    return train(load_recipe(RECIPES / f"refiner-stage{stage}.yaml", overrides), progress=False)


def test_the_three_stages_run_and_stage_3_changes_only_the_adapter(tmp_path):
    s1 = _run(tmp_path, 1)
    s2 = _run(tmp_path, 2, s1)
    before = load_refiner(s2).state_dict()
    s3 = _run(tmp_path, 3, s2)
    after = load_refiner(s3).state_dict()
    changed = {k for k in before if not torch.equal(before[k], after[k])}
    assert changed and all(k.startswith("adapter.") for k in changed), sorted(changed)
    first = load_refiner(s1).state_dict()
    assert any(not torch.equal(first[k], before[k]) for k in first if k.startswith("blocks."))  # stage 2 trained
    assert all(torch.equal(first[k], before[k]) for k in first if k.startswith("depth_head."))  # its heads frozen


def test_a_run_resumes_from_its_saved_step(tmp_path):
    s1 = _run(tmp_path, 1)
    again = train(load_recipe(RECIPES / "refiner-stage1.yaml", TINY + [f"out={tmp_path / 's1'}", "train.steps=3"]),
                  progress=False)
    state = torch.load(s1.parent / "train_state.pt", weights_only=True)
    assert again == s1 and state["step"] == 3


def test_stage_3_trains_only_adapter_parameters(tiny_config):
    model = Refiner(tiny_config)
    params = set_trainable(model, 3)
    assert {id(p) for p in params} == {id(p) for p in model.adapter_parameters()}


def test_stage_3_needs_a_refiner_to_start_from(tmp_path):
    with pytest.raises(ValueError, match="init_from"):
        load_recipe(RECIPES / "refiner-stage3.yaml", ["init_from=null"])


def test_a_run_with_data_dir_reads_that_recording_and_records_nothing_itself(tmp_path):
    s1 = _run(tmp_path, 1)
    recorded = sorted(s1.parent.glob("data-*.npz"))
    overrides = [o for o in TINY if not o.startswith("model.")]
    s2 = train(load_recipe(RECIPES / "refiner-stage2.yaml", overrides + [
        f"out={tmp_path / 'ablation'}", f"init_from={s1}", f"data_dir={s1.parent}"]), progress=False)
    assert len(recorded) == 1 and not list(s2.parent.glob("data-*.npz"))
    assert sorted(s1.parent.glob("data-*.npz")) == recorded  # the same file was read, none added beside it


def test_a_stage_2_recipe_adds_the_state_window_over_a_stage_1_refiner_without_it(tmp_path):
    s1 = _run(tmp_path, 1)
    overrides = [o for o in TINY if not o.startswith("model.")]
    s2 = train(load_recipe(RECIPES / "refiner-stage2.yaml", overrides + [
        f"out={tmp_path / 'window'}", f"init_from={s1}", "model.state_window=true"]), progress=False)
    model, start = load_refiner(s2), load_refiner(s1)
    assert model.config.state_window and not start.config.state_window
    assert "action_encoder.window.weight" in model.state_dict()
    assert all(torch.equal(start.state_dict()[k], model.state_dict()[k]) for k in start.state_dict()
               if k.startswith("depth_head."))  # stage 1's heads, loaded and frozen
