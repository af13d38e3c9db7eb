"""The search session: create or resume the study, recover lost trials, run the engine, count.

:func:`run_search` runs :func:`placement.search.engine.work` in this process for
one worker, or under :func:`placement.search.workers.supervise` for several;
:func:`open_stored_study` opens a stored study for its reports only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import optuna

from ..columns import ATTR_DUPLICATE, ATTR_KEY
from ..config import StudyConfig
from ..errors import ConfigError, PlacementError
from ..sensors import SensorSet
from ..storage import SessionLock, StorageSpec, StudyLock, discard_pending, fail_lost_trials, flush, open_storage, retried_numbers, storage_fault
from .engine import EngineJob, WorkerOptions, work
from .objective import Objective, counted_trials
from .space import SearchSpace
from .study import claim_serials, local_owner_dead, open_study, prepare_study
from .workers import supervise

__all__ = ["SearchOutcome", "run_search", "open_stored_study"]


@dataclass
class SearchOutcome:
    """What :func:`run_search` did; the counts are read from the storage, as the reports read them.

    Attributes
    ----------
    study : optuna.Study
    storage_url : str
        Password masked.
    created : bool
    n_before, n_run : int
        Finished trials before this run, and finished by it.
    n_evaluated, n_duplicates : int
        Of this run's finished trials: those that evaluated their set, and those
        answered from the cache (``duplicate_of``).
    n_lost : int
        Trials of this or an earlier run that were lost (worker killed, run
        interrupted, storage fault) and are retried.
    seconds : float
    enqueued : list of str
    notes : list of str
        What the run should tell its user (a worker that died).
    """

    study: optuna.Study
    storage_url: str
    created: bool
    n_before: int
    n_run: int
    n_evaluated: int
    n_duplicates: int
    seconds: float
    enqueued: list[str] = field(default_factory=list)
    n_lost: int = 0
    notes: list[str] = field(default_factory=list)



def run_search(
    config: StudyConfig,
    objective: Objective,
    *,
    spec: StorageSpec,
    storage: optuna.storages.BaseStorage | None = None,
    options: WorkerOptions | None = None,
    baselines: Mapping[str, SensorSet],
    sparse: Sequence[SensorSet] = (),
    fresh: bool = False,
    progress: bool = True,
    study_attrs: Mapping[str, Any] | None = None,
) -> SearchOutcome:
    """Create or resume the study and run the engine until it has ``config.search.n_trials`` trials.

    One worker runs :func:`work` in this process; several run it in worker
    processes started and supervised by :func:`placement.search.workers.supervise`.
    On a new study the baselines and then the sparse layouts are enqueued first
    (each once); a resumed study runs only the missing trials, with the cache
    primed from the stored ones, after failing and re-enqueueing the trials of
    runs that died.

    Parameters
    ----------
    config : StudyConfig
    objective : Objective
    spec : StorageSpec
        Where the study lives (:func:`placement.storage.resolve`).
    storage : optuna storage, optional
        An open handle on ``spec`` (e.g. a test's in-memory storage); default: opened here.
    options : WorkerOptions, optional
        Default: one worker.
    baselines, sparse
        Enqueued once, when the study is created.
    fresh : bool
        Delete a stored study of the same name first.
    progress : bool
        A progress bar on stderr with the best feasible error so far.
    study_attrs : mapping, optional
        Study user attributes of a new study (JSON-safe values).

    Raises
    ------
    ConfigError
        Several workers on a storage that cannot take them, another run holding
        the file, a stored study that does not match.
    StorageFault
        The storage failed (disk full, permission, database gone).
    PlacementError, RuntimeError
        A worker failed: its message, the other workers stopped.
    """
    options = options or WorkerOptions()
    if options.workers > 1 and not spec.parallel:
        raise ConfigError(f"--workers {options.workers}: storage {spec.display} is not shared between processes; use a journal file or PostgreSQL")
    exclusive = options.workers == 1 and spec.kind != "rdb"
    t0 = time.perf_counter()
    notes: list[str] = []
    with SessionLock(spec):
        if storage is None:
            storage = open_storage(spec, exclusive=exclusive)
        lock = StudyLock(spec, name=f"study:{config.name}")
        try:
            try:
                study, created, enqueued = prepare_study(config, objective.space, storage, lock, baselines=baselines, sparse=sparse, fresh=fresh, study_attrs=study_attrs)
                # Trials of runs that died: on a local file every RUNNING trial (this
                # run holds the session lock); on RDB those of dead local processes
                # (other machines' lost trials are found by their heartbeats).
                is_lost = (lambda _t: True) if spec.local_file or spec.kind == "memory" else local_owner_dead
                with lock:
                    fail_lost_trials(study, is_lost=is_lost, max_retry=options.max_retry)
                before = study.get_trials(deepcopy=False)
                counted_before = {t.number for t in counted_trials(before)}
                serials = claim_serials(study, lock, 1 if options.workers == 1 else options.workers) if len(counted_before) < config.search.n_trials else []
                flush(storage)
            except PlacementError:
                raise
            except Exception as exc:
                discard_pending(storage)
                raise storage_fault(exc, spec) from exc
            if serials and options.workers == 1:
                lock.close()
                work(EngineJob(spec, config, objective, serials[0], options, exclusive=exclusive, progress=progress, storage=storage))
            elif serials:
                lock.close()
                notes += supervise(config, objective, study, spec, options, serials=serials, progress=progress, n_before=len(counted_before))
        finally:
            lock.close()
        try:
            study = optuna.load_study(study_name=config.name, storage=storage)
            after = study.get_trials(deepcopy=False)
        except Exception as exc:
            raise storage_fault(exc, spec) from exc
    new = [t for t in counted_trials(after) if t.number not in counted_before]
    return SearchOutcome(
        study=study,
        storage_url=spec.display,
        created=created,
        n_before=len(counted_before),
        n_run=len(new),
        n_evaluated=sum(1 for t in new if ATTR_DUPLICATE not in t.user_attrs and len(t.user_attrs.get(ATTR_KEY, "")) > 0),
        n_duplicates=sum(1 for t in new if ATTR_DUPLICATE in t.user_attrs),
        seconds=time.perf_counter() - t0,
        enqueued=enqueued,
        n_lost=len(retried_numbers(after)),
        notes=notes,
    )



def open_stored_study(config: StudyConfig, space: SearchSpace, spec: StorageSpec) -> SearchOutcome:
    """The stored study of ``config``, for its reports only (``--report-only``): nothing runs.

    Raises
    ------
    ConfigError
        A memory storage, no storage file, no study of the config's name in the
        storage, or one made from a study file that scores configurations
        differently.
    """
    if spec.kind == "memory":
        raise ConfigError("--report-only: a memory storage keeps nothing to report; give the --storage the study was run with")
    if spec.local_file and spec.path is not None and not spec.path.exists():
        # Opening it would create an empty storage file as a side effect.
        raise ConfigError(f"--report-only: no study storage at {spec.display}; run the study first, or give the --storage it was run with")
    storage = open_storage(spec)
    names = optuna.get_all_study_names(storage)
    if config.name not in names:
        raise ConfigError(
            f"--report-only: no study named {config.name!r} in {spec.display} (it has {', '.join(map(repr, names)) or 'none'}); run the study first or check --storage"
        )
    study, _ = open_study(config, space, storage, sampler=optuna.samplers.RandomSampler(seed=0), fresh=False)
    n = len(counted_trials(study.get_trials(deepcopy=False)))
    return SearchOutcome(study=study, storage_url=spec.display, created=False, n_before=n, n_run=0, n_evaluated=0, n_duplicates=0, seconds=0.0)
