"""Which episodes a run means: `--suite` / `--tasks` resolved against the suites, and one init state per episode.

Shared by rynn-eval and rynn-record, so both refuse the same bad values with the same words.
"""

from __future__ import annotations

from collections.abc import Sequence

ALL_SUITES = "all"


def resolve_suites(suite: str, tasks: Sequence[int] | None) -> dict[str, list[int]]:
    """{suite: task ids} for `--suite` (a name or 'all') and `--tasks`; errors list the valid names and ids."""
    from rynn.sim import list_suites, load_suite

    valid = list(list_suites())
    if suite != ALL_SUITES and suite not in valid:
        raise ValueError(f"unknown suite {suite!r}; expected one of {valid + [ALL_SUITES]}")
    names = valid if suite == ALL_SUITES else [suite]
    plan: dict[str, list[int]] = {}
    for name in names:
        n_tasks = len(load_suite(name).tasks)
        chosen = list(range(n_tasks)) if tasks is None else list(tasks)
        bad = [t for t in chosen if not 0 <= t < n_tasks]
        if bad:
            raise ValueError(f"unknown task id(s) {bad} for suite {name!r}; valid ids are 0..{n_tasks - 1}")
        plan[name] = chosen
    return plan


def check_episodes(episodes: int, first_init_state: int = 0) -> None:
    """Every episode needs its own fixed init state."""
    from rynn.sim import NUM_INIT_STATES

    if first_init_state == 0 and episodes > NUM_INIT_STATES:
        raise ValueError(f"expected --episodes <= {NUM_INIT_STATES} (one per fixed init state), got {episodes}")
    if first_init_state + episodes > NUM_INIT_STATES:
        raise ValueError(f"expected --first-init-state + --episodes <= {NUM_INIT_STATES} (one per fixed init state), "
                         f"got {first_init_state} + {episodes}")
