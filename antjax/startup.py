"""Ctrl-C while the command line starts: deferred until its imports are done, then one line.

Importing JAX (and jaxlib's, numba's extensions) takes seconds, and a ``KeyboardInterrupt``
raised inside it surfaces as a traceback, an ``ImportError`` from an extension's
initialisation, or even a crash. So while ``antjax ...`` or ``python -m antjax ...`` imports,
SIGINT only records that it came (:func:`defer_interrupts`, from ``antjax/__init__.py``);
once the imports are done, :func:`started` (from ``antjax.__main__``) restores Python's
handler and, if one came, ends the command with one line and exit status 130. Nothing here
imports anything heavy, and nothing happens in any other program that imports antjax.
"""

from __future__ import annotations

import signal
import sys
import threading

_PENDING: list[int] = []


def _record(signum, frame) -> None:
    _PENDING.append(signum)


def is_command_line() -> bool:
    """Whether this process is the ``antjax`` command (console script or ``-m antjax``)."""
    argv = getattr(sys, "orig_argv", sys.argv)
    return ("-m" in argv and argv[argv.index("-m") + 1:][:1] == ["antjax"]
            or (sys.argv or [""])[0].rsplit("/", 1)[-1] == "antjax")


def defer_interrupts() -> None:
    """In the command line only, and only where Ctrl-C is Python's default: record SIGINT
    instead of raising ``KeyboardInterrupt`` until :func:`started`."""
    if (is_command_line() and threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
        signal.signal(signal.SIGINT, _record)


def started() -> None:
    """The imports are done: restore Python's Ctrl-C, and exit 130 with one line if a
    Ctrl-C came while they ran."""
    if signal.getsignal(signal.SIGINT) is _record:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if _PENDING:
        print("antjax: interrupted while starting", file=sys.stderr)
        raise SystemExit(130)
