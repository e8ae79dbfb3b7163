"""Seed selection: of several trained refiners (training seeds of one recipe), the one with the most successes on
validation episodes, and that refiner's figures on the held-out episodes.

    python benchmarks/select_refiner.py --validation V0,V1,... --heldout H0,H1,... [--perturbed P0,P1,...] \
        [--refiners R0,R1,...] [--bare BARE.json] [--bare-perturbed BARE_P.json] [--json out.json]

Each argument lists rynn-eval results.json files, one per candidate, in the same order. The rule is fixed before
any figure is read: the most validation successes wins, ties go to the earlier candidate. The validation episodes
must be other episodes than the held-out ones (the recipe uses init states 30-39 against 40-49), and the held-out
figures of the chosen candidate are reported beside the candidates' pooled ones, with Wilson 95% intervals; a
perturbed run counts every factor's episodes (`perturbed_episodes`), as the evaluation's mean over factors does.
With `--refiners` (the candidates' refiner folders, same order) the report names the chosen one as
`chosen_refiner`, the folder to pass to `rynn-eval --refiner`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rynn.eval.metrics import wilson_interval


def successes(path: str | Path, perturbed: bool = False) -> tuple[int, int]:
    """(successes, episodes) of a rynn-eval results.json: its clean episodes, or with `perturbed` every factor's."""
    data = json.loads(Path(path).read_text())
    if perturbed:
        if not data.get("perturbed_episodes"):
            raise ValueError(f"{path} has no perturbed episodes: run rynn-eval with --perturb")
        episodes = [e for factor in data["perturbed_episodes"].values() for e in factor]
    else:
        episodes = data["episodes"]
    return sum(bool(e["success"]) for e in episodes), len(episodes)


def episode_keys(path: str | Path) -> set[tuple]:
    return {(e["suite"], e["task"], e["init_state"]) for e in json.loads(Path(path).read_text())["episodes"]}


def select(validation: list[int]) -> int:
    """The index of the most validation successes; the earliest on a tie."""
    if not validation:
        raise ValueError("no candidates to select from")
    return max(range(len(validation)), key=lambda i: (validation[i], -i))


def rate(wins: int, n: int) -> dict:
    lo, hi = wilson_interval(wins, n)
    return {"successes": wins, "episodes": n, "rate": wins / n, "wilson95": [lo, hi]}


def report(validation: list[str], heldout: list[str], perturbed: list[str] | None = None, bare: str | None = None,
           bare_perturbed: str | None = None, refiners: list[str] | None = None) -> dict:
    if any(other and len(other) != len(heldout) for other in (validation, perturbed, refiners)):
        raise ValueError(f"expected one entry per candidate in each list, got {len(validation)} validation, "
                         f"{len(heldout)} held-out, {len(perturbed or [])} perturbed and {len(refiners or [])} "
                         "refiner folders")
    for v, h in zip(validation, heldout):
        shared = episode_keys(v) & episode_keys(h)
        if shared:
            raise ValueError(f"{v} and {h} share {len(shared)} episodes (e.g. {sorted(shared)[0]}): validation must "
                             "be other episodes than the held-out ones")
    val = [successes(v)[0] for v in validation]
    chosen = select(val)
    out: dict = {"validation_successes": val, "validation_episodes": [successes(v)[1] for v in validation],
                 "chosen": chosen, "chosen_validation": validation[chosen], "chosen_heldout": heldout[chosen]}
    if refiners:
        out["chosen_refiner"] = refiners[chosen]
    held = [successes(h) for h in heldout]
    out["heldout"] = {"chosen": rate(*held[chosen]), "each": [w for w, _ in held],
                      "pooled": rate(sum(w for w, _ in held), sum(n for _, n in held))}
    if perturbed:
        pert = [successes(p, perturbed=True) for p in perturbed]
        out["perturbed"] = {"chosen": rate(*pert[chosen]), "each": [w for w, _ in pert],
                            "pooled": rate(sum(w for w, _ in pert), sum(n for _, n in pert))}
    if bare:
        out["bare_heldout"] = rate(*successes(bare))
    if bare_perturbed:
        out["bare_perturbed"] = rate(*successes(bare_perturbed, perturbed=True))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--validation", required=True, help="comma-separated results.json, one per candidate")
    parser.add_argument("--heldout", required=True, help="comma-separated results.json, in the same order")
    parser.add_argument("--perturbed", default=None, help="comma-separated perturbed results.json, same order")
    parser.add_argument("--refiners", default=None, help="comma-separated refiner folders, in the same order")
    parser.add_argument("--bare", default=None, help="the base without a refiner on the held-out episodes")
    parser.add_argument("--bare-perturbed", default=None, help="the base without a refiner, perturbed")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    split = lambda s: s.split(",") if s else None  # noqa: E731
    try:
        out = report(split(args.validation), split(args.heldout), split(args.perturbed), args.bare,
                     args.bare_perturbed, split(args.refiners))
    except (ValueError, FileNotFoundError) as exc:
        print(f"select_refiner: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(out, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
