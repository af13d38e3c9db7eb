"""The trial loop one worker runs: ask against the budget, propose, answer, write, tell.

:func:`work` is the one trial loop of ``placement``, run in this process for one
worker and in every worker process for several (:mod:`placement.search.workers`);
:func:`placement.search.session.run_search` is the session around it.  Where the
study lives and how it is opened is ``placement.storage``'s business; the engine
only asks it to flush after each trial (a batched journal) and turns a failed
storage call into a one-line :class:`~placement.errors.StorageFault`.
"""

from __future__ import annotations

import contextlib
import os
import socket
import threading
import time
import warnings
from dataclasses import dataclass
from typing import Any, Iterable

import optuna
from optuna.trial import FrozenTrial, TrialState

try:  # one BLAS thread per worker; without threadpoolctl, BLAS keeps its own setting
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover - threadpoolctl comes with scikit-learn
    threadpool_limits = None

from .. import optuna_compat as compat
from ..columns import ATTR_COST, ATTR_FEASIBLE
from ..config import StudyConfig
from ..errors import ConfigError, PlacementError
from ..seeds import worker_seed
from ..storage import ATTR_WORKER, DEFAULT_HEARTBEAT_S, StorageSpec, StudyLock, discard_pending, flush, open_storage, storage_fault
from .objective import AnswerCache, Objective, SharedAnswerCache, counted_trials
from .samplers import make_sampler
from .study import fail_stale

__all__ = ["WorkerOptions", "Heartbeat", "Best", "EngineJob", "EngineStats", "work", "TRIAL_DELAY_ENV"]


@dataclass(frozen=True)
class WorkerOptions:
    """How the workers of one run behave.

    Parameters
    ----------
    workers : int
        Worker processes on this machine (1: the engine runs in this process).
    heartbeat_interval : int
        Seconds between heartbeats of a running trial on RDB storage.
    grace_period : int, optional
        Seconds without heartbeat before a trial is stale (default 3 intervals).
    max_restarts : int, optional
        Replacement workers this run may start for workers that died (default
        ``workers``).
    max_retry : int
        How often one lost trial's parameters are retried.
    poll_s : float
        Seconds between checks of the launcher (children, progress) and of a
        waiting worker.
    """

    workers: int = 1
    heartbeat_interval: int = DEFAULT_HEARTBEAT_S
    grace_period: int | None = None
    max_restarts: int | None = None
    max_retry: int = 3
    poll_s: float = 0.2

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ConfigError(f"--workers: must be >= 1, got {self.workers}")
        if self.heartbeat_interval < 1:
            raise ConfigError(f"--heartbeat: must be >= 1 s, got {self.heartbeat_interval}")



#: Environment variable of the test-only per-trial delay: every trial sleeps this long
#: (seconds) before it proposes its configuration, so that a test can kill a worker
#: mid-trial deterministically.  Never set it in a real study.
TRIAL_DELAY_ENV = "PLACEMENT_TEST_TRIAL_DELAY_S"


class Heartbeat:
    """Record a trial's heartbeat every ``interval`` s in a thread (RDB storage only)."""

    def __init__(self, storage: Any, trial_id: int, interval: float | None) -> None:
        self.storage, self.trial_id, self.interval = storage, trial_id, interval
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> "Heartbeat":
        if self.interval:
            self.storage.record_heartbeat(self.trial_id)
            self._thread = threading.Thread(target=self._run, name=f"heartbeat-{self.trial_id}", daemon=True)
            self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            with contextlib.suppress(Exception):  # a missed beat is not fatal; the next one may pass
                self.storage.record_heartbeat(self.trial_id)

    def __exit__(self, *_exc: Any) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()



class Best:
    """Running best feasible combined MRE, for the progress bar.

    Parameters
    ----------
    trials : iterable of FrozenTrial
        Trials already finished (a resumed study).
    """

    def __init__(self, trials: Iterable[FrozenTrial] = ()) -> None:
        self.mre: float | None = None
        self.cost = float("nan")
        for t in trials:
            self.update(t)

    def update(self, trial: FrozenTrial) -> None:
        """Take ``trial`` into account (anything but a feasible COMPLETE trial is ignored)."""
        if trial.state != TrialState.COMPLETE or not trial.user_attrs.get(ATTR_FEASIBLE):
            return
        m = trial.user_attrs.get("mre")
        if m is not None and (self.mre is None or m < self.mre):
            self.mre, self.cost = float(m), float(trial.user_attrs.get(ATTR_COST, float("nan")))

    def text(self) -> str:
        """``best mre 1.23 % @ 85 €`` or ``no feasible trial yet``."""
        return "no feasible trial yet" if self.mre is None else f"best mre {self.mre:.2f} % @ {self.cost:.0f} €"




@dataclass
class EngineJob:
    """Everything one engine run needs (picklable for a spawned worker process).

    Attributes
    ----------
    spec : StorageSpec
    config : StudyConfig
    objective : Objective
    serial : int
        The worker's serial number in the study (:func:`placement.seeds.worker_seed`).
    options : WorkerOptions
    exclusive : bool
        This engine is the study's only writer (one worker, a local file or
        memory): it counts the budget itself, its cache is complete, and a
        journal file is written once per trial.
    progress : bool
        Draw a progress bar (the in-process engine; the supervisor draws one for
        worker processes).
    storage : optuna storage, optional
        The launcher's handle, reused in-process (never sent to a child).
    """

    spec: StorageSpec
    config: StudyConfig
    objective: Objective
    serial: int
    options: WorkerOptions
    exclusive: bool = False
    progress: bool = False
    storage: Any = None

    def __getstate__(self) -> dict[str, Any]:  # a live storage handle does not cross processes
        return {**self.__dict__, "storage": None}




@dataclass
class EngineStats:
    """What one engine run did, or how it failed (sent back by a worker process)."""

    serial: int
    n_run: int = 0
    n_waited: int = 0
    error: str | None = None
    error_type: str | None = None
    user_error: bool = False
    fault: bool = False



def _owner(serial: int) -> str:
    return f"{socket.gethostname()}:{os.getpid()}:{serial}"



def _one_blas_thread() -> contextlib.ExitStack:
    """Limit BLAS to one thread for the trial loop (undone by ``close()``).

    The evaluator's least-squares problems are small (tens of neurons): more
    BLAS threads cost more in synchronisation than they gain, and N workers with
    full-width pools oversubscribe the cores (``docs/performance.md``, "Outer loop (search)").
    """
    stack = contextlib.ExitStack()
    if threadpool_limits is not None:
        stack.enter_context(threadpool_limits(limits=1, user_api="blas"))
    return stack



def work(job: EngineJob) -> EngineStats:
    """The search engine: run trials of the study until ``n_trials`` have finished.

    The one trial loop of ``placement``, run in the launching process for one
    worker and in each worker process for several (:mod:`placement.search.workers`).
    A trial is asked for under the study lock against the budget (finished plus
    running trials), its configuration proposed and answered from the cache or
    evaluated, and its answer written and told; only then is it finished.

    Faults
        A storage call that fails raises :class:`~placement.errors.StorageFault`
        naming the cause; the trial is not finished (left RUNNING for the
        recovery of lost trials, or, on a batched journal, never written) and
        its answer is dropped from the cache, so a rerun evaluates the set again.
        An interrupt (Ctrl-C) leaves the trial the same way.

    Parameters
    ----------
    job : EngineJob

    Returns
    -------
    EngineStats
    """
    config, spec, options = job.config, job.spec, job.options
    n_target = config.search.n_trials
    heartbeat = options.heartbeat_interval if spec.kind == "rdb" else None
    try:
        storage = (
            job.storage
            if job.storage is not None and spec.kind != "rdb"
            else open_storage(spec, heartbeat_interval=heartbeat, grace_period=options.grace_period, max_retry=options.max_retry, exclusive=job.exclusive)
        )
        sampler = make_sampler(
            config.search.sampler,
            seed=worker_seed(config.seed, job.serial),
            n_trials=n_target,
            population_size=config.search.population_size,
            space=job.objective.space,
            catalog=job.objective.catalog,
        )
        study = optuna.load_study(study_name=config.name, storage=storage, sampler=sampler)
        trials = study.get_trials(deepcopy=False)
    except PlacementError:
        raise
    except Exception as exc:
        raise storage_fault(exc, spec) from exc
    lock = StudyLock(spec, name=f"study:{config.name}")
    objective = job.objective
    objective.cache.prime_counted(trials)
    cache: SharedAnswerCache | None = None
    if not job.exclusive:
        cache = SharedAnswerCache(
            objective.cache.answers(), study=study, lock=lock, poll_s=options.poll_s, on_wait=(lambda: fail_stale(study)) if heartbeat else None
        )
        objective.cache = cache
    counted = counted_trials(trials)
    n_done = len(counted)
    best = Best(counted)
    owner = _owner(job.serial)
    stats = EngineStats(job.serial)
    delay = float(os.environ.get(TRIAL_DELAY_ENV, "0") or 0)
    bar = None
    blas = _one_blas_thread()
    if job.progress:
        from tqdm.auto import tqdm  # lazy: a worker process without a bar never pays for it

        bar = tqdm(total=max(0, n_target - n_done), desc=config.name, unit="trial", dynamic_ncols=True, leave=True)
        bar.set_postfix_str(best.text(), refresh=False)
    try:
        while True:
            trial: optuna.Trial | None = None
            key: str | None = None
            stage = "storage"
            try:
                if job.exclusive:
                    if n_done >= n_target:
                        break
                    trial = _ask(study)
                    compat.set_trial_system_attr(storage, trial, ATTR_WORKER, owner)
                else:
                    if heartbeat:
                        fail_stale(study)
                    with lock:
                        trials = study.get_trials(deepcopy=False)
                        n_done = len(counted_trials(trials))
                        if n_done >= n_target:
                            break
                        if n_done + sum(t.state == TrialState.RUNNING for t in trials) < n_target:
                            trial = _ask(study)
                            compat.set_trial_system_attr(storage, trial, ATTR_WORKER, owner)
                    if trial is None:
                        # The rest of the budget is running elsewhere; one of those trials may
                        # still be lost and retried, so wait rather than leave.
                        time.sleep(options.poll_s)
                        continue
                with Heartbeat(storage, compat.trial_id(trial), heartbeat):
                    if delay > 0:
                        time.sleep(delay)
                    sensor_set = objective.space.suggest(trial)
                    key = sensor_set.key
                    cached = objective.cache.claim(key, trial)  # shared: claims the key, or waits for its owner
                    stage = "evaluation"
                    answer, attrs = objective.resolve(sensor_set, trial.number, cached)
                    stage = "storage"
                    frozen = objective.record(trial, answer, attrs)
                    flush(storage)
            except BaseException as exc:
                if trial is not None:
                    objective.forget(key, trial.number)
                discard_pending(storage)
                if stage == "storage" and isinstance(exc, Exception) and not isinstance(exc, PlacementError):
                    raise storage_fault(exc, spec) from exc
                raise
            stats.n_run += 1
            n_done += 1
            best.update(frozen)
            if bar is not None:
                bar.set_postfix_str(best.text(), refresh=False)
                bar.update(1)
    finally:
        blas.close()
        if bar is not None:
            bar.close()
        lock.close()
        if cache is not None:
            stats.n_waited = cache.n_waited
            objective.cache = AnswerCache(cache.answers())
        if spec.kind == "rdb":
            storage.remove_session()
    return stats



def _ask(study: optuna.Study) -> optuna.Trial:
    with warnings.catch_warnings():
        # optuna warns that heartbeats are meant for Study.optimize; the engine records
        # them itself (_Heartbeat) and fails stale trials.
        warnings.filterwarnings("ignore", message="Heartbeat of storage", category=UserWarning)
        return study.ask()
