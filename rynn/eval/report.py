"""Summaries and reports of an evaluation run: per-task and per-suite success, latency, JSON, Markdown and a chart."""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from rynn.eval.episode import EpisodeResult
from rynn.eval.metrics import latency_summary, wilson_interval
from rynn.eval.results_file import RESULTS_JSON, EvalResults
from rynn.eval.robustness import ROBUSTNESS_PNG, plot_robustness, robustness_table

RESULTS_MD = "results.md"
SUCCESS_PNG = "success.png"
VIDEOS_DIR = "videos"


def _task_summary(results: Sequence[EpisodeResult], name: str) -> dict[str, Any]:
    """Success, Wilson interval, mean length and failure reasons of one task's episodes."""
    n = len(results)
    successes = sum(r.success for r in results)
    low, high = wilson_interval(successes, n)
    failures = Counter(r.failure.split(" (at ")[0] for r in results if r.failure)
    return {
        "name": name,
        "episodes": n,
        "successes": successes,
        "success_rate": successes / n if n else 0.0,
        "ci95": [low, high],
        "mean_steps": float(np.mean([r.steps for r in results])) if n else 0.0,
        "failures": dict(failures.most_common()),
        "goal_progress": goal_progress(results),
    }


def goal_progress(results: Sequence[EpisodeResult]) -> list[dict[str, Any]]:
    """Per goal predicate of a task's episodes: how many reached it at some step and how many held it at the end
    (how far a failed multi-step task got); [] when the env did not report its predicates."""
    recorded = [r for r in results if r.goal]
    if not recorded:
        return []
    names = recorded[0].goal
    if any(r.goal != names for r in recorded):
        raise ValueError(f"episodes of one task report different goals: {sorted({r.goal for r in recorded})}")
    return [{"predicate": name,
             "reached": sum(r.goal_first_step[i] is not None for r in recorded),
             "held_at_end": sum(bool(r.goal_final[i]) for r in recorded),
             "episodes": len(recorded)} for i, name in enumerate(names)]


def latency_report(results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """Policy latency per action and per chunk (p50/p95 ms) and actions per second of policy time."""
    actions = np.concatenate([np.zeros(0), *(r.action_latencies_s for r in results)])  # float64 (calls,)
    chunks = np.concatenate([np.zeros(0), *(r.chunk_latencies_s for r in results)])
    policy_time = float(actions.sum())
    wall = float(sum(r.wall_time_s for r in results))
    names = sorted({name for r in results for name in r.latency_parts_s})
    parts = {name: latency_summary(np.concatenate([np.zeros(0), *(r.latency_parts_s.get(name, np.zeros(0))
                                                                   for r in results)])) for name in names}
    return {
        "per_action": latency_summary(actions),
        "per_chunk": latency_summary(chunks),
        "per_chunk_parts": parts,
        "actions_per_s": len(actions) / policy_time if policy_time > 0 else None,
        "policy_time_s": policy_time,
        "wall_time_s": wall,
        "env_steps_per_s": sum(r.steps for r in results) / wall if wall > 0 else None,
    }


def summarize(results: Sequence[EpisodeResult], task_names: Mapping[tuple[str, int], str] | None = None) -> dict:
    """Per-task and per-suite success (suite mean = mean over its tasks), overall mean and latency."""
    task_names = task_names or {}
    by_task: dict[tuple[str, int], list[EpisodeResult]] = {}
    for r in results:
        by_task.setdefault((r.suite, r.task), []).append(r)
    suites: dict[str, dict[str, Any]] = {}
    for (suite, task), group in by_task.items():
        entry = suites.setdefault(suite, {"tasks": {}})
        entry["tasks"][str(task)] = _task_summary(group, task_names.get((suite, task), ""))
    for entry in suites.values():
        rates = [t["success_rate"] for t in entry["tasks"].values()]
        entry["success_rate"] = float(np.mean(rates))
        entry["episodes"] = sum(t["episodes"] for t in entry["tasks"].values())
    return {
        "success_rate": float(np.mean([s["success_rate"] for s in suites.values()])) if suites else 0.0,
        "episodes": len(results),
        "suites": suites,
        "latency": latency_report(results),
    }


def _ms(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def _latency_row(label: str, stats: Mapping[str, Any]) -> str:
    return f"| {label} | {_ms(stats['p50_ms'])} | {_ms(stats['p95_ms'])} | {stats['n']} |"


def markdown_table(summary: Mapping[str, Any]) -> str:
    """The per-task table, suite means, overall mean and latency lines as Markdown."""
    lines = [
        "| suite | task | name | success | 95% CI | mean steps | episodes |",
        "| --- | ---: | --- | ---: | --- | ---: | ---: |",
    ]
    for suite, entry in summary["suites"].items():
        for task, t in entry["tasks"].items():
            low, high = t["ci95"]
            lines.append(
                f"| {suite} | {task} | {t['name']} | {100 * t['success_rate']:.1f}% | "
                f"[{100 * low:.1f}, {100 * high:.1f}] | {t['mean_steps']:.1f} | {t['episodes']} |"
            )
        mean = f"**{100 * entry['success_rate']:.1f}%**"
        lines.append(f"| **{suite}** | | **suite mean** | {mean} | | | {entry['episodes']} |")
    if len(summary["suites"]) > 1:
        mean = f"**{100 * summary['success_rate']:.1f}%**"
        lines.append(f"| **all** | | **mean over suites** | {mean} | | | {summary['episodes']} |")
    lat = summary["latency"]
    aps = "-" if lat["actions_per_s"] is None else f"{lat['actions_per_s']:.1f}"
    lines += [
        "",
        "| policy latency | p50 ms | p95 ms | calls |",
        "| --- | ---: | ---: | ---: |",
        _latency_row("per action", lat["per_action"]),
        _latency_row("per chunk", lat["per_chunk"]),
        *(_latency_row(f"per chunk: {name}", stats) for name, stats in lat.get("per_chunk_parts", {}).items()),
        "",
        f"actions/s (policy time only): {aps}",
    ]
    failing = [(suite, task, t["failures"]) for suite, entry in summary["suites"].items()
               for task, t in entry["tasks"].items() if t["failures"]]
    if failing:
        lines += ["", "| suite | task | failures |", "| --- | ---: | --- |"]
        lines += [f"| {s} | {t} | " + "; ".join(f"{n}x {why}" for why, n in f.items()) + " |" for s, t, f in failing]
    progress = [(suite, task, p) for suite, entry in summary["suites"].items() for task, t in entry["tasks"].items()
                if len(t.get("goal_progress", [])) > 1 for p in t["goal_progress"]]
    if progress:  # multi-step goals only: for one predicate, reaching it is the success
        lines += ["", "| suite | task | goal predicate | reached | held at the end |",
                  "| --- | ---: | --- | ---: | ---: |"]
        lines += [f"| {s} | {t} | {p['predicate']} | {p['reached']}/{p['episodes']} | "
                  f"{p['held_at_end']}/{p['episodes']} |" for s, t, p in progress]
    if "robustness" in summary:
        lines += ["", robustness_table(summary["robustness"]).rstrip("\n")]
    return "\n".join(lines) + "\n"


def plot_success(summary: Mapping[str, Any], path: Path) -> Path:
    """Bar chart of success per task with Wilson 95% error bars, one colour per suite (matplotlib, no pyplot)."""
    labels, rates, lows, highs, colours = [], [], [], [], []
    for k, (suite, entry) in enumerate(summary["suites"].items()):
        for task, t in entry["tasks"].items():
            labels.append(f"{suite}/{task}")
            rates.append(t["success_rate"])
            lows.append(t["success_rate"] - t["ci95"][0])
            highs.append(t["ci95"][1] - t["success_rate"])
            colours.append(f"C{k}")
    fig = Figure(figsize=(max(4.0, 0.35 * len(labels) + 1.5), 3.5), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(labels))
    ax.bar(x, rates, color=colours, yerr=[lows, highs], capsize=2)
    ax.set_xticks(x, labels, rotation=90, fontsize=7)
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("success rate")
    ax.set_title(f"success per task (mean {100 * summary['success_rate']:.1f}%)")
    fig.savefig(path, dpi=100)
    return path


def write_reports(out: Path, results: Sequence[EpisodeResult], summary: Mapping[str, Any], config: Mapping,
                  perturbed: Mapping[str, Sequence[EpisodeResult]] | None = None) -> dict:
    """Write results.json (config, summary, one record per episode, and per perturbation factor), results.md and
    success.png into `out`, and robustness.png when the summary has robustness rows."""
    out.mkdir(parents=True, exist_ok=True)
    EvalResults(dict(config), dict(summary), [r.record() for r in results],
                {f: [r.record() for r in rs] for f, rs in (perturbed or {}).items()}).save(out)
    (out / RESULTS_MD).write_text(markdown_table(summary))
    plot_success(summary, out / SUCCESS_PNG)
    paths = {"json": out / RESULTS_JSON, "markdown": out / RESULTS_MD, "chart": out / SUCCESS_PNG}
    if "robustness" in summary:
        paths["robustness"] = plot_robustness(summary["robustness"], out / ROBUSTNESS_PNG)
    return paths
