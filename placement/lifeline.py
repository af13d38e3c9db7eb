"""Signals and the parent's death: how a run and its worker processes stop.

The launching process (the CLI) treats SIGTERM as it treats Ctrl-C: the trial
being run is left unfinished, every finished trial stays in the storage, one
line says so, and the exit status is 143 (128 + SIGTERM; 130 for Ctrl-C).  The
same command resumes the study.

A worker process (``placement.workers``) never outlives its launcher, whatever
kills the launcher (SIGKILL, the OOM killer, a closed terminal):

- on Linux the kernel sends the worker SIGTERM when its parent dies
  (``prctl(PR_SET_PDEATHSIG)``, set through ctypes in the child);
- everywhere, a watcher thread polls :func:`os.getppid` and sends the worker
  SIGTERM itself once the parent is gone (the portable fallback, and the guard
  against a parent that died between the fork and the ``prctl`` call).

A worker ignores SIGINT (the terminal sends Ctrl-C to the whole process group;
the launcher decides and stops its workers with SIGTERM), and its first SIGTERM
raises :class:`KeyboardInterrupt` in its trial loop, which leaves the trial
unfinished and exits quietly; later ones are ignored, so a worker's shutdown
(flushing its result queue) is never interrupted into a traceback.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
import threading
from typing import Iterator

__all__ = ["Terminated", "parent_signals", "child_setup", "die_with_parent", "STOP_SIGNAL", "exit_status"]

#: The signal a launcher sends its workers to stop them.
STOP_SIGNAL = signal.SIGTERM
#: Seconds between two looks at the parent process id in a worker.
_POLL_S = 1.0
#: Seconds a worker whose parent is gone has to stop by itself before it exits hard.
_GRACE_S = 30.0
_PR_SET_PDEATHSIG = 1


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: the run stops as on Ctrl-C (a :class:`KeyboardInterrupt`), with status 143."""

    signum = signal.SIGTERM


def exit_status(exc: KeyboardInterrupt) -> int:
    """128 + the signal that stopped the run: 143 for SIGTERM, 130 for Ctrl-C."""
    return 128 + int(getattr(exc, "signum", signal.SIGINT))


_INSTALLER: list[int] = []


def _raise_terminated(signum: int, _frame: object) -> None:
    if _INSTALLER and os.getpid() != _INSTALLER[-1]:
        # A forked helper (a pool worker, the figures child) inherited the handler: die as by default.
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        os.kill(os.getpid(), signal.SIGTERM)
        return
    raise Terminated()


@contextlib.contextmanager
def parent_signals() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` in the main thread while the block runs (restored after).

    Only in this process: a child forked meanwhile that did not set its own
    handler dies of SIGTERM as it would by default.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _INSTALLER.append(os.getpid())
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        _INSTALLER.pop()


def _child_stop(signum: int, _frame: object) -> None:
    # Once: the trial loop unwinds; a second signal must not interrupt the shutdown.
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise KeyboardInterrupt()


def _pdeathsig(signum: int) -> bool:
    """Ask the Linux kernel to send ``signum`` to this process when its parent dies."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent: int) -> None:
    """Poll the parent id; once the parent is gone, stop this process (hard after a grace period)."""
    event = threading.Event()
    while os.getppid() == parent:
        event.wait(_POLL_S)
    with contextlib.suppress(OSError):
        os.kill(os.getpid(), STOP_SIGNAL)
    event.wait(_GRACE_S)
    os._exit(128 + int(STOP_SIGNAL))


def die_with_parent(parent: int) -> None:
    """This process gets SIGTERM when ``parent`` dies (``prctl`` on Linux, a watcher thread everywhere)."""
    _pdeathsig(STOP_SIGNAL)
    threading.Thread(target=_watch_parent, args=(parent,), name="placement-lifeline", daemon=True).start()
    if os.getppid() != parent:  # died before prctl took effect
        os.kill(os.getpid(), STOP_SIGNAL)


def child_setup(parent: int) -> None:
    """Tie a worker process to its launcher ``parent`` (see the module docstring); call first in the child."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _child_stop)
    die_with_parent(parent)
