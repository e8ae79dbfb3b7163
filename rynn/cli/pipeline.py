"""`rynn-pipeline RECIPE [--only STAGE[,STAGE...]] [--redo STAGE[,STAGE...]] [key=value | vars.key=value ...]`:
run a pipeline recipe stage by stage.

`make demo` runs `rynn-pipeline recipes/demo.yaml`; recipes/results.yaml makes the tables of docs/RESULTS.md.
Finished stages are skipped on a re-run (their fingerprints match); an interrupted stage resumes. `--only` runs
just the named stages (their fingerprints are those of a full run), so independent stages can run in parallel
processes and a later full run skips what they finished. `--redo` runs the named stages again even when finished
(to re-measure with newer code); with no `--only`, the other stages run or skip as usual.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from rynn.cli._startup import run_cli, start
from rynn.config import ConfigError


def _report(pipeline, args: dict, stages: dict) -> None:
    from rynn.pipeline.report import write_report

    evals = {k.removeprefix("eval_"): v for k, v in args.items() if k.startswith("eval_")}
    write_report(args.get("out", pipeline.out), args["train_dir"], evals, args.get("imagine_dir"), stages,
                 pipeline.fill(pipeline.title), refit_dir=args.get("refit_dir"))


def _results(pipeline, args: dict, stages: dict) -> None:
    from rynn.pipeline.results import write_results

    write_results(args.get("out", pipeline.out), pipeline.fill(pipeline.title))


def main(argv: list[str] | None = None) -> int:
    """Entry point of the rynn-pipeline console script (errors: rynn.cli._startup.run_cli)."""
    prog = "rynn-pipeline"
    return run_cli(prog, lambda args: _main(prog, args), argv,
                   interrupted="interrupted; run the same command again to continue where it stopped")


def _main(prog: str, argv: list[str]) -> int:
    start(log=False)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 2
    from rynn.pipeline.stages import Runner, load_pipeline

    argv, names = list(argv), {}
    for flag in ("--only", "--redo"):
        if flag in argv:
            i = argv.index(flag)
            if i + 1 >= len(argv) or argv[i + 1].startswith("-"):
                print(f"{prog}: error: {flag} needs comma-separated stage names", file=sys.stderr)
                return 2
            names[flag] = [s for s in argv.pop(i + 1).split(",") if s]
            argv.pop(i)
    pipeline = load_pipeline(argv[0], argv[1:])
    t0 = time.perf_counter()
    try:
        Runner(pipeline, {"report": _report, "results": _results}).run(names.get("--only"), names.get("--redo", ()))
    except (RuntimeError, ConfigError) as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 1
    written = [p for p in (Path(pipeline.out) / n for n in ("report.md", "results.md")) if p.is_file()]
    see = f"; see {', '.join(map(str, written))}" if written else ""
    print(f"{prog}: all stages done in {time.perf_counter() - t0:.0f} s{see}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
