"""recipes/refiner-spatial.yaml: each ablation is stage 2 changed in its lever only, and the transfer tunes stage 2's
refiner on the other suite; every comparison is evaluated on the same episodes."""

from pathlib import Path

from rynn.config import to_dict
from rynn.pipeline.stages import load_pipeline
from rynn.refine.config import RefinerConfig
from rynn.refine.train import build_model, load_recipe

ROOT = Path(__file__).resolve().parents[2]
PIPELINE = load_pipeline(ROOT / "recipes/refiner-spatial.yaml")


def _argv(name):
    return [PIPELINE.fill(a) for a in next(s for s in PIPELINE.stages if s.name == name).run]


def _recipe(name):
    argv = _argv(name)
    i = argv.index("rynn.refine.train")
    return load_recipe(ROOT / argv[i + 1], argv[i + 2:])


def _differences(a, b, prefix=""):
    """Dotted keys whose values differ between two nested dicts."""
    keys = set(a) | set(b)
    out = []
    for k in sorted(keys):
        x, y = a.get(k), b.get(k)
        if isinstance(x, dict) and isinstance(y, dict):
            out += _differences(x, y, f"{prefix}{k}.")
        elif x != y:
            out.append(f"{prefix}{k}")
    return out


def test_each_ablation_is_stage_2_changed_in_its_lever_only():
    base = to_dict(_recipe("stage2"))
    levers = {"stage2_nogate": ["model.use_gate"], "stage2_noregions": ["model.use_regions"],
              "stage2_traj3": ["data.episodes"], "stage2_lgate0": ["model.lambda_gate"]}
    for name, lever in levers.items():
        recipe = to_dict(_recipe(name))
        assert _differences(base, recipe) == sorted(lever + ["data_dir", "out"]), name
    assert _recipe("stage2_traj3").data.episodes == 3 and _recipe("stage2").data.episodes == 10


def test_the_noisy_expert_dagger_stages_are_stage_2_driven_by_the_noisy_expert():
    base, dagger, nogate = (to_dict(_recipe(n)) for n in ("stage2", "stage2_dagger_noisy", "stage2_dagger_noisy_nogate"))
    assert _differences(base, dagger) == ["data.driver", "out"] and dagger["data"]["driver"] == "noisy-expert"
    assert dagger["data"]["base_policy"] is None  # a sim-only base: the nominal chunks stay synthetic
    assert _differences(dagger, nogate) == ["data_dir", "model.use_gate", "out"]
    assert _recipe("stage2_dagger_noisy_nogate").data_dir == _recipe("stage2_dagger_noisy").out  # one recording
    assert _recipe("stage2_dagger_noisy").data.key() != _recipe("stage2").data.key()
    agg = _recipe("stage2_dagger_noisy_agg")
    assert _differences(dagger, to_dict(agg)) == ["data.aggregate", "data_dir", "out"] and agg.data.aggregate
    assert [d.key() for d in agg.data.recordings()] == [_recipe("stage2_dagger_noisy").data.key(),
                                                        _recipe("stage2").data.key()]  # the driven and stage 2's
    cut = _recipe("stage2_dagger_noisy_agg_cut")
    assert _differences(to_dict(agg), to_dict(cut)) == ["data.max_steps", "data_dir", "out"]
    assert cut.data.max_steps == PIPELINE.vars["dagger_cut_steps"]
    assert cut.data.recordings()[1].max_steps == cut.data.max_steps  # both recordings are cut
    executed = _recipe("stage2_dagger_noisy_exec")
    assert _differences(dagger, to_dict(executed)) == ["data.nominal_executed", "data_dir", "out"]
    assert executed.data.nominal_executed and executed.data.base_fraction == 0.5
    assert executed.data.key() == _recipe("stage2_dagger_noisy").data.key()  # the same episodes, recorded again
    assert executed.data_dir != _recipe("stage2_dagger_noisy").out  # ... in its own folder, with the executed actions
    agg_executed = _recipe("stage2_dagger_noisy_agg_exec")
    assert _differences(to_dict(executed), to_dict(agg_executed)) == ["data.aggregate", "out"]
    assert agg_executed.data_dir == executed.data_dir  # one recording with the executed actions


def test_the_long_refiner_without_the_gate_is_stage2_long_changed_in_its_lever_only():
    long, nogate = _recipe("stage2_long"), _recipe("stage2_long_nogate")
    assert _differences(to_dict(long), to_dict(nogate)) == ["data_dir", "model.use_gate", "out"]
    assert nogate.data_dir == long.out and long.data.episodes == 30 and long.train.steps == 3000


def test_the_ablation_without_stage_1_builds_the_model_stage_1_would_have_given():
    stage1, nostage1 = _recipe("stage1"), _recipe("stage2_nostage1")
    assert nostage1.init_from is None and _recipe("stage2").init_from == f"{stage1.out}/refiner"
    fresh = build_model(nostage1).config.to_dict()
    expected = RefinerConfig.from_dict({**stage1.model, **_recipe("stage2").model}).to_dict()
    assert fresh == expected
    assert _differences(to_dict(_recipe("stage2")), to_dict(nostage1)) == ["data_dir", "init_from", "model.chunk_anchor",
        "model.chunk_size", "model.heads", "model.hidden", "model.image_size", "model.patch",
        "model.region_queries", "out"]  # the model keys only restate stage 1's


def test_the_ablations_share_stage_1_s_recording_and_their_evaluations_share_the_episodes():
    for name in ("stage2_nogate", "stage2_noregions", "stage2_nostage1", "stage2_lgate0"):  # stage 2 records the same episodes itself
        assert _recipe(name).data_dir == _recipe("stage1").out, name
        assert _recipe(name).data.key() == _recipe("stage2").data.key() == _recipe("stage1").data.key(), name
    assert _recipe("stage2_traj3").data_dir == _recipe("stage1").out  # its own 30 episodes, recorded there
    evals = {s.name: _argv(s.name) for s in PIPELINE.stages if s.name.startswith("eval_ablation_")}
    assert len(evals) == 45  # the bare base, six ablations, eight DAgger refiners, two long ones, two DART, six seeds,
    # DART at two other noise levels (0.15 with four seeds, 0.5 with two), and 0.15 with a nearly linear loss (two),
    # with early shifts in the noisy expert's form (four), with the state window (four), and its DAgger round (four)
    bare = evals.pop("eval_ablation_noisy_expert")
    for name, argv in evals.items():
        run = name.removeprefix("eval_ablation_")
        assert argv[argv.index("--refiner") + 1] == f"{_recipe(run).out}/refiner"
        assert [a for a in argv if a not in bare] == ["--refiner", f"{_recipe(run).out}/refiner",
                                                      argv[argv.index("--out") + 1]], name


def test_the_transfer_tunes_stage_2_s_adapter_on_the_other_suite_and_compares_on_its_episodes():
    stage3 = _recipe("stage3")
    assert stage3.stage == 3 and stage3.init_from == f"{_recipe('stage2').out}/refiner"
    assert stage3.data.suite == "object" != _recipe("stage2").data.suite
    assert stage3.data.episodes * 10 == 100  # 100 trajectories: 10 tasks
    bare = _argv("eval_transfer_noisy_expert")
    assert bare[bare.index("--suite") + 1] == "object"
    for run in ("stage2", "stage3"):
        argv = _argv(f"eval_transfer_{run}")
        assert [a for a in argv if a not in bare] == ["--refiner", f"{_recipe(run).out}/refiner",
                                                      argv[argv.index("--out") + 1]], run


def test_dagger_s_next_round_is_stage2_nogate_driven_through_its_own_refiner():
    nogate, refined = _recipe("stage2_nogate"), _recipe("stage2_dagger_refined")
    assert _differences(to_dict(nogate), to_dict(refined)) == [
        "data.aggregate", "data.driver", "data.driver_refiner", "data_dir", "out"]
    assert refined.data.driver == "noisy-expert" and refined.data.driver_refiner == f"{nogate.out}/refiner"
    assert refined.data.recordings()[1].key() == nogate.data.key()  # the union's other half: stage 2's episodes
    state = _recipe("stage2_dagger_refined_state")
    assert _differences(to_dict(refined), to_dict(state)) == ["data.labels", "out"] and state.data.labels == "state"
    assert state.data.key() != refined.data.key()  # its own recording, beside the other in one data_dir


def test_dart_for_the_refiner_is_stage2_nogate_with_the_expert_s_execution_noised():
    nogate, dart = _recipe("stage2_nogate"), _recipe("stage2_dart_nogate")
    assert _differences(to_dict(nogate), to_dict(dart)) == ["data.action_noise", "data_dir", "out"]
    assert dart.data.action_noise == 0.3 and dart.data.driver is None
    gated = _recipe("stage2_dart")
    assert _differences(to_dict(_recipe("stage2")), to_dict(gated)) == ["data.action_noise", "data_dir", "out"]
    assert gated.data_dir == dart.data_dir  # one recording


def test_the_seed_runs_differ_from_theirs_in_the_training_seed_only():
    for run in ("stage2_nogate", "stage2_dart_nogate"):
        assert _recipe(run).train.seed == 0
        for seed in (1, 2, 3):
            other = _recipe(f"{run}_seed{seed}")
            assert _differences(to_dict(_recipe(run)), to_dict(other)) == ["out", "train.seed"], (run, seed)
            assert other.train.seed == seed and other.data.key() == _recipe(run).data.key()
            assert other.data_dir == (_recipe(run).data_dir or _recipe(run).out)  # the same recording


def test_each_ensemble_is_its_four_seeds_on_the_episodes_of_its_rows():
    bare, bare_perturbed = _argv("eval_ablation_noisy_expert"), _argv("eval_noisy_expert_perturbed")
    for run in ("stage2_nogate", "stage2_dart_nogate"):
        members = ",".join(f"{_recipe(r).out}/refiner" for r in (run, f"{run}_seed1", f"{run}_seed2", f"{run}_seed3"))
        for name, base in ((f"eval_ensemble_{run}", bare), (f"eval_ensemble_{run}_perturbed", bare_perturbed)):
            if name not in {s.name for s in PIPELINE.stages}:
                continue
            argv = _argv(name)
            assert [a for a in argv if a not in base] == ["--refiner", members, argv[argv.index("--out") + 1]], name
    assert "eval_ensemble_stage2_dart_nogate_perturbed" in {s.name for s in PIPELINE.stages}


def test_dart_s_noise_levels_differ_from_it_in_the_level_and_the_seed_only():
    dart = _recipe("stage2_dart_nogate")
    for sigma, level in (("s15", 0.15), ("s50", 0.5)):
        run = _recipe(f"stage2_dart_{sigma}_nogate")
        assert _differences(to_dict(dart), to_dict(run)) == ["data.action_noise", "data_dir", "out"], sigma
        assert run.data.action_noise == level and run.data.key() != dart.data.key()  # its own recording
        for seed in (1, 2, 3) if sigma == "s15" else (1,):
            other = _recipe(f"stage2_dart_{sigma}_nogate_seed{seed}")
            assert _differences(to_dict(run), to_dict(other)) == ["out", "train.seed"] and other.train.seed == seed
            assert other.data_dir == run.data_dir  # the same recording
    bare = _argv("eval_noisy_expert_perturbed")
    for run in ("stage2_dart_s15_nogate", *(f"stage2_dart_s15_nogate_seed{seed}" for seed in (1, 2, 3))):
        argv = _argv(f"eval_{run}_perturbed")
        assert [a for a in argv if a not in bare] == ["--refiner", f"{_recipe(run).out}/refiner",
                                                      argv[argv.index("--out") + 1]], run


def test_the_linear_loss_runs_are_dart_at_0_15_changed_in_the_loss_s_beta_only():
    for suffix in ("", "_seed1"):
        base, run = _recipe(f"stage2_dart_s15_nogate{suffix}"), _recipe(f"stage2_dart_s15_beta05_nogate{suffix}")
        assert _differences(to_dict(base), to_dict(run)) == ["model.action_beta", "out"], suffix
        assert run.model["action_beta"] == 0.05 and run.data_dir == base.data_dir  # the same recording


def test_the_motion_form_and_window_runs_are_dart_at_0_15_changed_in_their_lever_only():
    for suffix in ("", "_seed1", "_seed2", "_seed3"):
        base = _recipe(f"stage2_dart_s15_nogate{suffix}")
        for lever, key in (("motion", "data.errors.early"), ("window", "model.state_window")):
            run = _recipe(f"stage2_dart_s15_{lever}_nogate{suffix}")
            assert _differences(to_dict(base), to_dict(run)) == [key, "out"], (lever, suffix)
            assert run.data_dir == base.data_dir and run.data.key() == base.data.key()  # the same recording
        assert _recipe(f"stage2_dart_s15_motion_nogate{suffix}").data.errors.early == "motion"
        assert base.data.errors.early == "gripper"
        assert _recipe(f"stage2_dart_s15_window_nogate{suffix}").model["state_window"] is True


def test_seed_selection_validates_on_other_episodes_and_reports_the_held_out_runs_of_the_same_seeds():
    runs = ["stage2_dart_s15_nogate", *(f"stage2_dart_s15_nogate_seed{s}" for s in (1, 2, 3))]
    for run in runs:
        val, held = _argv(f"eval_validation_{run}"), _argv(f"eval_ablation_{run}")
        assert [(a, b) for a, b in zip(val, held) if a != b] == [
            ("30", "40"), (val[val.index("--out") + 1], held[held.index("--out") + 1])], run
    select = _argv("select_stage2_dart_s15_nogate")
    lists = {flag: select[select.index(flag) + 1].split(",") for flag in ("--validation", "--heldout", "--perturbed")}
    for flag, stage in (("--validation", "eval_validation_{}"), ("--heldout", "eval_ablation_{}"),
                        ("--perturbed", "eval_{}_perturbed")):
        assert lists[flag] == [_argv(stage.format(r))[_argv(stage.format(r)).index("--out") + 1] + "/results.json"
                               for r in runs], flag
    assert select[select.index("--refiners") + 1].split(",") == [f"{_recipe(r).out}/refiner" for r in runs]


def test_the_window_s_dagger_round_is_the_state_labelled_round_driven_through_the_selected_refiner():
    state, window = _recipe("stage2_dagger_refined_state"), _recipe("stage2_dagger_window")
    assert _differences(to_dict(state), to_dict(window)) == [
        "data.driver_refiner", "data_dir", "model.state_window", "out"]
    assert window.data.driver_refiner == f"{_recipe('stage2_dart_s15_nogate_seed1').out}/refiner"
    assert window.model["state_window"] is True and window.data.labels == "state"
    assert window.data.recordings()[1].key() == _recipe("stage2_nogate").data.key()  # the expert's own episodes
    for seed in (1, 2, 3):
        other = _recipe(f"stage2_dagger_window_seed{seed}")
        assert _differences(to_dict(window), to_dict(other)) == ["out", "train.seed"] and other.train.seed == seed
        assert other.data_dir == window.data_dir  # the same recording
