"""Independent estimator fits of the inner loop, run side by side on a machine's cores.

A new sensor set costs one fit per target with the study default network (its
pool folds come from that fit in closed form, :meth:`FitPool.fit_folds_many`),
or one per target and pool split plus the validation refit with
``fold_models="refit"`` or another estimator (18 fits for three forces and a
5-fold pool).  The fits do not depend on
each other and spend most of their time in LAPACK (the kernel's symmetric
eigendecomposition), which releases the GIL, so a few threads of one process run
them in parallel without copying the data or changing a number: each fit is the
same deterministic computation whichever thread runs it, and results come back
in the order the jobs were given.

Warnings raised inside a fit are kept with the fit that raised them, so the
inner loop can count them against the cached result they belong to.  Python's
warning filters are process-wide, so :meth:`FitPool.fit_many` installs one
recording hook for the duration of a batch and routes each warning to the
calling job through a thread-local list.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import sys
import threading
import warnings
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable, Iterator, Sequence

import numpy as np
from sklearn.base import BaseEstimator, clone

__all__ = ["FitPool", "available_cores", "can_fork", "fork_map"]

_SINK = threading.local()


def available_cores() -> int:
    """CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def can_fork() -> bool:
    """Whether work can be shared out among forked processes here.

    Linux only: macOS and Windows start processes by spawning, which would pickle
    the whole study; callers then do the same work in this process.
    """
    return sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods()


#: The function :func:`fork_map` runs; set while its pool exists, so forked children inherit it.
_FORKED: Callable[[Any], Any] | None = None


def _call_forked(item: Any) -> Any:
    return _FORKED(item)  # type: ignore[misc]


def _default_sigterm() -> None:
    # A pool child inherits the launcher's SIGTERM handler (placement.lifeline), which
    # acts only at the child's next bytecode; Pool.terminate must kill a child at once,
    # even one blocked on the task queue's lock, or the pool's join waits forever.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def fork_map(fn: Callable[[Any], Any], items: Sequence[Any], processes: int) -> list[Any]:
    """``[fn(x) for x in items]``, shared out among up to ``processes`` forked processes.

    ``fn`` is not pickled: the children are forked with it (and whatever it reads,
    e.g. an evaluator and its caches) in their memory; only the items and the
    results travel.  With one process, one item or no fork (:func:`can_fork`) it
    runs here.  Results come back in the order of ``items``.
    """
    global _FORKED
    if processes <= 1 or len(items) <= 1 or not can_fork():
        return [fn(x) for x in items]
    _FORKED = fn
    try:
        with mp.get_context("fork").Pool(min(int(processes), len(items)), initializer=_default_sigterm) as pool:
            return pool.map(_call_forked, list(items), chunksize=1)
    finally:
        _FORKED = None


@contextlib.contextmanager
def _own_record() -> Iterator[list[warnings.WarningMessage]]:
    """This thread's warnings, while the block runs, into the yielded list (see :meth:`FitPool._run`)."""
    record: list[warnings.WarningMessage] = []
    _SINK.record = record
    try:
        yield record
    finally:
        _SINK.record = None


def _fit_job(job: tuple[BaseEstimator, np.ndarray, np.ndarray]) -> tuple[BaseEstimator, list[warnings.WarningMessage]]:
    template, X, y = job
    with _own_record() as record:
        model = clone(template).fit(X, y)
    return model, record


def _fit_folds_job(
    job: tuple[BaseEstimator, np.ndarray, np.ndarray, Sequence[np.ndarray]],
) -> tuple[BaseEstimator, list[np.ndarray], list[warnings.WarningMessage]]:
    template, X, y, folds = job
    model = clone(template)
    with _own_record() as record:
        preds = model.fit_folds(X, y, folds)
    return model, preds, record


class FitPool:
    """Fits estimators in up to ``threads`` threads of this process.

    Parameters
    ----------
    threads : int
        Fits run at once; 1 runs them in the calling thread.

    Notes
    -----
    The thread pool is created on first use and belongs to the process that
    created it: a search worker forked from a parent that already used it starts
    its own (threads do not survive a fork), and pickling (spawned workers)
    drops it.
    """

    def __init__(self, threads: int = 1) -> None:
        self.threads = max(1, int(threads))
        self._executor: ThreadPoolExecutor | None = None
        self._pid = 0

    def __getstate__(self) -> dict[str, Any]:
        return {"threads": self.threads, "_executor": None, "_pid": 0}

    def _pool(self) -> ThreadPoolExecutor | None:
        if self.threads == 1:
            return None
        if self._executor is None or self._pid != os.getpid():
            self._executor = ThreadPoolExecutor(max_workers=self.threads, thread_name_prefix="placement-fit")
            self._pid = os.getpid()
        return self._executor

    def fit_many(
        self, template: BaseEstimator, jobs: Sequence[tuple[np.ndarray, np.ndarray]]
    ) -> list[tuple[BaseEstimator, list[warnings.WarningMessage]]]:
        """A fitted clone of ``template`` per ``(X, y)`` job, with the warnings its fit raised.

        Returns
        -------
        list of (estimator, list of warnings.WarningMessage)
            In the order of ``jobs``.
        """
        return self._run(_fit_job, [(template, X, y) for X, y in jobs])

    def fit_folds_many(
        self, template: BaseEstimator, jobs: Sequence[tuple[np.ndarray, np.ndarray, Sequence[np.ndarray]]]
    ) -> list[tuple[BaseEstimator, list[np.ndarray], list[warnings.WarningMessage]]]:
        """Per ``(X, y, folds)`` job, a clone of ``template`` fitted by ``fit_folds``.

        ``template`` must offer ``fit_folds`` (e.g.
        :meth:`placement.estimator.RBFNetworkRegressor.fit_folds`): one fit on
        all rows that also predicts each fold from a layer blind to its targets.

        Returns
        -------
        list of (estimator, held-out predictions per fold, warnings)
            In the order of ``jobs``.
        """
        return self._run(_fit_folds_job, [(template, X, y, folds) for X, y, folds in jobs])

    def _run(self, fn: Any, work: list[Any]) -> list[Any]:
        """``fn`` over ``work`` in the pool, each job's warnings routed to its own record."""
        stray: list[warnings.WarningMessage] = []

        def show(message: Any, category: Any, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
            sink = getattr(_SINK, "record", None)
            (sink if sink is not None else stray).append(warnings.WarningMessage(message, category, filename, lineno, file, line))

        pool = self._pool() if len(work) > 1 else None
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            warnings.showwarning = show
            out = list(pool.map(fn, work)) if pool is not None else [fn(j) for j in work]
        for w in stray:  # raised outside any fit (another thread of the process): passed on
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return out
