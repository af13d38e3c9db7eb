"""Worker processes on one optuna study: start them, watch them, replace the ones that die.

optuna is already a distributed engine: a shared storage and any number of
processes that ask it for trials.  Each worker process here runs the search
engine, :func:`placement.search.engine.work`, the same function a one-worker run calls
in its own process; this module has no search logic of its own.  What it adds:

Start
    ``fork`` where available (the evaluator's arrays are shared copy-on-write and
    a worker starts in milliseconds), ``spawn`` elsewhere (the job is picklable).
    No pooled database connection crosses the fork.

Supervision
    A worker killed from outside (SIGKILL, the OOM killer) leaves its trial
    RUNNING: the launcher sees the child die, fails that trial at once (its
    parameters are enqueued again, see ``placement.storage.fail_lost_trials``),
    says so, and starts a replacement worker with a new serial (up to
    ``max_restarts``).  A worker that fails by itself (a user error, a storage
    fault, a bug) stops the others; its error is raised in the launcher, as one
    line for a user error or a storage fault.

Progress
    The launcher draws the run's progress bar from the storage (once a second):
    finished trials against the total, and the best feasible error so far; it
    is brought to its final count when the workers end.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue as queue_mod
import signal
import socket
import sys
import time
import traceback
import warnings
from typing import Any, Sequence

import optuna

from .. import lifeline
from .. import optuna_compat as compat
from ..config import StudyConfig
from ..errors import MachineFault, PlacementError, PlacementWarning, StorageFault
from ..storage import ATTR_WORKER, StorageSpec, StudyLock, dispose, fail_lost_trials
from .engine import Best, EngineJob, EngineStats, WorkerOptions, work
from .objective import Objective, counted_trials
from .study import claim_serials, local_owner_dead

__all__ = ["supervise"]


def _child_main(job: EngineJob, results: Any, parent: int | None = None) -> None:
    """Entry point of a worker process: run the engine, then report its stats (or its error)."""
    stats = EngineStats(job.serial)
    code = 0
    try:
        if parent is not None:
            lifeline.child_setup(parent)  # lifeline: dies with its parent; SIGINT ignored, SIGTERM stops it quietly
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlacementWarning)
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            stats = work(job)
    except KeyboardInterrupt:
        code = 130
        results.cancel_join_thread()  # lifeline: a stopped worker never blocks (or is interrupted) flushing its queue
    except BaseException as exc:  # reported to the launcher, which decides
        stats.error_type = exc.__class__.__name__
        stats.user_error = isinstance(exc, PlacementError)
        stats.fault = isinstance(exc, StorageFault)
        stats.error = str(exc) if stats.user_error or stats.fault else traceback.format_exc()
        code = 2 if stats.user_error else 1
    with contextlib.suppress(Exception):
        results.put(stats)
        results.close()
        results.join_thread()
    os._exit(code)  # no atexit handlers of the parent's libraries in a forked child


def _start_method() -> str:
    # fork shares the evaluator's arrays copy-on-write and starts in milliseconds;
    # spawn (macOS, Windows) pickles the job, which is kept picklable for it.
    return "fork" if "fork" in mp.get_all_start_methods() and sys.platform.startswith("linux") else "spawn"


def _how(exitcode: int) -> str:
    if exitcode < 0:
        with contextlib.suppress(ValueError):
            return f"killed by {signal.Signals(-exitcode).name}"
        return f"killed by signal {-exitcode}"
    return f"exited with status {exitcode}"


def supervise(
    config: StudyConfig,
    objective: Objective,
    study: optuna.Study,
    spec: StorageSpec,
    options: WorkerOptions,
    *,
    serials: Sequence[int],
    progress: bool,
    n_before: int,
) -> list[str]:
    """Run one engine per serial in its own process until the study has ``n_trials`` trials.

    Parameters
    ----------
    config, objective
        The study and its objective (each worker gets a copy).
    study : optuna.Study
        The launcher's handle of the prepared study (progress, lost trials).
    spec : StorageSpec
        A storage several processes can share.
    options : WorkerOptions
    serials : sequence of int
        The workers' serials (claimed by the caller).
    progress : bool
        Draw the progress bar.
    n_before : int
        Finished trials before this run (the bar counts from there).

    Returns
    -------
    list of str
        Notes for the user: each worker that died and what was done about it.

    Raises
    ------
    StorageFault
        A worker's storage failed (one line).
    PlacementError
        A worker met a user error (one line).
    MachineFault
        The workers were killed more often than ``max_restarts`` allows and
        stopped short of the trial count (one line).
    RuntimeError
        A worker failed otherwise (its traceback).
    """
    ctx = mp.get_context(_start_method())
    results = ctx.Queue()
    lock = StudyLock(spec, name=f"study:{config.name}")
    max_restarts = options.workers if options.max_restarts is None else options.max_restarts
    restarts = 0
    notes: list[str] = []
    procs: dict[int, tuple[Any, str]] = {}  # serial -> (process, owner)
    host = socket.gethostname()
    n_target = config.search.n_trials

    def start(serial: int) -> None:
        job = EngineJob(spec, config, objective, serial, options)
        p = ctx.Process(target=_child_main, args=(job, results, os.getpid()), name=f"placement-worker-{serial}", daemon=False)
        p.start()
        procs[serial] = (p, f"{host}:{p.pid}:{serial}")

    dispose(compat.study_storage(study))  # no pooled connection may cross the fork
    for s in serials:
        start(s)
    bar = None
    if progress:
        from tqdm.auto import tqdm  # lazy: only a launcher that draws a bar needs it

        bar = tqdm(total=max(0, n_target - n_before), desc=f"{config.name} ×{options.workers}", unit="trial", dynamic_ncols=True, leave=True)

    def show() -> int:
        counted = counted_trials(study.get_trials(deepcopy=False))
        if bar is not None:
            bar.n = min(bar.total, max(0, len(counted) - n_before))
            bar.set_postfix_str(Best(counted).text(), refresh=False)
            bar.refresh()
        return len(counted)

    collected: list[EngineStats] = []
    failure: EngineStats | None = None
    next_bar = 0.0
    try:
        while procs:
            time.sleep(options.poll_s)
            with contextlib.suppress(queue_mod.Empty):
                while True:
                    collected.append(results.get_nowait())
            for serial, (p, owner) in list(procs.items()):
                if p.exitcode is None:
                    continue
                p.join()
                del procs[serial]
                if p.exitcode < 0 or p.exitcode == 130:
                    # Killed: its running trial is lost; fail and retry it now rather
                    # than after a heartbeat grace period.
                    with lock:
                        lost = fail_lost_trials(study, is_lost=lambda t, o=owner: t.system_attrs.get(ATTR_WORKER) == o, max_retry=options.max_retry)
                    what = f"worker {serial} (pid {p.pid}) {_how(p.exitcode)}" + (f"; its trial {', '.join(map(str, lost))} is retried" if lost else "")
                    # A killed worker is replaced, and so is one stopped by a SIGTERM from
                    # outside (130): the launcher's own stop (Ctrl-C, SIGTERM) never reaches this loop.
                    if (p.exitcode < 0 or p.exitcode == 130) and show() < n_target and restarts < max_restarts and failure is None:
                        restarts += 1
                        new = claim_serials(study, lock, 1)[0]
                        start(new)
                        what += f"; worker {new} started in its place"
                    notes.append(what)
                    if bar is not None:
                        bar.write(f"placement: {what}", file=sys.stderr)
                elif p.exitcode != 0 and failure is None:
                    failure = next((s for s in collected if s.serial == serial and s.error), EngineStats(serial, error=f"worker {serial} {_how(p.exitcode)}"))
                    for q, _o in procs.values():
                        q.terminate()
            if bar is not None and time.monotonic() >= next_bar:
                # Reading every trial costs the server; a second between updates is plenty.
                next_bar = time.monotonic() + 1.0
                show()
    except BaseException:
        for q, _o in procs.values():
            with contextlib.suppress(Exception):
                os.kill(q.pid, lifeline.STOP_SIGNAL)  # lifeline: workers ignore SIGINT
        for q, _o in procs.values():
            q.join(timeout=10)
            if q.exitcode is None:
                q.kill()
                q.join()
        raise
    finally:
        # Whatever a child left RUNNING (terminated after a failure, interrupted) is lost now.
        owners = {o for _p, o in procs.values()}
        with contextlib.suppress(Exception), lock:
            fail_lost_trials(study, is_lost=lambda t: local_owner_dead(t) or t.system_attrs.get(ATTR_WORKER) in owners, max_retry=options.max_retry)
        lock.close()
        if bar is not None:
            with contextlib.suppress(Exception):
                show()
            bar.close()
        with contextlib.suppress(queue_mod.Empty, OSError, ValueError):
            while True:
                collected.append(results.get(timeout=0.05))
    if failure is not None:
        if failure.fault:
            raise StorageFault(str(failure.error).splitlines()[0])
        if failure.user_error:
            raise PlacementError(str(failure.error).splitlines()[0])
        raise RuntimeError(f"worker {failure.serial} failed:\n{failure.error}")
    if (n_done := len(counted_trials(study.get_trials(deepcopy=False)))) < n_target:
        raise MachineFault(
            f"workers stopped with {n_done} of {n_target} trials finished ({restarts} replaced after being killed); "
            "every finished trial is stored: run the same command again to continue"
        )
    return notes
