"""The learning-results tables (docs/RESULTS.md): suite success with Wilson intervals, held-out losses, and
world-model PSNR/SSIM against copy-last-frame and the VQ ceiling, gathered from the folders the stages wrote.

Layout it reads, under the results folder `out` (recipes/results.yaml writes exactly this):
- `out/<run>/tensorboard`: one training run per folder (held-out losses, last logged value of `eval/loss/*`);
- `out/eval/<name>/results.json`: one `rynn-eval` run per folder (baselines and checkpoints alike);
- `out/imagine/<run>/<episode>/metrics.json`: `rynn-imagine` runs, averaged per run over its episodes.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rynn.eval.imagine_metrics import METRICS, METRICS_JSON, ImagineMetrics
from rynn.eval.metrics import wilson_interval
from rynn.eval.results_file import RESULTS_JSON, EpisodeRecord, EvalResults
from rynn.pipeline.report import format_number, plot_losses, read_scalars

RESULTS_MD = "results.md"
HELD_OUT_TERMS = ("action_ce", "action_l1", "image_ce")
HORIZONS = (1, 5, 10)
IMAGINE_ROWS = ("imagined", "copy_last_frame", "copy_last_frame_vq", "vq_recon")
IMAGINE_LABELS = ("imagined", "copy-last", "copy-last (VQ)", "VQ ceiling")


def policy_name(policy: str) -> str:
    """A built-in policy's name, the run of a `<run>/checkpoints/<step>` folder, else the folder's own name."""
    parts = Path(policy).parts
    if "checkpoints" in parts[1:]:
        return parts[len(parts) - 1 - parts[::-1].index("checkpoints") - 1]
    return parts[-1] if parts else policy


def eval_rows(folder: Path) -> list[dict[str, Any]]:
    """Pooled success of one rynn-eval folder with a 95% Wilson interval: one row per suite it covers, and a
    pooled `all` row after them when it covers more than one (a `--suite all` evaluation)."""
    results = EvalResults.load(folder)  # errors name the file and what is missing
    cfg, episodes = results.config, results.episodes
    suites = list(dict.fromkeys(e.suite for e in episodes)) or [str(cfg["suite"])]
    groups = [(s, [e for e in episodes if e.suite == s]) for s in suites]
    if len(groups) > 1:
        groups.append(("all", episodes))
    return [_eval_row(folder.name, cfg, suite, eps) for suite, eps in groups]


def _eval_row(name: str, cfg: dict[str, Any], suite: str, episodes: list[EpisodeRecord]) -> dict[str, Any]:
    n, k = len(episodes), sum(e.success for e in episodes)
    low, high = wilson_interval(k, n)
    inits = sorted({e.init_state for e in episodes})
    options = cfg.get("policy_options", {})
    return {"name": name, "policy": policy_name(cfg["policy"]),
            "mode": options.get("mode", "-"), "suite": suite, "episodes": n, "successes": k,
            "rate": k / n if n else 0.0, "ci95": (low, high),
            "init_states": "-" if not inits else str(inits[0]) if len(inits) == 1 else f"{inits[0]}-{inits[-1]}"}


def held_out_row(run_dir: Path, scalars: dict[str, list[tuple[int, float]]]) -> dict[str, Any]:
    """The last held-out value of every loss term and the last training step of one run.

    A term that is exactly 0 had no tokens to score (e.g. action terms of a run without VLA samples): None."""
    if not scalars:
        raise FileNotFoundError(f"no TensorBoard scalars under {run_dir}")
    row: dict[str, Any] = {"name": run_dir.name}
    for term in HELD_OUT_TERMS:
        pts = scalars.get(f"eval/loss/{term}")
        row[term] = pts[-1][1] if pts and pts[-1][1] != 0.0 else None
    row["step"] = max(s for pts in scalars.values() for s, _ in pts)
    return row


def imagine_row(run: str, folders: Sequence[Path], horizons: Sequence[int] = HORIZONS) -> dict[str, Any]:
    """Mean over episodes (and views) of PSNR/SSIM per horizon for imagined frames, copy-last and VQ ceiling; an
    episode without that row, horizon or score (an undefined PSNR) is left out of that mean."""
    metrics = [ImagineMetrics.load(f) for f in folders]  # errors name the file and what is missing
    row: dict[str, Any] = {"name": run, "episodes": len(metrics)}
    for key in IMAGINE_ROWS:
        for q in METRICS:
            per_h = []
            for h in horizons:
                vals = [v for m in metrics if (v := m.value(key, q, h)) is not None]
                per_h.append(float(np.mean(vals)) if vals else None)
            row[f"{key}/{q}"] = per_h
    return row


def _pct(x: float) -> str:
    return f"{100 * x:.1f}"


def collect(out: Path, scalars: dict[str, dict] | None = None) -> dict[str, list[dict[str, Any]]]:
    """Every eval, training run and imagination set found under `out`; `scalars` (run -> TensorBoard series) is
    filled in when given, so callers that also plot need not parse the event files again."""
    scalars = {} if scalars is None else scalars
    evals = [r for d in sorted((out / "eval").glob("*")) if (d / RESULTS_JSON).is_file() for r in eval_rows(d)]
    runs = []
    for d in sorted(out.glob("*")):
        if (d / "tensorboard").is_dir():
            scalars[d.name] = read_scalars(d)
            runs.append(held_out_row(d, scalars[d.name]))
    imagine = []
    for d in sorted((out / "imagine").glob("*")):
        eps = sorted(e for e in d.glob("*") if (e / METRICS_JSON).is_file())
        if eps:
            imagine.append(imagine_row(d.name, eps))
    return {"evals": evals, "runs": runs, "imagine": imagine}


def markdown(tables: dict[str, list[dict[str, Any]]], horizons: Sequence[int] = HORIZONS) -> str:
    """The three tables as Markdown."""
    lines = ["## Success in the suite", "",
             "| eval | policy | head | suite | init states | success % | 95% CI | episodes |",
             "| --- | --- | --- | --- | --- | ---: | --- | ---: |"]
    for r in tables["evals"]:
        lo, hi = r["ci95"]
        lines.append(f"| {r['name']} | {r['policy']} | {r['mode']} | {r['suite']} | {r['init_states']} | "
                     f"{_pct(r['rate'])} | "
                     f"[{_pct(lo)}, {_pct(hi)}] | {r['episodes']} |")
    lines += ["", "## Held-out losses (last evaluation of each run)", "",
              "| run | steps | " + " | ".join(HELD_OUT_TERMS) + " |", "| --- | ---: |" + " ---: |" * len(HELD_OUT_TERMS)]
    for r in tables["runs"]:
        lines.append(f"| {r['name']} | {r['step']} | " + " | ".join(format_number(r[t]) for t in HELD_OUT_TERMS) + " |")
    header = [f"{label} PSNR" for label in IMAGINE_LABELS] + [f"{label} SSIM" for label in IMAGINE_LABELS]
    lines += ["", "## World-model imagination (mean over episodes and views)", "",
              "| run | horizon | " + " | ".join(header) + " | episodes |", "| --- | ---: |" + " ---: |" * 9]
    for r in tables["imagine"]:
        for i, h in enumerate(horizons):
            cells = [format_number(r[f"{k}/psnr"][i], 2) for k in IMAGINE_ROWS]
            cells += [format_number(r[f"{k}/ssim"][i]) for k in IMAGINE_ROWS]
            lines.append(f"| {r['name']} | {h} | " + " | ".join(cells) + f" | {r['episodes']} |")
    return "\n".join(lines) + "\n"


def write_results(out: str | Path, title: str = "rynn learning results") -> Path:
    """Gather the tables under `out` and write out/results.md, out/results.json and out/loss_<run>.png."""
    out = Path(out)
    scalars: dict[str, dict] = {}
    tables = collect(out, scalars)
    if not any(tables.values()):
        raise FileNotFoundError(f"nothing to tabulate under {out}: no eval/, run or imagine/ folders")
    for run in tables["runs"]:
        plot_losses(scalars[run["name"]], out / f"loss_{run['name']}.png")
    (out / "results.json").write_text(json.dumps(tables, indent=2))
    path = out / RESULTS_MD
    path.write_text(f"# {title}\n\n" + markdown(tables))
    return path
