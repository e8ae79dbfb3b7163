"""A mode per task, picked on evaluations of other episodes than the reported ones (`rynn-pick-heads`).

The continuous and the discrete head of one backbone solve different tasks (docs/RESULTS.md section 23), so no fixed
mode gets both heads' strengths. Given one rynn-eval results.json per mode, of the same checkpoint on the same
episodes (init states the reported evaluation does not use, such as training init states), this picks each task's
mode with the most successes (a tie goes to the mode listed first) and writes `{instruction: mode}` for the
policy's `task_modes`, every paraphrase of an instruction included. A candidate may also carry other policy options
(`rynn.policy.TASK_OPTIONS`, such as `temporal_ensemble` for the regression head alone: docs/RESULTS.md section
31); its tasks then get `{"mode": mode, option: value}`, which the policy applies to those episodes only:

    picked = pick_heads(["runs/x/eval/select_continuous", "runs/x/eval/select_discrete"])
    write_picked(picked, "runs/x/picked_heads.json")
    # rynn-eval --policy FOLDER --policy-option task_modes=runs/x/picked_heads.json ...
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rynn.eval.results_file import EvalResults, write_json
from rynn.policy import MODES, TASK_MODES_KEY, TASK_OPTIONS

RUN_OPTIONS = ("device", "threads")  # where a candidate ran, not how it acts: they are not carried into the pick


def _candidate(path: str | Path) -> tuple[str, str | dict[str, Any], EvalResults]:
    """(label, task_modes entry, results) of one results.json: the entry is the mode, or {"mode": mode, option:
    value} when the run set other policy options; a ValueError names the file when they cannot go per task."""
    results = EvalResults.load(path)
    options = {k: v for k, v in (results.config.get("policy_options") or {}).items() if k not in RUN_OPTIONS}
    mode = options.pop("mode", "continuous")
    if mode not in MODES:
        raise ValueError(f"{path}: mode {mode!r} is not one of {MODES}")
    extra = sorted(set(options) - set(TASK_OPTIONS))
    if extra:
        raise ValueError(f"{path}: its policy options {extra} cannot be set per task; a candidate may set "
                         f"{TASK_OPTIONS}")
    if results.config.get("perturb"):
        raise ValueError(f"{path}: a perturbed evaluation ({results.config['perturb']!r}); pick on clean episodes")
    if not options:
        return mode, mode, results
    label = mode + " " + ",".join(f"{k}={options[k]}" for k in sorted(options))
    return label, {"mode": mode, **options}, results


def _same(candidates: list[tuple[str, EvalResults]], paths: Sequence[str | Path], key: str) -> Any:
    values = [r.config.get(key) for _, r in candidates]
    if any(v != values[0] for v in values):
        listed = ", ".join(f"{p}: {v!r}" for p, v in zip(paths, values))
        raise ValueError(f"the candidates must share their {key}; got {listed}")
    return values[0]


def pick_heads(paths: Sequence[str | Path]) -> dict[str, Any]:
    """Each task's best mode over the results.json files in `paths` (folders or files), with the table it came from:
    {"task_modes": {instruction: mode}, "tasks": [{task, name, episodes, successes: {mode: n}, mode}], "picked_from"}.
    """
    if len(paths) < 2:
        raise ValueError(f"pick_heads needs at least two results (one per mode), got {len(paths)}")
    found = [_candidate(p) for p in paths]
    labels = [label for label, _, _ in found]  # a candidate's mode, with its other options where it set some
    entries = {label: entry for label, entry, _ in found}
    candidates = [(label, results) for label, _, results in found]
    if len(set(labels)) != len(labels):
        raise ValueError(f"each candidate must act another way (mode or options); got {labels} from "
                         f"{list(map(str, paths))}")
    for key in ("policy", "suite", "tasks", "episodes", "first_init_state", "seed"):
        _same(candidates, paths, key)
    from rynn.sim.spec import load_suite

    config = candidates[0][1].config
    suite = load_suite(config["suite"])
    tally: dict[int, dict[str, list[int]]] = {}
    for label, results in candidates:
        for e in results.episodes:
            tally.setdefault(e.task, {m: [0, 0] for m in labels})[label][0] += int(e.success)
            tally[e.task][label][1] += 1
    task_modes: dict[str, str | dict[str, Any]] = {}
    table = []
    for task in sorted(tally):
        spec = suite.task(task)
        counts = tally[task]
        if len({n for _, n in counts.values()}) != 1:
            raise ValueError(f"task {task}: the candidates ran different episode counts "
                             f"{ {m: n for m, (_, n) in counts.items()} }")
        best = max(labels, key=lambda m: (counts[m][0], -labels.index(m)))
        for instruction in (spec.instruction, *spec.paraphrases):
            task_modes[instruction] = entries[best]
        table.append({"task": task, "name": spec.name, "episodes": counts[best][1],
                      "successes": {m: counts[m][0] for m in labels}, "mode": best})  # the picked label
    first = int(config["first_init_state"])
    return {TASK_MODES_KEY: task_modes, "tasks": table,
            "picked_from": {"results": [str(p) for p in paths], "policy": config["policy"], "suite": suite.name,
                            "init_states": [first, first + int(config["episodes"]) - 1], "seed": config["seed"]}}


def write_picked(picked: dict[str, Any], path: str | Path) -> Path:
    """Write pick_heads' answer as a JSON file (the policy's `task_modes` reads it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_json(path.parent, path.name, picked)


def format_picked(picked: dict[str, Any]) -> str:
    """The per-task table as text: successes per candidate and the one picked."""
    labels = list(picked["tasks"][0]["successes"]) if picked["tasks"] else []
    width = {m: max(10, len(m)) for m in labels}
    lines = ["task  " + "  ".join(f"{m:>{width[m]}}" for m in labels) + "  picked"]
    for row in picked["tasks"]:
        counts = "  ".join(f"{row['successes'][m]:>{width[m] - 3}}/{row['episodes']:<2}" for m in labels)
        lines.append(f"{row['task']:>4}  {counts}  {row['mode']}")
    return "\n".join(lines)
