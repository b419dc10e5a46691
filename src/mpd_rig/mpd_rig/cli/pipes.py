"""A command-line tool whose reader goes away (``mpd-sim --list | head``) stops quietly."""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable


def pipe_safe(main: Callable[..., int]) -> Callable[..., int]:
    """Wrap a ``main(argv) -> int``: on a broken stdout pipe, exit 1 without a traceback.

    The Python documentation's recipe (signal, "Note on SIGPIPE"): stdout is pointed at
    /dev/null, so the interpreter's final flush does not raise a second time.
    """
    @functools.wraps(main)
    def wrapper(argv: list[str] | None = None) -> int:
        try:
            return main(argv)
        except BrokenPipeError:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 1
    return wrapper
