"""What every rynn console script shares: rendering/offline defaults, logging, and one error contract (`run_cli`)."""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Callable, Sequence


def start(log: bool = True) -> None:
    """Set MUJOCO_GL=egl and HF_HUB_OFFLINE=1 unless the user chose otherwise (before mujoco is imported), and
    log rynn's messages at INFO while third parties (OpenGL, datasets) stay at WARNING."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    if log:
        logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
        logging.getLogger("rynn").setLevel(logging.INFO)


# Errors a user causes (a bad value, a missing or mismatched file): one line on stderr and exit 2. Every rynn error
# type for bad input is a ValueError (ConfigError, CheckpointMismatchError, DatasetFeatureError, ...).
USER_ERRORS: tuple[type[BaseException], ...] = (ValueError, FileNotFoundError, FileExistsError, NotADirectoryError,
                                                IsADirectoryError, PermissionError)
DEBUG_FLAG = "--debug"
EXIT_USAGE, EXIT_INTERRUPTED = 2, 130


def one_line(exc: BaseException) -> str:
    """The first line of an error's message (which names the bad value); the type's name if it has none."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def run_cli(prog: str, body: Callable[[list[str]], int | None], argv: Sequence[str] | None = None,
            interrupted: str = "interrupted") -> int:
    """Run a console script's `body(argv)` with rynn's error contract: an expected error is one line on stderr
    naming the bad value, exit 2; Ctrl-C prints `interrupted` and exits 130; `--debug` (anywhere in argv, or
    RYNN_DEBUG=1) re-raises with the full traceback. Anything else is a bug and keeps its traceback."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = DEBUG_FLAG in args or os.environ.get("RYNN_DEBUG", "") not in ("", "0")
    args = [a for a in args if a != DEBUG_FLAG]
    try:
        status = body(args)
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{prog}: {interrupted}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except USER_ERRORS as exc:
        if debug:
            raise
        print(f"{prog}: error: {one_line(exc)} ({DEBUG_FLAG} for the traceback)", file=sys.stderr)
        return EXIT_USAGE
    return 0 if status is None else int(status)
