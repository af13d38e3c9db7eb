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

Storage
    By default a SQLite file in the study's results folder, opened in WAL mode with
    ``synchronous=NORMAL`` (≈ 2.4× fewer milliseconds per trial than SQLite's
    defaults, and readable by ``optuna-dashboard sqlite:///…`` while it is
    written); any SQLAlchemy URL, or ``memory`` for a throw-away study.  The
    objective is a top-level, picklable class and its cache can be rebuilt from
    any storage's trials (:meth:`Objective.prime`), so later parallel workers can
    share it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np
import optuna
import pandas as pd
from optuna.distributions import CategoricalDistribution, IntDistribution
from optuna.trial import FrozenTrial, TrialState

from .config import AXIS_SUBSETS, SpaceConfig, StudyConfig
from .errors import ConfigError
from .names import POSITIONS
from .robustness import SEARCH_VALUES
from .sensors import Placement, SensorCatalog, SensorSet

__all__ = [
    "SearchSpace",
    "Objective",
    "make_sampler",
    "make_storage",
    "display_url",
    "open_study",
    "sparse_layouts",
    "finished_trials",
    "run_search",
    "config_fingerprint",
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
VALIDATION_ATTRS = ("mre_pool_sd", "mre_validation", "mre_validation_lo", "mre_validation_hi")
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

    def __call__(self, trial: optuna.Trial) -> tuple[float, ...]:
        sensor_set = self.space.suggest(trial)
        cached = self.cache.get(sensor_set.key)
        if cached is not None:
            self.n_duplicates += 1
            answer = cached
            attrs = {**cached.attrs, ATTR_DUPLICATE: cached.number}
        else:
            answer = self._answer(sensor_set, trial.number)
            self.cache[sensor_set.key] = answer
            attrs = answer.attrs
        for k, v in attrs.items():
            trial.set_user_attr(k, v)
        for k, v in answer.constraints.items():
            trial.set_constraint(k, v)
        if answer.values is None:
            # NaN tells optuna to mark the trial FAIL (see the module docstring).
            return tuple(float("nan") for _ in self.metric_names)
        return answer.values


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


# ------------------------------------------------------------------------- storage


def display_url(url: str) -> str:
    """The storage URL with any password masked (for logs and reports)."""
    if "://" not in url:
        return url
    try:
        from sqlalchemy.engine import make_url

        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # not a SQLAlchemy URL: hide everything between scheme and host
        scheme, rest = url.split("://", 1)
        return f"{scheme}://***@{rest.split('@', 1)[1]}" if "@" in rest else url


def _sqlite_pragmas(storage: optuna.storages.RDBStorage) -> None:
    from sqlalchemy import event

    @event.listens_for(storage.engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:  # pragma: no cover - called by SQLAlchemy
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    storage.engine.dispose()  # the connection made while creating tables predates the pragmas


def make_storage(url: str | None, *, default_path: Path) -> tuple[optuna.storages.BaseStorage, str]:
    """The study storage and its display URL (password masked).

    Parameters
    ----------
    url : str or None
        None: SQLite at ``default_path``; ``"memory"``: in memory; otherwise a
        SQLAlchemy URL (``sqlite:///…``, ``postgresql+psycopg2://…``).
    default_path : Path
        Where the default SQLite file goes (its folder must exist).
    """
    if url == "memory":
        return optuna.storages.InMemoryStorage(), "memory"
    if url is None:
        url = f"sqlite:///{Path(default_path).resolve()}"
    try:
        storage = optuna.storages.RDBStorage(url)
    except Exception as exc:
        raise ConfigError(f"--storage: cannot open {display_url(url)} ({exc.__class__.__name__}); check the URL and the driver") from None
    if url.startswith("sqlite"):
        _sqlite_pragmas(storage)
    return storage, display_url(url)


# --------------------------------------------------------------------------- study


def config_fingerprint(config: StudyConfig, space: SearchSpace) -> str:
    """Hash of everything that changes what a configuration scores.

    A study may be resumed only with the same fingerprint (``robustness`` only changes
    the reports): the same data, seed,
    sensitivity, catalog, estimator, evaluation, targets, objectives, constraints
    and sensor space.  The sampler, trial count, storage and reports may change.
    """
    relevant = config.model_dump(exclude={"search": {"n_trials", "sampler", "population_size", "storage", "n_sparse"}, "report": True, "description": True, "baselines": True, "robustness": True})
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


@dataclass
class SearchOutcome:
    """What :func:`run_search` did."""

    study: optuna.Study
    storage_url: str
    created: bool
    n_before: int
    n_run: int
    n_evaluated: int
    n_duplicates: int
    seconds: float
    enqueued: list[str] = field(default_factory=list)


class _Best:
    """Running best feasible combined MRE, for the progress bar (no storage reads)."""

    def __init__(self, trials: Iterable[FrozenTrial] = ()) -> None:
        self.mre: float | None = None
        self.cost = float("nan")
        for t in trials:
            self.update(t)

    def update(self, trial: FrozenTrial) -> None:
        if trial.state != TrialState.COMPLETE or not trial.user_attrs.get(ATTR_FEASIBLE):
            return
        m = trial.user_attrs.get("mre")
        if m is not None and (self.mre is None or m < self.mre):
            self.mre, self.cost = float(m), float(trial.user_attrs.get(ATTR_COST, float("nan")))

    def text(self) -> str:
        return "no feasible trial yet" if self.mre is None else f"best mre {self.mre:.2f} % @ {self.cost:.0f} €"


def run_search(
    config: StudyConfig,
    objective: Objective,
    storage: optuna.storages.BaseStorage,
    *,
    storage_url: str,
    baselines: Mapping[str, SensorSet],
    sparse: Sequence[SensorSet] = (),
    fresh: bool = False,
    progress: bool = True,
    callbacks: Sequence[Callable[[optuna.Study, FrozenTrial], None]] = (),
) -> SearchOutcome:
    """Create or resume the study and run it up to ``config.search.n_trials`` trials.

    On a new study the baselines and then the sparse layouts are enqueued first
    (each once).  On a resumed study only ``n_trials`` minus the trials already
    finished are run, and the dedup cache is primed from the stored trials.
    """
    import time

    space = objective.space
    sampler = make_sampler(
        config.search.sampler,
        seed=int(np.random.SeedSequence(config.seed).generate_state(1)[0]),
        n_trials=config.search.n_trials,
        population_size=config.search.population_size,
        space=space,
        catalog=objective.catalog,
    )
    study, created = open_study(config, space, storage, sampler=sampler, fresh=fresh)
    enqueued: list[str] = []
    if created:
        seen: set[str] = set()
        for name, s in list(baselines.items()) + [(f"sparse_{i + 1}", s) for i, s in enumerate(sparse)]:
            if s.key in seen:
                continue
            seen.add(s.key)
            study.enqueue_trial(space.encode(s), user_attrs={ATTR_ENQUEUED: name})
            enqueued.append(name)
    done = finished_trials(study)
    objective.prime(done)
    n_before = len(done)
    n_run = max(0, config.search.n_trials - n_before)
    t0 = time.perf_counter()
    if n_run:
        bar = None
        cbs = list(callbacks)
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=n_run, desc=config.name, unit="trial", dynamic_ncols=True, leave=True)
            best = _Best(done)
            bar.set_postfix_str(best.text(), refresh=False)

            def _tick(_study: optuna.Study, trial: FrozenTrial) -> None:
                best.update(trial)
                bar.set_postfix_str(best.text(), refresh=False)
                bar.update(1)

            cbs.append(_tick)
        try:
            study.optimize(objective, n_trials=n_run, callbacks=cbs, gc_after_trial=False, show_progress_bar=False)
        finally:
            if bar is not None:
                bar.close()
    return SearchOutcome(
        study=study,
        storage_url=storage_url,
        created=created,
        n_before=n_before,
        n_run=n_run,
        n_evaluated=objective.n_evaluated,
        n_duplicates=objective.n_duplicates,
        seconds=time.perf_counter() - t0,
        enqueued=enqueued,
    )
