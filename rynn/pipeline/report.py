"""The demo report: success tables, loss curves, the imagination strip and its PSNR table, and stage wall times."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from rynn.eval.imagine_metrics import METRICS, ImagineMetrics
from rynn.eval.results_file import EvalResults, ResultsFileError

REPORT_MD = "report.md"
LOSS_PNG = "loss_curves.png"


def read_scalars(run_dir: str | Path) -> dict[str, list[tuple[int, float]]]:
    """Every scalar series that training logged to TensorBoard under run_dir: {tag: [(step, value), ...]}."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    series: dict[str, dict[int, float]] = {}
    for events in sorted(Path(run_dir).rglob("events.out.tfevents*")):
        acc = EventAccumulator(str(events), size_guidance={"scalars": 0})
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            for e in acc.Scalars(tag):  # a resumed run appends to new files; later values win
                series.setdefault(tag, {})[e.step] = e.value
    return {tag: sorted(points.items()) for tag, points in series.items()}


def plot_losses(scalars: dict[str, list[tuple[int, float]]], path: Path) -> Path:
    """Training and held-out loss terms against step, one panel per term."""
    # A term that was never positive had nothing to score (e.g. action terms of a world-model-only run).
    terms = sorted({t.split("/", 1)[1] for t, pts in scalars.items() if t.startswith("loss/") and
                    any(v > 0 for _, v in pts)})
    if not terms:
        raise ValueError(f"no loss/* scalars found to plot; tags were {sorted(scalars)}")
    fig = Figure(figsize=(4 * len(terms), 3.2), dpi=100)
    for k, term in enumerate(terms):
        ax = fig.add_subplot(1, len(terms), k + 1)
        for tag, label in ((f"loss/{term}", "train"), (f"eval/loss/{term}", "held-out")):
            if tag in scalars:
                steps, values = zip(*scalars[tag], strict=True)
                ax.plot(steps, values, marker="." if label == "held-out" else None, label=label)
        ax.set_title(term)
        ax.set_xlabel("step")
        ax.set_yscale("log")
        ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    return path


def _first_last(scalars: dict[str, list[tuple[int, float]]], tag: str) -> str:
    pts = scalars.get(tag)
    return "-" if not pts else f"{pts[0][1]:.4f} (step {pts[0][0]}) -> {pts[-1][1]:.4f} (step {pts[-1][0]})"


def _eval_section(title: str, folder: Path) -> list[str]:
    try:
        summary = EvalResults.load(folder).summary
    except ResultsFileError as exc:
        raise FileNotFoundError(f"{title}: {exc} (the evaluation stage writes it)") from exc
    table = (folder / "results.md").read_text()
    return [f"### {title}: {100 * summary['success_rate']:.1f}% mean success", "", table, ""]


def _imagine_section(folder: Path, out: Path) -> list[str]:
    """The strip and a per-horizon PSNR/SSIM table (mean over views) from rynn-imagine's metrics.json."""
    m = ImagineMetrics.load(folder)  # errors name the file and what is missing
    lines = ["## World-model imagination", "", f"Task: {m.task} (views {', '.join(m.views)}, "
             f"{m.image_size} px, temperature {m.temperature}).", "",
             f"![imagination strip]({_rel(folder / 'strip.png', out)})", "",
             "| horizon | imagined PSNR | imagined SSIM | copy-last PSNR | copy-last SSIM | VQ ceiling PSNR | VQ ceiling SSIM |",
             "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for h in m.horizons:
        cells = [format_number(m.value(k, q, h), 3 if q == "ssim" else 2)
                 for k in ("imagined", "copy_last_frame", "vq_recon") for q in METRICS]
        lines.append(f"| {h} | " + " | ".join(cells) + " |")
    beat = m.horizons_beating("copy_last_frame")
    if beat is not None:
        lines += ["", f"Horizons where imagination beats copy-the-last-frame in PSNR: {beat} of {len(m.horizons)}."]
    return lines + [""]


def _refit_section(folder: Path) -> list[str]:
    """What rynn-refit-head did to the continuous head: its head_refit.json, before and after."""
    path = folder / "head_refit.json"
    try:
        r = json.loads(path.read_text())
        before, after = r["held_out_l1_before"], r["held_out_l1_after"]
        steps, batch = r["config"]["steps"], r["config"]["batch_size"]
        samples, held_out = r["train_samples"], r["held_out_samples"]
        extract, fit = r["extract_seconds"], r["fit_seconds"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise FileNotFoundError(f"{path}: {exc!r} (the refit stage writes it)") from exc
    return ["## Continuous head refit", "",
            f"The continuous head was refit on the frozen backbone (`rynn-refit-head`, {steps} steps "
            f"of {batch} on {samples} cached policy samples); the evaluation above uses the refit head.", "",
            "| held-out action L1 (all held-out policy samples) | before | after |", "| --- | ---: | ---: |",
            f"| {held_out} samples | {before:.4f} | {after:.4f} |", "",
            f"Extraction {extract:.0f} s, fit {fit:.0f} s.", ""]


def format_number(x: float | None, digits: int = 3) -> str:
    """A table cell: an absent value (a loss term with nothing to score, the PSNR of identical frames) is a dash."""
    return "-" if x is None else f"{x:.{digits}f}"


def _rel(path: Path, out: Path) -> str:
    try:
        return str(path.resolve().relative_to(out.resolve()))
    except ValueError:
        return str(path.resolve())


def write_report(out: str | Path, train_dir: str | Path, evals: dict[str, str | Path],
                 imagine_dir: str | Path | None, stages: dict[str, Any], title: str,
                 refit_dir: str | Path | None = None) -> Path:
    """Write out/report.md (and out/loss_curves.png) from the artefacts of the earlier stages."""
    out = Path(out)
    scalars = read_scalars(train_dir)
    plot_losses(scalars, out / LOSS_PNG)
    lines = [f"# {title}", "", "## Policy success in the suite", ""]
    for name, folder in evals.items():
        lines += _eval_section(name, Path(folder))
    lines += ["## Training", "", f"![loss curves]({LOSS_PNG})", "",
              "| loss term | train (first -> last) | held-out (first -> last) |", "| --- | --- | --- |"]
    for term in sorted({t.split("/", 1)[1] for t in scalars if t.startswith("loss/")}):
        lines.append(f"| {term} | {_first_last(scalars, f'loss/{term}')} | {_first_last(scalars, f'eval/loss/{term}')} |")
    lines.append("")
    if refit_dir:
        lines += _refit_section(Path(refit_dir))
    if imagine_dir:
        lines += _imagine_section(Path(imagine_dir), out)
    lines += ["## Stage wall times", "", "| stage | seconds |", "| --- | ---: |"]
    lines += [f"| {name} | {m.get('seconds', 0.0):.0f} |" for name, m in stages.items()]
    lines.append(f"| **total** | **{sum(m.get('seconds', 0.0) for m in stages.values()):.0f}** |")
    path = out / REPORT_MD
    path.write_text("\n".join(lines) + "\n")
    return path
