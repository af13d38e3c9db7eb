"""The outer loop: an optuna multi-objective study over sensor sets.

Encoding
    A *flat* space that every trial sees in full, so NSGA-II's crossover and TPE's
    density models work on the same parameters in every trial: for each allowed
    (position, type) cell an integer ``n_<position>_<type>`` in ``[0, max_count]``
    and a categorical ``axes_<position>_<type>`` over the allowed non-empty axis
    subsets (``"1"``, ``"13"``, …).  A cell with count 0 ignores its axes, so
    several parameter vectors decode to one sensor set; :class:`Objective`
    answers such duplicates from a cache keyed by the set's ``config_key``.

Objectives
    ``cost`` (euro) and ``mre`` (the mean of the targets' test MREs), or cost and
    one ``mre_<F>`` per target (``search.objectives: per_force``); all minimised.

Constraints
    ``budget`` (``cost − budget ≤ 0``) and ``max_mre`` (``mre − max_mre ≤ 0``), set
    with ``trial.set_constraint`` (optuna ≥ 5) and mirrored in a ``feasible`` user
    attribute, because optuna-dashboard 0.21 reads only the old constraint format.

Undefined errors
    A sensor set whose error is NaN for some target (no usable feature) and the
    empty set are reported to optuna as a *failed* trial (objective values NaN),
    with all user attributes set: samplers then ignore it rather than learn from
    a made-up penalty value, and the reports list it as ``state = FAIL``,
    ``feasible = False``.

The engine
    :func:`work` is the one trial loop (ask under the study lock against the
    budget, propose, answer from the cache or evaluate, write, tell), run in
    this process for one worker and in every worker process for several
    (``placement.workers``); :func:`run_search` is the session around it
    (create or resume, enqueue, recover lost trials, count).  Where the study
    lives and how it is opened is ``placement.storage``'s business; the engine
    only asks it to flush after each trial (a batched journal) and turns a
    failed storage call into a one-line :class:`~placement.errors.StorageFault`.
    The objective is a top-level, picklable class and its cache can be rebuilt
    from any storage's trials (:meth:`Objective.prime`), so parallel workers
    share it.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import itertools
import json
import math
import os
import socket
import threading
import time
import warnings
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator, Mapping, Sequence

import numpy as np
import optuna
import pandas as pd
from optuna.distributions import CategoricalDistribution, IntDistribution
from optuna.trial import FrozenTrial, TrialState

try:  # Study.tell without the deep copy of the trial it returns (see _tell)
    from optuna.study._tell import _tell_with_warning
except ImportError:  # pragma: no cover - an optuna that moved it: tell as usual
    _tell_with_warning = None

from .config import SpaceConfig, StudyConfig
from .errors import ConfigError, PlacementError
from .robustness import SEARCH_VALUES
from .seeds import worker_seed
from .sensors import Placement, SensorCatalog, SensorSet
from .storage import (
    ATTR_CLAIM,
    ATTR_WORKER,
    DEFAULT_HEARTBEAT_S,
    SessionLock,
    StorageSpec,
    StudyLock,
    discard_pending,
    fail_lost_trials,
    flush,
    open_storage,
    retried_numbers,
    storage_fault,
)

__all__ = [
    "SearchSpace",
    "Objective",
    "make_sampler",
    "open_study",
    "sparse_layouts",
    "finished_trials",
    "run_search",
    "work",
    "prepare_study",
    "open_stored_study",
    "WorkerOptions",
    "EngineJob",
    "EngineStats",
    "SearchOutcome",
    "Best",
    "counted_trials",
    "finished_count",
    "config_fingerprint",
    "TRIAL_DELAY_ENV",
]

#: User-attribute names (shared with the reports).
ATTR_KEY = "config_key"
ATTR_DESCRIPTION = "description"
ATTR_COST = "cost"
ATTR_FEASIBLE = "feasible"
ATTR_DUPLICATE = "duplicate_of"
ATTR_RESULT = "result"
ATTR_REASON = "reason"
ATTR_ENQUEUED = "enqueued_as"
#: Attributes that describe one trial rather than its configuration's answer: a
#: duplicate of a cached answer must not inherit them (a resumed study would
#: otherwise mark sampler repeats of a baseline as that baseline).
_TRIAL_OWN_ATTRS: frozenset[str] = frozenset({ATTR_DUPLICATE, ATTR_ENQUEUED})
#: Top-level user attributes copied from the evaluation for optuna-dashboard.
VALIDATION_ATTRS = ("mre_pool_lo", "mre_pool_hi", "mre_pool_sd", "mre_validation", "mre_validation_lo", "mre_validation_hi")
#: Robustness attributes copied likewise (placement.robustness).
ROBUSTNESS_ATTRS = ("update_hz", "mre_one_lost", "mre_one_lost_pool")


# ----------------------------------------------------------------------- the space


@dataclass(frozen=True)
class SearchSpace:
    """The flat encoding of a sensor space.

    Parameters
    ----------
    cells : tuple of (position, type)
        The (position, sensor type) pairs a configuration may fill, vocabulary order.
    max_count : mapping position → int
        Largest count per position (>= 1 for every position in ``cells``).
    axes : mapping type → tuple of str
        Allowed axis subsets per type, as strings such as ``"13"``.
    """

    cells: tuple[tuple[str, str], ...]
    max_count: Mapping[str, int]
    axes: Mapping[str, tuple[str, ...]]

    @classmethod
    def from_config(cls, space: SpaceConfig) -> "SearchSpace":
        cells = tuple(space.cells())
        return cls(
            cells=cells,
            max_count={p: space.count_limit(p) for p, _ in cells},
            axes={t: tuple(space.axis_options(t)) for _, t in cells},
        )

    # names -------------------------------------------------------------------
    @staticmethod
    def count_name(position: str, sensor: str) -> str:
        return f"n_{position}_{sensor}"

    @staticmethod
    def axes_name(position: str, sensor: str) -> str:
        return f"axes_{position}_{sensor}"

    def distributions(self) -> dict[str, Any]:
        """optuna distributions of every parameter, in suggestion order."""
        out: dict[str, Any] = {}
        for p, t in self.cells:
            out[self.count_name(p, t)] = IntDistribution(0, self.max_count[p])
            out[self.axes_name(p, t)] = CategoricalDistribution(list(self.axes[t]))
        return out

    def signature(self) -> str:
        """A stable text of the encoding; a resumed study must have the same one."""
        return json.dumps({k: repr(v) for k, v in self.distributions().items()}, sort_keys=True)

    def channels(self, catalog: SensorCatalog) -> list[tuple[str, str, int]]:
        """(position, response, largest count) of every channel a set of this space can read."""
        most: dict[tuple[str, str], int] = {}
        for p, t in self.cells:
            if self.max_count[p] < 1:
                continue
            for axes in self.axes[t]:
                for r in Placement(p, t, tuple(int(a) for a in axes), self.max_count[p]).responses(catalog):
                    most[(p, r)] = max(most.get((p, r), 0), self.max_count[p])
        return [(p, r, c) for (p, r), c in most.items()]

    # coding ------------------------------------------------------------------
    def decode(self, params: Mapping[str, Any]) -> SensorSet:
        """The sensor set of a parameter vector (cells with count 0 are empty)."""
        placements = []
        for p, t in self.cells:
            n = int(params[self.count_name(p, t)])
            if n > 0:
                placements.append(Placement(p, t, tuple(int(a) for a in str(params[self.axes_name(p, t)])), n))
        return SensorSet(tuple(placements))

    def encode(self, sensor_set: SensorSet) -> dict[str, Any]:
        """A parameter vector that decodes to ``sensor_set`` (for ``enqueue_trial``).

        Raises
        ------
        ConfigError
            A placement outside the space (position/type not allowed, axes not
            allowed, count above the limit).
        """
        params: dict[str, Any] = {}
        for p, t in self.cells:
            params[self.count_name(p, t)] = 0
            params[self.axes_name(p, t)] = self.axes[t][-1]
        for pl in sensor_set:
            axes = "".join(map(str, pl.axes))
            if (pl.position, pl.sensor) not in self.cells:
                raise ConfigError(f"{pl.position}: {pl.sensor} is not in the search space; allow it in space.positions/space.types")
            if axes not in self.axes[pl.sensor]:
                raise ConfigError(f"{pl.position}: axes {axes} of {pl.sensor} are not allowed; add them to space.axes.{pl.sensor}")
            if pl.count > self.max_count[pl.position]:
                raise ConfigError(f"{pl.position}: count {pl.count} exceeds space.max_count {self.max_count[pl.position]}")
            params[self.count_name(pl.position, pl.sensor)] = pl.count
            params[self.axes_name(pl.position, pl.sensor)] = axes
        return params

    def suggest(self, trial: optuna.Trial) -> SensorSet:
        """Ask the trial for every parameter (all of them, always) and decode."""
        params: dict[str, Any] = {}
        for p, t in self.cells:
            params[self.count_name(p, t)] = trial.suggest_int(self.count_name(p, t), 0, self.max_count[p])
            params[self.axes_name(p, t)] = trial.suggest_categorical(self.axes_name(p, t), list(self.axes[t]))
        return self.decode(params)

    # size ----------------------------------------------------------------------
    def n_configurations(self) -> int:
        """Number of distinct sensor sets, the empty one included."""
        return math.prod(1 + self.max_count[p] * len(self.axes[t]) for p, t in self.cells)

    def enumerate(self, *, limit: int = 2_000_000) -> Iterator[SensorSet]:
        """Every distinct non-empty sensor set (for exhaustive references).

        Raises
        ------
        ConfigError
            More than ``limit`` configurations.
        """
        total = self.n_configurations()
        if total > limit:
            raise ConfigError(f"space: {total} configurations, more than the {limit} that may be enumerated; shrink the space")
        options = []
        for p, t in self.cells:
            cell = [None] + [Placement(p, t, tuple(int(a) for a in ax), n) for n in range(1, self.max_count[p] + 1) for ax in self.axes[t]]
            options.append(cell)
        for combo in itertools.product(*options):
            placements = tuple(c for c in combo if c is not None)
            if placements:
                yield SensorSet(placements)


# -------------------------------------------------------------------- the objective


def _clean(value: Any) -> Any:
    """JSON-safe copy: NaN/inf → None, numpy scalars → Python, tuples → lists."""
    kind = type(value)
    # Most leaves of a trial's result are plain floats, ints and strings: answered before the
    # isinstance checks against abstract classes (Mapping), which cost more than the rest.
    if kind is float:
        return value if math.isfinite(value) else None
    if kind is str or kind is int or kind is bool:
        return value
    if isinstance(value, Mapping):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def _num(value: Any) -> float:
    return float("nan") if value is None else float(value)


@dataclass
class _Answer:
    number: int
    values: tuple[float, ...] | None
    constraints: dict[str, float]
    attrs: dict[str, Any]


class Objective:
    """Evaluate one trial's sensor set; picklable, cache rebuilt from storage.

    Parameters
    ----------
    evaluator : placement.evaluate.Evaluator
        Anything with ``evaluate(SensorSet) -> EvaluationResult``.
    space : SearchSpace
    catalog : SensorCatalog
        For costs and descriptions of sets the evaluator never sees (the empty set).
    metric_names : sequence of str
        ``["cost", "mre"]`` or ``["cost", "mre_Fx", ...]``.
    budget : float, optional
        Euro; constraint ``cost − budget ≤ 0``.
    max_mre : float, optional
        Constraint on the combined ``mre`` (in %): ``mre − max_mre ≤ 0``.
    extras : placement.robustness.SearchExtras, optional
        Adds ``update_hz`` and (when asked) the one-lost errors to every trial, and
        their constraints ``min_update_hz`` / ``max_mre_one_lost``.
    """

    def __init__(
        self,
        evaluator: Any,
        space: SearchSpace,
        catalog: SensorCatalog,
        *,
        metric_names: Sequence[str] = ("cost", "mre"),
        budget: float | None = None,
        max_mre: float | None = None,
        extras: Any = None,
    ) -> None:
        self.extras = extras  # placement.robustness.SearchExtras: update rate, one-lost fallbacks
        self.evaluator = evaluator
        self.space = space
        self.catalog = catalog
        self.metric_names = tuple(metric_names)
        self.budget = budget
        self.max_mre = max_mre
        self.cache: dict[str, _Answer] = {}
        self.n_evaluated = 0
        self.n_duplicates = 0

    # cache ----------------------------------------------------------------------
    def prime(self, trials: Iterable[FrozenTrial]) -> int:
        """Fill the cache from finished trials (a resumed or shared study); returns the count."""
        added = 0
        for t in sorted(trials, key=lambda t: t.number):
            key = t.user_attrs.get(ATTR_KEY)
            if key is None or ATTR_DUPLICATE in t.user_attrs or key in self.cache:
                continue
            if t.state not in (TrialState.COMPLETE, TrialState.FAIL):
                continue
            values = tuple(t.values) if t.state == TrialState.COMPLETE and t.values is not None else None
            attrs = {k: v for k, v in t.user_attrs.items() if k not in _TRIAL_OWN_ATTRS}
            self.cache[key] = _Answer(t.number, values, dict(t.constraints), attrs)
            added += 1
        return added

    # one trial -------------------------------------------------------------------
    def _answer(self, sensor_set: SensorSet, number: int) -> _Answer:
        cost = sensor_set.cost(self.catalog)
        attrs: dict[str, Any] = {ATTR_KEY: sensor_set.key, ATTR_DESCRIPTION: sensor_set.describe(self.catalog), ATTR_COST: cost}
        if len(sensor_set) == 0:
            attrs.update({ATTR_FEASIBLE: False, ATTR_REASON: "empty sensor set", "mre": None})
            return _Answer(number, None, self._constraints(cost, None), attrs)
        result = self.evaluator.evaluate(sensor_set)
        self.n_evaluated += 1
        metrics = {k: float(v) for k, v in result.metrics.items()}
        if self.extras is not None:
            metrics.update(self.extras.metrics(self.evaluator, sensor_set, result))
        # An objective may read another metric (mre_one_lost: the fallbacks' pool score).
        values = [float(result.cost)] + [metrics.get(SEARCH_VALUES.get(m, m), float("nan")) for m in self.metric_names[1:]]
        ok = all(math.isfinite(v) for v in values) and math.isfinite(metrics.get("mre", float("nan")))
        constraints = self._constraints(float(result.cost), metrics.get("mre"))
        if self.extras is not None:
            constraints.update(self.extras.constraints(metrics))
        attrs.update(
            {
                ATTR_COST: float(result.cost),
                "mre": _clean(metrics.get("mre")),
                # Beside the search's own score, for the dashboard: the validated error of the
                # same set (never an objective or a constraint: the search does not see it).
                **{k: _clean(metrics[k]) for k in VALIDATION_ATTRS if k in metrics},
                **{k: _clean(metrics[k]) for k in ROBUSTNESS_ATTRS if k in metrics},
                ATTR_FEASIBLE: bool(ok and all(c <= 0 for c in constraints.values())),
                ATTR_RESULT: _clean(
                    {
                        "metrics": metrics,
                        "features": {k: list(v) for k, v in result.features.items()},
                        "fallback": dict(result.fallback),
                        "warnings": dict(result.warnings),
                        "timings": dict(result.timings),
                    }
                ),
            }
        )
        if not ok:
            bad = [m for m, v in zip(self.metric_names, values) if not math.isfinite(v)] or ["mre"]
            attrs[ATTR_REASON] = f"undefined {bad[0]} (no usable feature for a target)"
        return _Answer(number, tuple(values) if ok else None, constraints, attrs)

    def _constraints(self, cost: float, mre: float | None) -> dict[str, float]:
        out: dict[str, float] = {}
        if self.budget is not None:
            out["budget"] = float(cost - self.budget)
        if self.max_mre is not None and mre is not None and math.isfinite(mre):
            out["max_mre"] = float(mre - self.max_mre)
        return out

    def evaluate_set(self, sensor_set: SensorSet) -> dict[str, Any]:
        """The user attributes a trial of ``sensor_set`` would get, without a trial (a report's baseline)."""
        return self._answer(sensor_set, -1).attrs

    def resolve(self, sensor_set: SensorSet, number: int, cached: _Answer | None) -> tuple[_Answer, dict[str, Any]]:
        """The answer of trial ``number`` and the attributes to write: the cached one, or a new evaluation.

        A new answer enters the cache at once (a later trial of the same set is
        a duplicate of this one); :meth:`forget` takes it out again if the
        trial does not finish.
        """
        if cached is not None:
            self.n_duplicates += 1
            return cached, {**cached.attrs, ATTR_DUPLICATE: cached.number}
        answer = self._answer(sensor_set, number)
        dict.__setitem__(self.cache, sensor_set.key, answer)
        return answer, answer.attrs

    def forget(self, key: str | None, number: int) -> None:
        """Drop the cached answer of trial ``number`` (its trial did not finish: a fault, an interrupt)."""
        if key is None:
            return
        hit = dict.get(self.cache, key)
        if hit is not None and hit.number == number:
            dict.pop(self.cache, key)

    def record(self, trial: optuna.Trial, answer: _Answer, attrs: Mapping[str, Any]) -> FrozenTrial:
        """Write the answer into ``trial`` and finish it; returns the finished trial.

        Besides optuna 5's named constraints, the constraint values are written
        as the ``constraints`` list optuna-dashboard 0.21 reads (module docstring).
        The returned trial may be the storage's own record (:func:`_tell`): read
        it, never modify it.
        """
        for k, v in attrs.items():
            trial.set_user_attr(k, v)
        for k, v in answer.constraints.items():
            trial.set_constraint(k, v)
        if answer.constraints:
            trial.storage.set_trial_system_attr(trial._trial_id, _OLD_CONSTRAINTS, _old_constraints(answer.constraints))  # noqa: SLF001
        if answer.values is None:
            # NaN-free FAIL: samplers ignore the trial (see the module docstring).
            return _tell(trial, None, TrialState.FAIL)
        return _tell(trial, list(answer.values), None)

    def __call__(self, trial: optuna.Trial) -> tuple[float, ...]:
        """An objective for ``study.optimize`` (the engine itself uses :meth:`resolve` and :meth:`record`)."""
        sensor_set = self.space.suggest(trial)
        answer, attrs = self.resolve(sensor_set, trial.number, self.cache.get(sensor_set.key))
        for k, v in attrs.items():
            trial.set_user_attr(k, v)
        for k, v in answer.constraints.items():
            trial.set_constraint(k, v)
        if answer.values is None:
            # NaN tells optuna to mark the trial FAIL (see the module docstring).
            return tuple(float("nan") for _ in self.metric_names)
        return answer.values


def _tell(trial: optuna.Trial, values: list[float] | None, state: TrialState | None) -> FrozenTrial:
    """``trial.study.tell(trial, values, state=state, skip_if_finished=True)`` without its copy.

    ``Study.tell`` returns a deep copy of the finished trial, and a trial's
    result attribute (metrics, features, timings) makes that copy cost more
    than the rest of writing it; the engine only reads the trial, so the
    storage's own record is returned instead.
    """
    study = trial.study
    if _tell_with_warning is None:
        return study.tell(trial, values, state=state, skip_if_finished=True)
    _tell_with_warning(study=study, trial=trial, value_or_values=values, state=state, skip_if_finished=True)
    return study._storage.get_trial(trial._trial_id)  # noqa: SLF001


# ------------------------------------------------------------------------ samplers


def default_population(n_trials: int) -> int:
    """NSGA-II population for a budget: about a tenth of it, within [8, 50].

    Small enough for ~10 generations within the budget (the bench shows fewer,
    larger generations lose to random search on short budgets), large enough to
    hold the front of a cost–error trade-off.
    """
    return int(min(50, max(8, n_trials // 10)))


def make_sampler(
    name: str,
    *,
    seed: int,
    n_trials: int,
    population_size: int | None = None,
    space: SearchSpace | None = None,
    catalog: SensorCatalog | None = None,
) -> optuna.samplers.BaseSampler:
    """A seeded sampler: ``nsga2`` (default), ``tpe``, ``random``, ``gp`` or ``local``.

    ``local`` is :class:`placement.moves.LocalSearchSampler` (greedy cost-efficiency
    path, then Pareto local search by sparse moves); it orders its moves by the
    costs of ``catalog`` and reads ``space`` from the study's trials when not given.

    Raises
    ------
    ConfigError
        Unknown name, or ``gp`` without PyTorch.
    """
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(population_size=population_size or default_population(n_trials), seed=seed)
    if name == "tpe":
        # multivariate TPE models the count/axes interactions; startup kept short
        # because the enqueued baselines and sparse layouts already seed it.
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, n_startup_trials=10)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "gp":
        try:
            import torch  # noqa: F401
        except ImportError:
            raise ConfigError("search.sampler: 'gp' needs PyTorch; pip install torch, or use nsga2/tpe/random") from None
        return optuna.samplers.GPSampler(seed=seed, n_startup_trials=10)
    if name == "local":
        from .moves import LocalSearchSampler

        return LocalSearchSampler(space, catalog, seed=seed)
    raise ConfigError(f"search.sampler: unknown {name!r}; use nsga2, tpe, random, gp or local")


# --------------------------------------------------------------------------- study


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
    text = json.dumps({"config": relevant, "space": space.signature()}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def finished_trials(study: optuna.Study) -> list[FrozenTrial]:
    """Trials that evaluated a configuration (complete, or failed with a reason)."""
    return [
        t
        for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.FAIL))
        if ATTR_KEY in t.user_attrs
    ]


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


# ------------------------------------------------------------------ the engine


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
_ATTR_SERIALS = "placement:n_workers"  # study system attribute: workers ever started
_OLD_CONSTRAINTS = "constraints"  # optuna-dashboard 0.21's place for constraint values
_CONSTRAINT_ORDER = ("budget", "max_mre")


def counted_trials(trials: Sequence[FrozenTrial]) -> list[FrozenTrial]:
    """The trials that use up the budget: COMPLETE, or FAIL with an evaluated configuration.

    A FAIL trial that was retried (its worker died, or the run stopped during
    it) does not count, even if it had set some attributes before.
    """
    retried = retried_numbers(trials)
    return [
        t
        for t in trials
        if t.state == TrialState.COMPLETE or (t.state == TrialState.FAIL and ATTR_KEY in t.user_attrs and t.number not in retried)
    ]


def finished_count(study: optuna.Study) -> int:
    """Finished trials of ``study`` in the sense of :func:`counted_trials`."""
    return len(counted_trials(study.get_trials(deepcopy=False)))


def _without_old_constraints(t: FrozenTrial) -> FrozenTrial:
    """A copy whose ``constraints`` are optuna 5's named ones only (no doubled list)."""
    if _OLD_CONSTRAINTS not in t.system_attrs:
        return t
    c = copy.copy(t)
    c.system_attrs = {k: v for k, v in t.system_attrs.items() if k != _OLD_CONSTRAINTS}
    return c


def _prime(objective: "Objective", trials: Sequence[FrozenTrial]) -> int:
    """Fill the cache from the counted trials only (a lost trial's partial answer is no answer)."""
    return objective.prime(_without_old_constraints(t) for t in counted_trials(trials))


class _SharedCache(dict):
    """``Objective.cache`` of a worker that shares the study with other processes.

    A miss refreshes the cache from the storage, then either claims the key for
    the current trial (returns None: evaluate it) or waits for the running trial
    that claimed it and returns its answer.
    """

    def __init__(self, data: Mapping[str, Any], *, objective: "Objective", study: optuna.Study, lock: StudyLock, poll_s: float, heartbeat: bool) -> None:
        super().__init__(data)
        self._objective = objective
        self._study = study
        self._lock = lock
        self._poll_s = poll_s
        self._heartbeat = heartbeat
        self._trial: optuna.Trial | None = None
        self.n_waited = 0

    def bind(self, trial: optuna.Trial | None) -> None:
        self._trial = trial

    def refresh(self) -> int:
        return _prime(self._objective, self._study.get_trials(deepcopy=False))

    def get(self, key: str, default: Any = None) -> Any:  # type: ignore[override]
        hit = super().get(key)
        if hit is not None or self._trial is None:
            return hit if hit is not None else default
        trial = self._trial
        while True:
            self.refresh()
            hit = super().get(key)
            if hit is not None:
                return hit
            with self._lock:
                holder = None
                for t in self._study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
                    if t._trial_id != trial._trial_id and t.system_attrs.get(ATTR_CLAIM) == key:  # noqa: SLF001
                        holder = t.number
                        break
                if holder is None:
                    trial.storage.set_trial_system_attr(trial._trial_id, ATTR_CLAIM, key)  # noqa: SLF001
                    return default
            # Another worker is evaluating this configuration: wait for its answer
            # (or for its trial to be lost, then claim the key ourselves).
            self.n_waited += 1
            storage = self._study._storage  # noqa: SLF001
            holder_id = storage.get_trial_id_from_study_id_trial_number(self._study._study_id, holder)  # noqa: SLF001
            while True:
                time.sleep(self._poll_s)
                if self._heartbeat:
                    _fail_stale(self._study)
                if storage.get_trial(holder_id).state != TrialState.RUNNING:
                    break


def _fail_stale(study: optuna.Study) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)


class _Heartbeat:
    """Record a trial's heartbeat every ``interval`` s in a thread (RDB storage only)."""

    def __init__(self, storage: Any, trial_id: int, interval: float | None) -> None:
        self.storage, self.trial_id, self.interval = storage, trial_id, interval
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> "_Heartbeat":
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


def _old_constraints(constraints: Mapping[str, float]) -> list[float]:
    """optuna 5's named constraints as the list optuna-dashboard 0.21 reads, in a fixed order."""
    order = [n for n in _CONSTRAINT_ORDER if n in constraints] + sorted(n for n in constraints if n not in _CONSTRAINT_ORDER)
    return [float(constraints[n]) for n in order]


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
    objective: "Objective"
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
    full-width pools oversubscribe the cores (figures: README, "Performance").
    """
    stack = contextlib.ExitStack()
    with contextlib.suppress(ImportError):
        from threadpoolctl import threadpool_limits

        stack.enter_context(threadpool_limits(limits=1, user_api="blas"))
    return stack


def work(job: EngineJob) -> EngineStats:
    """The search engine: run trials of the study until ``n_trials`` have finished.

    The one trial loop of ``placement``, run in the launching process for one
    worker and in each worker process for several (``placement.workers``).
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
    _prime(objective, trials)
    cache: _SharedCache | None = None
    if not job.exclusive:
        cache = _SharedCache(objective.cache, objective=objective, study=study, lock=lock, poll_s=options.poll_s, heartbeat=bool(heartbeat))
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
        from tqdm.auto import tqdm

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
                    storage.set_trial_system_attr(trial._trial_id, ATTR_WORKER, owner)  # noqa: SLF001
                else:
                    if heartbeat:
                        _fail_stale(study)
                    with lock:
                        trials = study.get_trials(deepcopy=False)
                        n_done = len(counted_trials(trials))
                        if n_done >= n_target:
                            break
                        if n_done + sum(t.state == TrialState.RUNNING for t in trials) < n_target:
                            trial = _ask(study)
                            storage.set_trial_system_attr(trial._trial_id, ATTR_WORKER, owner)  # noqa: SLF001
                    if trial is None:
                        # The rest of the budget is running elsewhere; one of those trials may
                        # still be lost and retried, so wait rather than leave.
                        time.sleep(options.poll_s)
                        continue
                with _Heartbeat(storage, trial._trial_id, heartbeat):  # noqa: SLF001
                    if delay > 0:
                        time.sleep(delay)
                    sensor_set = objective.space.suggest(trial)
                    key = sensor_set.key
                    if cache is not None:
                        cache.bind(trial)
                    cached = objective.cache.get(key)  # shared: claims the key, or waits for its owner
                    if cache is not None:
                        cache.bind(None)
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
            objective.cache = dict(cache)
        if spec.kind == "rdb":
            storage.remove_session()
    return stats


def _ask(study: optuna.Study) -> optuna.Trial:
    with warnings.catch_warnings():
        # optuna warns that heartbeats are meant for Study.optimize; the engine records
        # them itself (_Heartbeat) and fails stale trials.
        warnings.filterwarnings("ignore", message="Heartbeat of storage", category=UserWarning)
        return study.ask()


# --------------------------------------------------------------- the session


def claim_serials(study: optuna.Study, lock: StudyLock, n: int) -> list[int]:
    """``n`` worker serials never used by this study (on any machine)."""
    with lock:
        storage = study._storage  # noqa: SLF001
        first = int(storage.get_study_system_attrs(study._study_id).get(_ATTR_SERIALS, 0))  # noqa: SLF001
        storage.set_study_system_attr(study._study_id, _ATTR_SERIALS, first + n)  # noqa: SLF001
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
                study.set_user_attr(k, _clean(v))
            seen: set[str] = set()
            for name, s in list(baselines.items()) + [(f"sparse_{i + 1}", s) for i, s in enumerate(sparse)]:
                if s.key in seen:
                    continue
                seen.add(s.key)
                study.enqueue_trial(space.encode(s), user_attrs={ATTR_ENQUEUED: name})
                enqueued.append(name)
    return study, created, enqueued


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
    processes started and supervised by :func:`placement.workers.supervise`.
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
                is_lost = (lambda _t: True) if spec.local_file or spec.kind == "memory" else _local_owner_dead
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
                from .workers import supervise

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


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def local_owner_dead(t: FrozenTrial) -> bool:
    """A RUNNING trial whose worker ran on this machine and no longer exists."""
    owner = t.system_attrs.get(ATTR_WORKER)
    if not isinstance(owner, str) or owner.count(":") < 2:
        return False
    host, pid, _serial = owner.rsplit(":", 2)
    return host == socket.gethostname() and pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid))


_local_owner_dead = local_owner_dead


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
