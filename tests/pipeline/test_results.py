"""The learning-results tables: pooled success with Wilson intervals, held-out losses, imagination means."""

import json
from pathlib import Path

import pytest

from rynn.eval.imagine_metrics import ImagineMetrics, RowScores, Scores
from rynn.eval.metrics import wilson_interval
from rynn.eval.results_file import EpisodeRecord, EvalResults
from rynn.pipeline.results import collect, markdown, policy_name, write_results
from rynn.pipeline.stages import load_pipeline
from rynn.training.recipe import TrainConfig


def write_eval(folder, policy, mode, successes, init0=40, suites=("spatial",)):
    """successes[task][episode]; with several suites, task t belongs to suites[t % len(suites)]."""
    folder.mkdir(parents=True)
    episodes = [EpisodeRecord(suites[t % len(suites)], t, init0 + i, 0, bool(s), 10, None if s else "timeout", "",
                              0.0, 0.0) for t, row in enumerate(successes) for i, s in enumerate(row)]
    config = {"policy": policy, "suite": suites[0] if len(suites) == 1 else "all",
              "policy_options": {"mode": mode} if mode else {}}
    EvalResults(config, {}, episodes).save(folder)


def write_imagine(folder, imagined, copy_last, ceiling):
    folder.mkdir(parents=True)
    horizons = tuple(range(1, len(imagined) + 1))

    def block(v):
        scores = Scores(tuple(v), tuple(x / 100 for x in v))
        return RowScores({"agentview": scores}, scores)

    rows = {"imagined": block(imagined), "vq_recon": block(ceiling), "copy_last_frame": block(copy_last),
            "copy_last_frame_vq": block([c - 1 for c in copy_last])}
    ImagineMetrics(len(horizons), ("agentview",), 64, "t", 0.0, None, None, horizons, {}, rows).save(folder)


def write_run(folder, values, terms=("action_ce", "action_l1", "image_ce")):
    from torch.utils.tensorboard import SummaryWriter

    with SummaryWriter(str(folder / "tensorboard")) as w:
        for step, v in values:
            for term in ("action_ce", "action_l1", "image_ce"):
                w.add_scalar(f"eval/loss/{term}", v if term in terms else 0.0, step)
                w.add_scalar(f"loss/{term}", v if term in terms else 0.0, step)


def test_tables_pool_episodes_average_imagination_and_take_last_losses(tmp_path):
    write_eval(tmp_path / "eval" / "main_continuous_heldout", "runs/results/main/checkpoints/last", "continuous",
               [[1, 0, 1], [0, 0, 0]])
    write_eval(tmp_path / "eval" / "expert", "expert", None, [[1, 1, 1], [1, 1, 1]])
    write_imagine(tmp_path / "imagine" / "main" / "a", [30.0] * 10, [20.0] * 10, [35.0] * 10)
    write_imagine(tmp_path / "imagine" / "main" / "b", [20.0] * 9 + [10.0], [20.0] * 10, [35.0] * 10)
    write_run(tmp_path / "main", [(50, 3.0), (100, 2.0)])
    write_run(tmp_path / "wm_only", [(100, 1.5)], terms=("image_ce",))

    tables = collect(tmp_path)
    ev = {r["name"]: r for r in tables["evals"]}
    main = ev["main_continuous_heldout"]
    assert (main["policy"], main["mode"], main["successes"], main["episodes"]) == ("main", "continuous", 2, 6)
    assert main["ci95"] == pytest.approx(wilson_interval(2, 6)) and main["init_states"] == "40-42"
    assert ev["expert"]["rate"] == 1.0 and ev["expert"]["mode"] == "-"
    run, wm_only = tables["runs"]
    assert run["name"] == "main" and run["step"] == 100 and run["action_l1"] == pytest.approx(2.0)
    assert wm_only["action_ce"] is None and wm_only["image_ce"] == pytest.approx(1.5)  # no VLA samples: no term
    (im,) = tables["imagine"]
    assert im["episodes"] == 2
    assert im["imagined/psnr"] == pytest.approx([25.0, 25.0, 20.0])  # horizons 1, 5, 10
    assert im["copy_last_frame/ssim"] == pytest.approx([0.2, 0.2, 0.2])

    md = markdown(tables)
    assert "| main_continuous_heldout | main | continuous | spatial | 40-42 | 33.3 |" in md
    assert "| main | 10 | 20.00 | 20.00 | 19.00 | 35.00 |" in md
    path = write_results(tmp_path, "t")
    assert path.read_text().startswith("# t\n") and json.loads((tmp_path / "results.json").read_text())["runs"]
    assert (tmp_path / "loss_main.png").stat().st_size > 0


def test_an_evaluation_over_several_suites_gets_a_row_per_suite_and_a_pooled_row(tmp_path):
    write_eval(tmp_path / "eval" / "all4_discrete", "runs/suites/all4/checkpoints/last", "discrete",
               [[1, 1], [0, 0], [1, 0], [0, 1]], suites=("spatial", "long"))
    rows = collect(tmp_path)["evals"]
    assert [(r["suite"], r["successes"], r["episodes"]) for r in rows] == [("spatial", 3, 4), ("long", 1, 4),
                                                                           ("all", 4, 8)]
    assert rows[1]["ci95"] == pytest.approx(wilson_interval(1, 4))
    assert "| all4_discrete | all4 | discrete | long | 40-41 | 25.0 |" in markdown(collect(tmp_path))


@pytest.mark.parametrize("policy, name", [
    ("expert", "expert"), ("runs/results/abl_no_mask/checkpoints/last", "abl_no_mask"),
    ("/abs/run/checkpoints/step_000100", "run"), ("my_ckpt", "my_ckpt"), ("exports/ckpt", "ckpt"),
])
def test_policy_names_in_the_table(policy, name):
    assert policy_name(policy) == name


def test_nothing_to_tabulate_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing to tabulate"):
        write_results(tmp_path)


def test_results_recipe_pairs_differ_in_one_switch():
    """Every ablation run is the ablation baseline plus exactly one switch (two for wrist view + state)."""
    p = load_pipeline("recipes/results.yaml")
    runs = {s.name.removeprefix("train_"): [p.fill(a) for a in s.run] for s in p.stages if s.name.startswith("train_")}
    base = runs["abl_base"]

    def extra(name):
        return [a for a in runs[name] if a not in base and not a.startswith("name=")]

    assert extra("abl_no_mask") == ["model.action_attention=false"]
    assert extra("abl_no_wm") == ["data.wm_ratio=0.0"]
    assert extra("abl_wm_only") == ["data.wm_ratio=1.0"]
    assert extra("abl_no_wrist_state") == ["model.views=[agentview]", "data.use_state=false"]
    main = runs["main"]
    assert [a for a in runs["main_no_wm"] if a not in main and not a.startswith("name=")] == ["data.wm_ratio=0.0"]
    assert len(runs["main_no_wm"]) == len(main) + 1
    assert p.stages[-1].builtin == "results"


def test_rynn_pipeline_runs_the_results_stage(tmp_path, capsys):
    import yaml

    from rynn.cli.pipeline import main

    write_eval(tmp_path / "eval" / "expert", "expert", None, [[1, 1]])
    recipe = tmp_path / "pipe.yaml"
    recipe.write_text(yaml.safe_dump({"out": str(tmp_path), "title": "t", "stages": [
        {"name": "results", "builtin": "results", "args": {"out": "{out}"}, "outputs": ["{out}/results.md"]}]}))
    assert main([str(recipe)]) == 0
    assert "| expert | expert | - | spatial | 40-41 | 100.0 |" in (tmp_path / "results.md").read_text()
    assert "results.md" in capsys.readouterr().out


def test_ladder_rungs_differ_in_their_lever():
    """Each rung of recipes/ladder.yaml is the one before it plus its lever (docs/RESULTS.md)."""
    p = load_pipeline("recipes/ladder.yaml")
    runs = {s.name.removeprefix("train_"): [p.fill(a) for a in s.run] for s in p.stages if s.name.startswith("train_")}
    changed = sorted(set(runs["v1_img"]) ^ set(runs["v1"]))
    assert changed == ["model.image_embed.codebook=false", "model.image_embed.codebook=true",
                       "model.image_embed.pos2d=false", "model.image_embed.pos2d=true", "name=v1", "name=v1_img"]
    assert sorted(set(runs["dart"]) ^ set(runs["h1_wm"])) == [  # the DART demos, and nothing else
        "data.datasets=[runs/ladder/data/spatial,runs/ladder/data/spatial_dart]",
        "data.datasets=[runs/ladder/data/spatial]", "name=dart", "name=h1_wm"]
    assert sorted(set(runs["dart_fg"]) ^ set(runs["dart"])) == [  # the foreground-weighted VQ's codes
        "data.cache_dir=runs/ladder/cache", "data.cache_dir=runs/ladder/cache_fg",
        "data.tokenizers=runs/ladder/tokenizers", "data.tokenizers=runs/ladder/tokenizers_fg", "name=dart", "name=dart_fg"]
    assert sorted(set(runs["dart_xyz"]) ^ set(runs["h1_wm"])) == [  # the translation-only DART demos
        "data.datasets=[runs/ladder/data/spatial,runs/ladder/data/spatial_dart_xyz]",
        "data.datasets=[runs/ladder/data/spatial]", "name=dart_xyz", "name=h1_wm"]
    assert sorted(set(runs["small"]) ^ set(runs["h1_wm"])) == [  # half the width, for the same wall time
        "model.backbone.hidden_size=128", "model.backbone.intermediate_size=344", "name=h1_wm", "name=small",
        "train.eval_every=100", "train.eval_every=200", "train.steps=1100", "train.steps=2000"]
    assert sorted(set(runs["diag_objects"]) ^ set(runs["h1_wm"])) == [  # the objects' positions in the state
        "data.cache_dir=runs/ladder/cache", "data.cache_dir=runs/ladder/cache_objects",
        "data.datasets=[runs/ladder/data/spatial]", "data.datasets=[runs/ladder/data/spatial_objects]",
        "data.tokenizers=runs/ladder/tokenizers", "data.tokenizers=runs/ladder/tokenizers_objects",
        "name=diag_objects", "name=h1_wm"]
    assert sorted(set(runs["small_grouped"]) ^ set(runs["small"])) == [  # batches of one sample kind
        "data.group_by_kind=true", "name=small", "name=small_grouped", "train.steps=2000", "train.steps=2350"]
    assert sorted(set(runs["small_value"]) ^ set(runs["small_grouped"])) == [  # bin tokens that embed their value
        "model.value_embed.enabled=true", "name=small_grouped", "name=small_value"]
    assert sorted(set(runs["small_long"]) ^ set(runs["small_grouped"])) == [  # epochs: the same run, longer
        "name=small_grouped", "name=small_long", "train.eval_every=200", "train.eval_every=250",
        "train.save_every=200", "train.save_every=250", "train.steps=2350", "train.steps=4500"]
    assert sorted(set(runs["small_dart_xyz"]) ^ set(runs["small_long"])) == [  # the DART-xyz demos at that budget
        "data.datasets=[runs/ladder/data/spatial,runs/ladder/data/spatial_dart_xyz]",
        "data.datasets=[runs/ladder/data/spatial]", "name=small_dart_xyz", "name=small_long"]
    refit = next(s for s in p.stages if s.name == "refit_small_dart_xyz")  # the head lever: the same backbone
    assert [p.fill(a) for a in refit.run] == ["rynn-refit-head", "runs/ladder/small_dart_xyz/checkpoints/last",
                                              "--out", "runs/ladder/small_dart_xyz_refit", "--steps", "2000"]
    assert sorted(set(runs["small_dart_xyz_headlr"]) ^ set(runs["small_dart_xyz"])) == [  # the head's own rate
        "name=small_dart_xyz", "name=small_dart_xyz_headlr", "train.head_lr_scale=3.0"]
    assert sorted(set(runs["small_dart_xyz_short"]) ^ set(runs["small_dart_xyz"])) == [  # fewer steps, the same rate
        "name=small_dart_xyz", "name=small_dart_xyz_short", "train.head_lr_scale=1.0", "train.steps=3000",
        "train.steps=4500"]
    assert sorted(set(runs["small_dart_xyz_short_wm0"]) ^ set(runs["small_dart_xyz_short"])) == [  # the policy alone
        "data.wm_ratio=0.0", "data.wm_ratio=0.2", "name=small_dart_xyz_short", "name=small_dart_xyz_short_wm0"]
    full = next(s for s in p.stages if s.name == "refit_small_dart_xyz_short_full")  # section 12's refit steps
    assert [p.fill(a) for a in full.run] == ["rynn-refit-head", "runs/ladder/small_dart_xyz_short/checkpoints/last",
                                             "--out", "runs/ladder/small_dart_xyz_short_refit_full", "--steps", "2000"]
    assert sorted(set(runs["small_dart_xyz_short_shift"]) ^ set(runs["small_dart_xyz_short"])) == [  # augmentation
        "data.cache_dir=runs/ladder/cache", "data.cache_dir=runs/ladder/cache_shift", "data.shifts=2",
        "name=small_dart_xyz_short", "name=small_dart_xyz_short_shift"]
    shift = next(s for s in p.stages if s.name == "refit_small_dart_xyz_short_shift")  # short_full's refit steps
    assert [p.fill(a) for a in shift.run] == [
        "rynn-refit-head", "runs/ladder/small_dart_xyz_short_shift/checkpoints/last",
        "--out", "runs/ladder/small_dart_xyz_short_shift_refit", "--steps", "2000"]
    dagger = next(s for s in p.stages if s.name == "refit_small_dart_xyz_short_dagger")  # short_full's + DAgger data
    assert [p.fill(a) for a in dagger.run] == [p.fill(a) for a in full.run][:3] + [
        "runs/ladder/small_dart_xyz_short_dagger", "--steps", "2000", "--extra-datasets", "runs/ladder/data/spatial_dagger"]
    record = [p.fill(a) for a in next(s for s in p.stages if s.name == "record_dagger").run]
    assert record[record.index("--driver") + 1] == p.fill(full.run[full.run.index("--out") + 1])  # its policy drives
    assert record[record.index("--out") + 1] == "runs/ladder/data/spatial_dagger"
    corrective = [p.fill(a) for a in next(s for s in p.stages if s.name == "record_dagger_corrective").run]
    assert sorted(set(corrective) ^ set(record)) == [  # the labels only
        "--driver-labels", "corrective", "runs/ladder/data/spatial_dagger", "runs/ladder/data/spatial_dagger_corrective"]
    refit = [p.fill(a) for a in next(s for s in p.stages if s.name == "refit_small_dart_xyz_short_dagger_corrective").run]
    assert sorted(set(refit) ^ {p.fill(a) for a in dagger.run}) == [
        "runs/ladder/data/spatial_dagger", "runs/ladder/data/spatial_dagger_corrective",
        "runs/ladder/small_dart_xyz_short_dagger", "runs/ladder/small_dart_xyz_short_dagger_corrective"]
    state = [p.fill(a) for a in next(s for s in p.stages if s.name == "record_dagger_state").run]
    assert sorted(set(state) ^ set(corrective)) == [  # the labels only, against the corrective ones
        "corrective", "runs/ladder/data/spatial_dagger_corrective", "runs/ladder/data/spatial_dagger_state", "state"]
    stage = {s.name: s for s in p.stages}
    refit_state = [p.fill(a) for a in stage["refit_small_dart_xyz_short_dagger_state"].run]
    assert sorted(set(refit_state) ^ set(refit)) == [
        "runs/ladder/data/spatial_dagger_corrective", "runs/ladder/data/spatial_dagger_state",
        "runs/ladder/small_dart_xyz_short_dagger_corrective", "runs/ladder/small_dart_xyz_short_dagger_state"]
    first40 = [p.fill(a) for a in stage["refit_small_dart_xyz_short_dagger_state_first40"].run]
    assert sorted(set(first40) ^ set(refit_state)) == [
        "--extra-first-frames", "40", "runs/ladder/small_dart_xyz_short_dagger_state",
        "runs/ladder/small_dart_xyz_short_dagger_state_first40"]
    assert sorted(set(runs["small_dart_xyz_budget"]) ^ set(runs["small_dart_xyz_short"])) == [  # twice the steps
        "name=small_dart_xyz_budget", "name=small_dart_xyz_short", "train.steps=3000", "train.steps=6000"]
    budget = [p.fill(a) for a in stage["refit_small_dart_xyz_budget"].run]  # short_full's refit of that backbone
    assert sorted(set(budget) ^ {p.fill(a) for a in full.run}) == [
        "runs/ladder/small_dart_xyz_budget/checkpoints/last", "runs/ladder/small_dart_xyz_budget_refit",
        "runs/ladder/small_dart_xyz_short/checkpoints/last", "runs/ladder/small_dart_xyz_short_refit_full"]
    binz = [p.fill(a) for a in stage["refit_small_dart_xyz_budget_binz"].run]  # section 19's refit, z binned
    assert sorted(set(binz) ^ set(budget)) == [
        "--binned-dims", "2", "runs/ladder/small_dart_xyz_budget_binz", "runs/ladder/small_dart_xyz_budget_refit"]
    assert sorted(set(runs["small_dart_xyz_budget_long"]) ^ set(runs["small_dart_xyz_budget"])) == [  # more steps
        "name=small_dart_xyz_budget", "name=small_dart_xyz_budget_long", "train.steps=6000", "train.steps=8000"]
    long_refit = [p.fill(a) for a in stage["refit_small_dart_xyz_budget_long"].run]  # the plain refit: the control
    assert sorted(set(long_refit) ^ set(budget)) == [
        "runs/ladder/small_dart_xyz_budget/checkpoints/last", "runs/ladder/small_dart_xyz_budget_long/checkpoints/last",
        "runs/ladder/small_dart_xyz_budget_long_refit", "runs/ladder/small_dart_xyz_budget_refit"]
    assert sorted(set(runs["small_dart_xyz_budget_16k"]) ^ set(runs["small_dart_xyz_budget_long"])) == [  # and more
        "name=small_dart_xyz_budget_16k", "name=small_dart_xyz_budget_long", "train.steps=16000", "train.steps=8000"]
    refit_16k = [p.fill(a) for a in stage["refit_small_dart_xyz_budget_16k"].run]  # the same plain refit of it
    assert sorted(set(refit_16k) ^ set(long_refit)) == [
        "runs/ladder/small_dart_xyz_budget_16k/checkpoints/last", "runs/ladder/small_dart_xyz_budget_16k_refit",
        "runs/ladder/small_dart_xyz_budget_long/checkpoints/last", "runs/ladder/small_dart_xyz_budget_long_refit"]
    long_binz = [p.fill(a) for a in stage["refit_small_dart_xyz_budget_long_binz"].run]  # the same refit of it
    assert sorted(set(long_binz) ^ set(binz)) == [
        "runs/ladder/small_dart_xyz_budget/checkpoints/last", "runs/ladder/small_dart_xyz_budget_binz",
        "runs/ladder/small_dart_xyz_budget_long/checkpoints/last", "runs/ladder/small_dart_xyz_budget_long_binz"]
    hybrid = [p.fill(a) for a in stage["eval_small_dart_xyz_budget_refit_hybrid"].run]  # the refit head, z from bins
    plain = [p.fill(a) for a in stage["eval_small_dart_xyz_budget_refit_continuous"].run]
    assert sorted(set(hybrid) ^ set(plain)) == [
        "--policy-option", "continuous", "discrete_dims=[2,6]", "hybrid",
        "runs/ladder/eval/small_dart_xyz_budget_refit_continuous",
        "runs/ladder/eval/small_dart_xyz_budget_refit_hybrid"]
    yaw = [p.fill(a) for a in stage["eval_small_dart_xyz_budget_16k_refit_hybrid_yaw"].run]  # section 23: the 16k
    assert sorted(set(yaw) ^ set(hybrid)) == [  # refit head, the yaw alone from its discrete head
        "discrete_dims=[2,6]", "discrete_dims=[5]", "runs/ladder/eval/small_dart_xyz_budget_16k_refit_hybrid_yaw",
        "runs/ladder/eval/small_dart_xyz_budget_refit_hybrid", "runs/ladder/small_dart_xyz_budget_16k_refit",
        "runs/ladder/small_dart_xyz_budget_refit"]
    assert p.stages[-1].builtin == "results"


def test_the_head_per_task_is_picked_apart_from_the_held_out_episodes():
    """Section 25: both heads of the 16k refit run on init states the held-out evaluation does not use, the pick
    reads those two runs, and the held-out evaluation acts with the file the pick writes."""
    p = load_pipeline("recipes/ladder.yaml")
    argv = {s.name: [p.fill(a) for a in s.run] for s in p.stages if s.run}

    def arg(stage, flag):
        return argv[stage][argv[stage].index(flag) + 1]

    select = [f"select_small_dart_xyz_budget_16k_refit_{m}" for m in ("continuous", "discrete")]
    picked = "eval_small_dart_xyz_budget_16k_refit_picked"
    for stage, mode in zip(select, ("continuous", "discrete")):
        assert arg(stage, "--mode") == mode and arg(stage, "--policy") == arg(picked, "--policy")
        first, n = int(arg(stage, "--first-init-state")), int(arg(stage, "--episodes"))
        held = int(arg(picked, "--first-init-state"))
        assert first + n <= held, stage  # no selection episode is a held-out one
        assert not arg(stage, "--out").startswith("runs/ladder/eval/")  # kept out of the held-out results table
    pick = argv["pick_heads_small_dart_xyz_budget_16k_refit"]
    assert pick[0] == "rynn-pick-heads" and pick[1:3] == [arg(s, "--out") for s in select]
    assert arg(picked, "--policy-option") == f"task_modes={arg('pick_heads_small_dart_xyz_budget_16k_refit', '--out')}"
    assert arg(picked, "--policy") == "runs/ladder/small_dart_xyz_budget_16k_refit"
    assert p.stages[-1].builtin == "results"


def test_the_bf16_rung_is_the_16k_run_with_bf16_autocast_and_more_steps():
    """Section 28: the faster step. The run is small_dart_xyz_budget_16k under train.mixed_precision=bf16 with the
    steps the speed-up buys, its refit the same refit under --bf16, and its head per task is picked as section 25's
    cheaper pick, on init states apart from the held-out ones."""
    p = load_pipeline("recipes/ladder.yaml", ["out=runs/ladder_goal", "vars.suite=goal"])
    argv = {s.name: [p.fill(a) for a in s.run] for s in p.stages if s.run}
    assert sorted(set(argv["train_small_dart_xyz_bf16"]) ^ set(argv["train_small_dart_xyz_budget_16k"])) == [
        "name=small_dart_xyz_bf16", "name=small_dart_xyz_budget_16k",
        "train.head_lr_scale=1.0",  # the 16k run's foreach spells out the default (recipe.py), the bf16 run omits it
        "train.mixed_precision=bf16", "train.steps=16000", "train.steps=20000"]
    assert TrainConfig().head_lr_scale == 1.0
    assert sorted(set(argv["refit_small_dart_xyz_bf16"]) ^ set(argv["refit_small_dart_xyz_budget_16k"])) == [
        "--bf16", "runs/ladder_goal/small_dart_xyz_bf16/checkpoints/last", "runs/ladder_goal/small_dart_xyz_bf16_refit",
        "runs/ladder_goal/small_dart_xyz_budget_16k/checkpoints/last",
        "runs/ladder_goal/small_dart_xyz_budget_16k_refit"]
    for new, old in [("select5_small_dart_xyz_bf16_refit_continuous", "select5_small_dart_xyz_budget_16k_refit_continuous"),
                     ("select5_small_dart_xyz_bf16_refit_discrete", "select5_small_dart_xyz_budget_16k_refit_discrete"),
                     ("pick_heads5_small_dart_xyz_bf16_refit", "pick_heads5_small_dart_xyz_budget_16k_refit"),
                     ("eval_small_dart_xyz_bf16_refit_picked5", "eval_small_dart_xyz_budget_16k_refit_picked5")]:
        assert [a.replace("budget_16k", "bf16") for a in argv[old]] == argv[new], new  # the same, of the new run
    held = argv["eval_small_dart_xyz_bf16_refit_picked5"]
    select = argv["select5_small_dart_xyz_bf16_refit_continuous"]
    first, n = int(select[select.index("--first-init-state") + 1]), int(select[select.index("--episodes") + 1])
    assert first + n <= int(held[held.index("--first-init-state") + 1])
    plain = argv["eval_small_dart_xyz_budget_16k_refit_continuous"]
    assert [a.replace("budget_16k", "bf16") for a in plain] == argv["eval_small_dart_xyz_bf16_refit_continuous"]
    discrete = argv["eval_small_dart_xyz_budget_16k_discrete"]
    assert [a.replace("budget_16k", "bf16") for a in discrete] == argv["eval_small_dart_xyz_bf16_discrete"]


def test_the_binned_yaw_rungs_change_only_the_heads_yaw():
    """Section 29: the refit is section 23's refit of the same backbone with --binned-dims 5; the training is section
    28's bf16 run at section 23's steps with model.head.binned_dims=[5]; both are evaluated, and picked between,
    as their originals are."""
    p = load_pipeline("recipes/ladder.yaml", ["out=runs/ladder_goal", "vars.suite=goal"])
    argv = {s.name: [p.fill(a) for a in s.run] for s in p.stages if s.run}
    assert sorted(set(argv["refit_small_dart_xyz_budget_16k_binyaw"]) ^ set(argv["refit_small_dart_xyz_budget_16k"])) == [
        "--binned-dims", "5", "runs/ladder_goal/small_dart_xyz_budget_16k_binyaw",
        "runs/ladder_goal/small_dart_xyz_budget_16k_refit"]
    assert sorted(set(argv["train_small_dart_xyz_bf16_binyaw"]) ^ set(argv["train_small_dart_xyz_bf16"])) == [
        "model.head.binned_dims=[5]", "name=small_dart_xyz_bf16", "name=small_dart_xyz_bf16_binyaw",
        "train.steps=16000", "train.steps=20000"]
    for new, old in [("eval_small_dart_xyz_budget_16k_binyaw_continuous", "eval_small_dart_xyz_budget_16k_refit_continuous"),
                     ("select5_small_dart_xyz_budget_16k_binyaw_continuous",
                      "select5_small_dart_xyz_budget_16k_refit_continuous"),
                     ("eval_small_dart_xyz_budget_16k_binyaw_picked5", "eval_small_dart_xyz_budget_16k_refit_picked5")]:
        assert [a.replace("_refit", "_binyaw") for a in argv[old]] == argv[new], new
    pick = argv["pick_heads5_small_dart_xyz_budget_16k_binyaw"]  # the backbone's discrete head: its selection exists
    assert pick[2] == argv["select5_small_dart_xyz_budget_16k_refit_discrete"][-1]
    run = "small_dart_xyz_bf16_binyaw/checkpoints/last"
    for mode in ("continuous", "discrete"):
        old = argv[f"eval_small_dart_xyz_budget_16k_{mode}"]
        assert [a.replace("small_dart_xyz_budget_16k/checkpoints/last", run).replace("budget_16k", "bf16_binyaw")
                for a in old] == argv[f"eval_small_dart_xyz_bf16_binyaw_{mode}"], mode
        swap = {"runs/ladder_goal/small_dart_xyz_bf16_refit": f"runs/ladder_goal/{run}",  # its joint heads
                f"runs/ladder_goal/select5/small_dart_xyz_bf16_refit_{mode}":
                    f"runs/ladder_goal/select5/small_dart_xyz_bf16_binyaw_{mode}"}
        old = argv[f"select5_small_dart_xyz_bf16_refit_{mode}"]
        assert [swap.get(a, a) for a in old] == argv[f"select5_small_dart_xyz_bf16_binyaw_{mode}"], mode
    assert [a.replace("bf16_refit", "bf16_binyaw") for a in argv["pick_heads5_small_dart_xyz_bf16_refit"]] == argv[
        "pick_heads5_small_dart_xyz_bf16_binyaw"]
    picked = [f"runs/ladder_goal/{run}" if a == "runs/ladder_goal/small_dart_xyz_bf16_refit" else
              a.replace("bf16_refit", "bf16_binyaw") for a in argv["eval_small_dart_xyz_bf16_refit_picked5"]]
    assert picked == argv["eval_small_dart_xyz_bf16_binyaw_picked5"]
    for run, mode in [("small_dart_xyz_budget_16k", "discrete"), ("small_dart_xyz_bf16_binyaw", "continuous"),
                      ("small_dart_xyz_bf16_binyaw", "discrete")]:
        plain = argv[f"eval_{run}_{mode}"]
        cut = plain.index("--suite")
        exact = [*plain[:cut], "--policy-option", "exact_zero=true", *plain[cut:]]
        assert [a.replace(f"eval/{run}_{mode}", f"eval/{run}_{mode}_exact0") for a in exact] == argv[
            f"eval_{run}_{mode}_exact0"], (run, mode)


def test_the_execution_rungs_change_only_how_a_chunk_is_executed():
    """Section 30: section 23's heads on the same held-out episodes, re-planning every step, temporally ensembled
    or sampling their bins; nothing else differs from their open-loop evaluations."""
    p = load_pipeline("recipes/ladder.yaml", ["out=runs/ladder_goal", "vars.suite=goal"])
    argv = {s.name: [p.fill(a) for a in s.run] for s in p.stages if s.run}
    names = [s.name for s in p.stages]
    rungs = [(mode, lever, option) for mode in ("continuous", "discrete")
             for lever, option in [("te", "temporal_ensemble=0.01"), ("replan1", "n_action_steps=1")]]
    for mode, lever, option in [*rungs, ("discrete", "sample", "temperature=1.0")]:
        plain = argv[f"eval_small_dart_xyz_budget_16k_{mode}"]
        cut = plain.index("--suite")
        name = f"eval_small_dart_xyz_budget_16k_{mode}_{lever}"
        changed = [*plain[:cut], "--policy-option", option, *plain[cut:]]
        assert [a.replace(f"16k_{mode}", f"16k_{mode}_{lever}") for a in changed] == argv[name], name
        # appended after section 29's last stage, so no finished stage goes stale
        assert names.index(name) > names.index("eval_small_dart_xyz_bf16_binyaw_discrete_exact0"), name


def test_the_refit_heads_ensembled_runs_differ_from_its_plain_ones_by_the_option_alone():
    """Section 31: section 23's refit head temporally ensembled, on the held-out episodes and on the cheaper pick's
    selection episodes; each is its open-loop stage with the one policy option added."""
    p = load_pipeline("recipes/ladder.yaml", ["out=runs/ladder_goal", "vars.suite=goal"])
    argv = {s.name: [p.fill(a) for a in s.run] for s in p.stages if s.run}
    names = [s.name for s in p.stages]
    for stage in ("eval", "select5"):
        plain = argv[f"{stage}_small_dart_xyz_budget_16k_refit_continuous"]
        cut = plain.index("--suite")
        changed = [*plain[:cut], "--policy-option", "temporal_ensemble=0.01", *plain[cut:]]
        name = f"{stage}_small_dart_xyz_budget_16k_refit_continuous_te"
        assert [a.replace("refit_continuous", "refit_continuous_te") for a in changed] == argv[name], name
        assert names.index(name) > names.index("eval_small_dart_xyz_budget_16k_discrete_sample"), name
    plain = argv["eval_small_dart_xyz_budget_16k_refit_continuous"]
    cut = plain.index("--suite")
    for n in (3, 2):  # the refit head executing n of each chunk's actions before re-planning
        changed = [*plain[:cut], "--policy-option", f"n_action_steps={n}", *plain[cut:]]
        name = f"eval_small_dart_xyz_budget_16k_refit_continuous_replan{n}"
        assert [a.replace("refit_continuous", f"refit_continuous_replan{n}") for a in changed] == argv[name], name
    three = argv["pick_heads5_small_dart_xyz_budget_16k_refit_te"]
    assert three[1:4] == [*argv["pick_heads5_small_dart_xyz_budget_16k_refit"][1:3],
                          argv["select5_small_dart_xyz_budget_16k_refit_continuous_te"][-1]]
    picked = three[-1]
    held_out = argv["eval_small_dart_xyz_budget_16k_refit_picked5_te"]
    assert held_out[held_out.index("--policy-option") + 1] == f"task_modes={picked}"
    assert [a for a in held_out if "task_modes" not in a] == [
        a.replace("picked5", "picked5_te") for a in argv["eval_small_dart_xyz_budget_16k_refit_picked5"]
        if "task_modes" not in a]


def test_the_ladder_runs_another_suite_in_a_folder_of_its_own():
    """Section 22: with `out=runs/ladder_object vars.suite=object` the 16k rung trains on the object suite's own
    demos, tokenizers and code caches, each written by a stage of the same recipe, and is evaluated on that suite."""
    p = load_pipeline("recipes/ladder.yaml", ["out=runs/ladder_object", "vars.suite=object"])
    argv = {s.name: [p.fill(a) for a in s.run] for s in p.stages if s.run}
    written = {a[a.index("--out") + 1] for a in argv.values() if "--out" in a}

    def value(stage, key):
        return next(a.split("=", 1)[1] for a in argv[stage] if a.startswith(key + "="))

    datasets = value("train_small_dart_xyz_budget_16k", "data.datasets").strip("[]").split(",")
    assert datasets == ["runs/ladder_object/data/object", "runs/ladder_object/data/object_dart_xyz"]
    cache = value("train_small_dart_xyz_budget_16k", "data.cache_dir")
    for d in datasets:  # recorded, and its codes cached where the training looks (cache_dir/<dataset folder name>)
        assert d in written and f"{cache}/{Path(d).name}" in written, d
    assert value("train_small_dart_xyz_budget_16k", "data.tokenizers") in written
    for stage in ("eval_small_dart_xyz_budget_16k_continuous", "eval_small_dart_xyz_budget_16k_refit_continuous",
                  "eval_expert"):
        assert argv[stage][argv[stage].index("--suite") + 1] == "object", stage
        assert argv[stage][argv[stage].index("--out") + 1].startswith("runs/ladder_object/eval/"), stage


@pytest.mark.parametrize("recipe", ["recipes/results.yaml", "recipes/results-suites.yaml", "recipes/ladder.yaml"])
def test_every_evaluation_uses_a_trained_run_and_writes_under_its_own_name(recipe):
    p = load_pipeline(recipe)
    trained = {a.removeprefix("name=") for s in p.stages if s.run[:2] == ["accelerate", "launch"]
               for a in s.run if a.startswith("name=")}
    # a head refit's output folder is a model too (rynn-refit-head CHECKPOINT --out FOLDER)
    trained |= {Path(p.fill(s.run[s.run.index("--out") + 1])).name for s in p.stages if s.run[:1] == ["rynn-refit-head"]}
    evals = [s for s in p.stages if s.name.startswith(("eval_", "imagine_"))]
    assert evals and len({p.fill(s.outputs[0]) for s in evals}) == len(evals)
    for s in evals:
        argv = [p.fill(a) for a in s.run]
        policy = argv[argv.index("--policy" if "--policy" in argv else "--checkpoint") + 1]
        assert policy in ("expert", "random") or policy_name(policy) in trained, (s.name, policy)
        if s.name.startswith("eval_"):
            assert argv[argv.index("--out") + 1].endswith(s.name.removeprefix("eval_")), s.name
