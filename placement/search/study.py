"""One study in its storage: open or create it, check it matches, claim worker serials, recover lost trials.

A study may be resumed only from a study file that scores configurations the
same way (:func:`config_fingerprint`); a new one gets the baselines and the
sparse layouts enqueued first (:func:`prepare_study`).  The trials of runs that
died are found here (:func:`local_owner_dead`, :func:`fail_stale`) and failed
and retried by :func:`placement.storage.fail_lost_trials`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import socket
import warnings
from typing import Any, Mapping, Sequence

import optuna
import pandas as pd
from optuna.trial import FrozenTrial

from .. import optuna_compat as compat
from ..columns import ATTR_ENQUEUED
from ..config import StudyConfig
from ..errors import ConfigError
from ..seeds import worker_seed
from ..sensors import Placement, SensorCatalog, SensorSet
from ..storage import ATTR_WORKER, StudyLock, pid_alive
from .objective import json_safe
from .space import SearchSpace

__all__ = [
    "config_fingerprint",
    "open_study",
    "prepare_study",
    "sparse_layouts",
    "claim_serials",
    "local_owner_dead",
    "fail_stale",
]

_ATTR_SERIALS = "placement:n_workers"  # study system attribute: workers ever started


def config_fingerprint(config: StudyConfig, space: SearchSpace) -> str:
    """Hash of everything that changes what a configuration scores.

    A study may be resumed only with the same fingerprint (``robustness`` only changes
    the reports): the same data, seed,
    sensitivity, catalog, estimator, evaluation, targets, objectives, constraints
    and sensor space.  The sampler, trial count, storage, fitting threads and
    reports may change.
    """
    relevant = config.model_dump(
        exclude={
            "search": {"n_trials", "sampler", "population_size", "storage", "n_sparse"},
            "evaluation": {"threads"},
            "report": True,
            "description": True,
            "baselines": True,
            "robustness": True,
        }
    )
    # Keys added with several tires of one's own, left out at their defaults so that a
    # study stored before them keeps its fingerprint (and resumes).
    if relevant["evaluation"].get("validation") == {"by": None, "hold_out": None}:
        del relevant["evaluation"]["validation"]
    if relevant["sensitivity"].get("tire", 0) is None:
        del relevant["sensitivity"]["tire"]
    # A study file without data.tires and one writing its default out are the same tires, so
    # they get one fingerprint.  Each takes the form its usual study files were stored with: a
    # model study the default line written out (studies/default.yaml), a dataset study no key.
    default = config.data.default_tires()
    written = default if isinstance(default, str) else default.model_dump()
    if config.data.source == "dataset":
        if relevant["data"].get("tires") == written:
            relevant["data"]["tires"] = None
    elif relevant["data"].get("tires") is None:
        relevant["data"]["tires"] = written
    text = json.dumps({"config": relevant, "space": space.signature()}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def open_study(
    config: StudyConfig,
    space: SearchSpace,
    storage: optuna.storages.BaseStorage,
    *,
    sampler: optuna.samplers.BaseSampler,
    fresh: bool = False,
) -> tuple[optuna.Study, bool]:
    """Create the study, or load it to resume; returns ``(study, created)``.

    Raises
    ------
    ConfigError
        The stored study has other objectives or was made from a study file that
        scores configurations differently (see :func:`config_fingerprint`).
    """
    name = config.name
    names = [s.study_name for s in optuna.study.get_all_study_summaries(storage)] if not isinstance(storage, optuna.storages.InMemoryStorage) else []
    if name in names and fresh:
        optuna.delete_study(study_name=name, storage=storage)
        names.remove(name)
    fingerprint = config_fingerprint(config, space)
    metric_names = config.metric_names()
    if name in names:
        study = optuna.load_study(study_name=name, storage=storage, sampler=sampler)
        stored = study.user_attrs.get("fingerprint")
        if study.metric_names != metric_names or stored != fingerprint:
            what = "objectives" if study.metric_names != metric_names else "settings that change the scores"
            raise ConfigError(
                f"search: study {name!r} in the storage was created with different {what}; "
                "rerun with --fresh to start over, or give the study another name"
            )
        return study, False
    study = optuna.create_study(study_name=name, storage=storage, sampler=sampler, directions=["minimize"] * len(metric_names))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        study.set_metric_names(metric_names)  # the dashboard labels its axes with these
    study.set_user_attr("fingerprint", fingerprint)
    study.set_user_attr("targets", list(config.targets))
    study.set_user_attr("description", config.description)
    return study, True


def sparse_layouts(
    indices: pd.DataFrame | None,
    space: SearchSpace,
    catalog: SensorCatalog,
    *,
    driving_inputs: Mapping[str, Sequence[str]],
    targets: Sequence[str],
    n: int,
) -> list[SensorSet]:
    """Single sensors on the most sensitive channels, plus their union per target.

    Channels are ranked per target by the largest first-order index any of their
    features reaches for the target's driving inputs; targets take turns so each
    force gets its best channels.  Without indices the cheapest single sensors
    of the space are used.

    Returns
    -------
    list of SensorSet
        At most ``n`` distinct sets, each inside ``space``.
    """
    if n <= 0:
        return []

    def single(position: str, response: str) -> SensorSet | None:
        t = catalog.type_of_response(response).name
        if (position, t) not in space.cells:
            return None
        axis = response[-1]
        allowed = [a for a in space.axes[t] if axis in a]
        if not allowed:
            return None
        return SensorSet((Placement(position, t, tuple(int(c) for c in min(allowed, key=len)), 1),))

    out: dict[str, SensorSet] = {}
    if indices is not None and len(indices):
        parts = indices.index.to_series().str.split(".", n=2, expand=True)
        ranked: list[list[tuple[str, str]]] = []
        for force in targets:
            cols = [c for c in driving_inputs.get(force, ()) if c in indices.columns]
            if not cols:
                continue
            score = indices[cols].max(axis=1).fillna(-1.0)
            by_channel = score.groupby([parts[0].to_numpy(), parts[1].to_numpy()]).max().sort_values(ascending=False, kind="stable")
            ranked.append([ch for ch in by_channel.index if single(*ch) is not None])
        firsts = []
        for rank in itertools.count():
            if len(out) >= n or all(rank >= len(r) for r in ranked):
                break
            for r in ranked:
                if rank < len(r):
                    s = single(*r[rank])
                    if s is not None and s.key not in out and len(out) < n:
                        out[s.key] = s
                        if rank == 0:
                            firsts.append(s)
        if len(firsts) > 1 and len(out) < n + 1:
            merged: dict[tuple[str, str], Placement] = {}
            for s in firsts:
                for pl in s:
                    key = (pl.position, pl.sensor)
                    old = merged.get(key)
                    axes = tuple(sorted(set(pl.axes) | set(old.axes if old else ())))
                    merged[key] = Placement(pl.position, pl.sensor, axes, 1)
            union = SensorSet(tuple(merged.values()))
            if all("".join(map(str, p.axes)) in space.axes[p.sensor] for p in union):
                out.setdefault(union.key, union)
    if not out:
        singles = [SensorSet((Placement(p, t, tuple(int(c) for c in min(space.axes[t], key=len)), 1),)) for p, t in space.cells]
        for s in sorted(singles, key=lambda s: (s.cost(catalog), s.key))[:n]:
            out[s.key] = s
    return list(out.values())



def claim_serials(study: optuna.Study, lock: StudyLock, n: int) -> list[int]:
    """``n`` worker serials never used by this study (on any machine)."""
    with lock:
        first = int(compat.study_system_attrs(study).get(_ATTR_SERIALS, 0))
        compat.set_study_system_attr(study, _ATTR_SERIALS, first + n)
    return list(range(first, first + n))


def prepare_study(
    config: StudyConfig,
    space: SearchSpace,
    storage: optuna.storages.BaseStorage,
    lock: StudyLock,
    *,
    baselines: Mapping[str, SensorSet],
    sparse: Sequence[SensorSet],
    fresh: bool,
    study_attrs: Mapping[str, Any] | None = None,
) -> tuple[optuna.Study, bool, list[str]]:
    """Create the study with its enqueued baselines and sparse layouts, or load it; once, under the lock.

    ``study_attrs`` are stored as study user attributes of a new study (what the
    reports of a ``--report-only`` run read instead of rebuilding the data).

    Returns
    -------
    study, created, enqueued
        ``enqueued`` names the sets put in the queue (each distinct set once).
    """
    # The creator's sampler only stores the study; the engines propose with their own.
    sampler = optuna.samplers.RandomSampler(seed=worker_seed(config.seed, 0))
    enqueued: list[str] = []
    with lock:
        study, created = open_study(config, space, storage, sampler=sampler, fresh=fresh)
        if created:
            names = [n for n, on in (("budget", config.search.budget is not None), ("max_mre", config.search.max_mre is not None)) if on]
            study.set_user_attr("constraint_names", names)
            for k, v in (study_attrs or {}).items():
                study.set_user_attr(k, json_safe(v))
            seen: set[str] = set()
            for name, s in list(baselines.items()) + [(f"sparse_{i + 1}", s) for i, s in enumerate(sparse)]:
                if s.key in seen:
                    continue
                seen.add(s.key)
                study.enqueue_trial(space.encode(s), user_attrs={ATTR_ENQUEUED: name})
                enqueued.append(name)
    return study, created, enqueued




def local_owner_dead(t: FrozenTrial) -> bool:
    """A RUNNING trial whose worker ran on this machine and no longer exists."""
    owner = t.system_attrs.get(ATTR_WORKER)
    if not isinstance(owner, str) or owner.count(":") < 2:
        return False
    host, pid, _serial = owner.rsplit(":", 2)
    return host == socket.gethostname() and pid.isdigit() and int(pid) != os.getpid() and not pid_alive(int(pid))



def fail_stale(study: optuna.Study) -> None:
    """Fail the running trials whose heartbeat stopped (RDB storage), retrying their parameters."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)
