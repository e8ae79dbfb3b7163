"""Declarative pipeline stages with fingerprints, so a re-run skips finished work and resumes unfinished work.

A pipeline recipe (YAML) names an output folder, variables, and an ordered list of stages. A stage is either a
command (a console script and its arguments, `{var}` placeholders filled from the variables) or a built-in
Python step (the report). Each stage's fingerprint hashes its resolved command, the contents of the files its
arguments name, and the fingerprints of the stages before it; a finished stage with the same fingerprint is
skipped. A stage that started but did not finish is re-run with its `resume` arguments.

A stage with `foreach` stands for several stages: `foreach` is a list of mappings, and each mapping makes one copy
of the stage (several, when its values are lists: one copy per combination, the first key outermost) with its
`{key}` placeholders replaced by the mapping's values. The copies' names must differ, so the name names a key:

    - name: "eval_{run}_{head}"
      foreach: [{run: [main, abl_base], head: [continuous, discrete]}, {run: abl_no_mask, head: discrete}]
      run: [rynn-eval, --policy, "{out}/{run}/checkpoints/last", --mode, "{head}", ...]
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rynn.config import ConfigError, apply_overrides, from_dict, load_yaml


@dataclasses.dataclass
class Stage:
    """One step of the pipeline: a command to run, or a built-in step, and the outputs it must leave."""

    name: str
    run: list[str] = dataclasses.field(default_factory=list)
    builtin: str | None = None
    args: dict[str, Any] = dataclasses.field(default_factory=dict)
    resume: list[str] = dataclasses.field(default_factory=list)
    outputs: list[str] = dataclasses.field(default_factory=list)
    clean_on_change: bool = True

    def __post_init__(self) -> None:
        if bool(self.run) == bool(self.builtin):
            raise ConfigError(f"stage {self.name!r}: give exactly one of `run` (a command) or `builtin`")


@dataclasses.dataclass
class Pipeline:
    """A named pipeline: where it writes, the variables its stages use, and the stages in order."""

    out: str
    stages: list[Stage]
    vars: dict[str, Any] = dataclasses.field(default_factory=dict)
    title: str = "rynn pipeline"

    def __post_init__(self) -> None:
        self.stages = [s if isinstance(s, Stage) else from_dict(Stage, e, f"stages[{i}]")
                       for i, s in enumerate(self.stages) for e in ([s] if isinstance(s, Stage) else expand(s, i))]
        names = [s.name for s in self.stages]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ConfigError(f"duplicate stage names {dup}")

    def fill(self, text: str) -> str:
        """Substitute `{var}` placeholders (and `{out}`) in one argument."""
        try:
            return text.format(out=self.out, **self.vars)
        except KeyError as e:
            raise ConfigError(f"unknown placeholder {e} in {text!r}; variables: {sorted(self.vars) + ['out']}")


def expand(stage: dict[str, Any], index: int = 0) -> list[dict[str, Any]]:
    """The stages one recipe entry stands for: itself, or one copy per combination of its `foreach` values."""
    if "foreach" not in stage:
        return [stage]
    items, body = stage["foreach"], {k: v for k, v in stage.items() if k != "foreach"}
    if not isinstance(items, list) or not items or not all(isinstance(m, dict) and m for m in items):
        raise ConfigError(f"stages[{index}] ({stage.get('name')!r}): foreach must be a non-empty list of non-empty "
                          f"mappings of placeholder -> value (or list of values), got {items!r}")
    combos = []
    for m in items:
        keys = list(m)
        values = [v if isinstance(v, list) else [v] for v in m.values()]
        combos += [dict(zip(keys, c)) for c in itertools.product(*values)]
    return [_substitute(body, c) for c in combos]


def _substitute(value: Any, names: dict[str, Any]) -> Any:
    """`value` with the `{name}` placeholders of `names` filled in (strings inside lists and mappings too)."""
    if isinstance(value, str):
        for k, v in names.items():
            value = value.replace("{" + str(k) + "}", str(v))
        return value
    if isinstance(value, list):
        return [_substitute(v, names) for v in value]
    if isinstance(value, dict):
        return {k: _substitute(v, names) for k, v in value.items()}
    return value


def load_pipeline(path: str | Path, overrides: list[str] | None = None) -> Pipeline:
    """Read a pipeline recipe, with `vars.suite=object`-style overrides."""
    data = apply_overrides(load_yaml(path), list(overrides or []))
    stages = data.get("stages")
    if isinstance(stages, list):  # `foreach` entries stand for several stages: expand before decoding
        data["stages"] = [e for i, s in enumerate(stages) for e in (expand(s, i) if isinstance(s, dict) else [s])]
    return from_dict(Pipeline, data)


def _file_digest(arg: str, out: Path) -> str | None:
    """Content hash of a config file an argument names; files the pipeline itself writes (under out) don't count."""
    p = Path(arg)
    if p.is_file() and p.stat().st_size < 4_000_000 and out.resolve() not in p.resolve().parents:
        return hashlib.sha256(p.read_bytes()).hexdigest()[:16]
    return None


# Renamed console scripts hash under their first name (rynn/cli/renamed.py), so that a stage finished before the
# rename keeps its fingerprint and is not redone.
FINGERPRINT_NAMES = {"rynn-train-tokenizers": "rynn-tokenizer", "rynn-pretokenize": "rynn-tokenize"}


def fingerprint(argv: list[str], upstream: str, out: Path) -> str:
    """Hash of the resolved command, the config files it names, and the upstream fingerprint."""
    h = hashlib.sha256(upstream.encode())
    if argv:
        argv = [FINGERPRINT_NAMES.get(argv[0], argv[0]), *argv[1:]]
    for a in argv:
        h.update(a.encode())
        d = _file_digest(a, out)
        if d:
            h.update(d.encode())
    return h.hexdigest()[:16]


class Runner:
    """Runs a Pipeline's stages in order, recording each stage's fingerprint and wall time under out/.stages."""

    def __init__(self, pipeline: Pipeline, builtins: dict[str, Callable[[Pipeline, dict, dict], None]],
                 log: Callable[[str], None] = print):
        self.p = pipeline
        self.builtins = builtins
        self.log = log
        self.state_dir = Path(pipeline.out) / ".stages"

    def _marker(self, name: str) -> Path:
        return self.state_dir / f"{name}.json"

    def _read(self, name: str) -> dict:
        m = self._marker(name)
        return json.loads(m.read_text()) if m.is_file() else {}

    def _write(self, name: str, data: dict) -> None:
        self.state_dir.mkdir(parents=True, exist_ok=True)
        tmp = self._marker(name).with_suffix(".tmp")
        tmp.write_text(json.dumps(data, indent=2))
        tmp.replace(self._marker(name))

    def run(self, only: Sequence[str] | None = None, redo: Sequence[str] = ()) -> dict[str, dict]:
        """Run every stage (or just the stages named in `only`, in recipe order); returns {stage: marker} with
        status, fingerprint and seconds. Stages named in `redo` run again from the start even when finished (a
        re-measurement with newer code: their inputs did not change, so their fingerprints did not either).

        Fingerprints chain through the commands, not through the runs, so `only` gives a stage the same
        fingerprint as a full run does: independent stages can run as parallel `--only` processes, and a later full
        run skips what they finished. A skipped stage's marker (if any) is passed on to builtins unchanged."""
        names = [st.name for st in self.p.stages]
        unknown = sorted((set(only or ()) | set(redo)) - set(names))
        if unknown:
            raise ConfigError(f"unknown stage names {unknown}; this pipeline has {names}")
        upstream, results = "", {}
        n = len(self.p.stages)
        for i, st in enumerate(self.p.stages, 1):
            argv = [self.p.fill(a) for a in (st.run or [st.builtin, *map(str, st.args.values())])]
            fp = fingerprint(argv, upstream, Path(self.p.out))
            upstream = fp
            if only is not None and st.name not in only:
                marker = self._read(st.name)
                if marker:
                    results[st.name] = marker
                continue
            results[st.name] = self._run_stage(i, n, st, argv, fp, results, redo=st.name in redo)
        return results

    def _run_stage(self, i: int, n: int, st: Stage, argv: list[str], fp: str, results: dict,
                   redo: bool = False) -> dict:
        prev = {} if redo else self._read(st.name)  # a redo starts as a first run would
        outputs = [Path(self.p.fill(o)) for o in st.outputs]
        if prev.get("fingerprint") == fp and prev.get("status") == "done" and all(o.exists() for o in outputs):
            self.log(f"[{i}/{n}] {st.name}: done already ({prev['seconds']:.0f} s), skipped")
            return prev
        resuming = prev.get("fingerprint") == fp and prev.get("status") == "started"
        if not resuming and st.clean_on_change:
            for o in outputs:  # inputs changed (or first run): start this stage from nothing
                shutil.rmtree(o, ignore_errors=True) if o.is_dir() else o.unlink(missing_ok=True)
        self.log(f"[{i}/{n}] {st.name}: {'resuming' if resuming else 'running'} {' '.join(argv)}")
        before = prev.get("seconds", 0.0) if resuming else 0.0  # time spent in earlier, interrupted attempts
        self._write(st.name, {"fingerprint": fp, "status": "started", "seconds": before})
        t0 = time.perf_counter()
        try:
            self._execute(st, argv, resuming, results)
            missing = [str(o) for o in outputs if not o.exists()]
            if missing:
                raise RuntimeError(f"stage {st.name!r} finished but did not write {missing}")
        except BaseException:  # failed or interrupted: keep the time spent, so the finished stage reports it all
            self._write(st.name, {"fingerprint": fp, "status": "started", "seconds": before + time.perf_counter() - t0})
            raise
        secs = before + time.perf_counter() - t0
        marker = {"fingerprint": fp, "status": "done", "seconds": secs}
        self._write(st.name, marker)
        self.log(f"[{i}/{n}] {st.name}: finished in {secs:.0f} s")
        return marker

    def _execute(self, st: Stage, argv: list[str], resuming: bool, results: dict) -> None:
        """Run one stage's builtin or command (with its resume arguments when resuming)."""
        if st.builtin:
            if st.builtin not in self.builtins:
                raise ConfigError(f"stage {st.name!r}: unknown builtin {st.builtin!r}; known: {sorted(self.builtins)}")
            self.builtins[st.builtin](self.p, {k: self.p.fill(str(v)) for k, v in st.args.items()}, results)
        else:
            cmd = argv + ([self.p.fill(a) for a in st.resume] if resuming else [])
            proc = subprocess.run(_resolve(cmd))
            if proc.returncode != 0:
                raise RuntimeError(f"stage {st.name!r} failed with exit code {proc.returncode}: {' '.join(cmd)}")


def _resolve(cmd: list[str]) -> list[str]:
    """Run console scripts from this interpreter's environment, so the pipeline works without an activated venv."""
    exe = Path(sys.executable).parent / cmd[0]
    return [str(exe)] + cmd[1:] if exe.exists() else cmd
