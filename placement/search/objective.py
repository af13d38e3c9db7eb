"""The objective of one trial, and the cache that answers a set seen before.

Objectives
    ``cost`` (euro) and ``mre`` (the mean of the targets' test MREs), or cost and
    one ``mre_<F>`` per target (``search.objectives: per_force``); all minimised.

Constraints
    ``budget`` (``cost − budget ≤ 0``) and ``max_mre`` (``mre − max_mre ≤ 0``), and
    ``max_power_uW``, ``max_radio_kbps``, ``max_harvest_speed_kmh`` on the set's
    :data:`~placement.columns.ENERGY_COLUMNS` (a NaN radio rate, no estimate, is
    feasible: nothing is sent; an infinite harvest speed is not), set
    with ``trial.set_constraint`` (optuna ≥ 5) and mirrored in a ``feasible`` user
    attribute, because optuna-dashboard 0.21 reads only the old constraint format
    (written beside them by :func:`placement.optuna_compat.set_legacy_constraints`).

Undefined errors
    A sensor set whose error is NaN for some target (no usable feature) and the
    empty set are reported to optuna as a *failed* trial (objective values NaN),
    with all user attributes set: samplers then ignore it rather than learn from
    a made-up penalty value, and the reports list it as ``state = FAIL``,
    ``feasible = False``.

The cache
    Several parameter vectors decode to one set, and samplers propose a set
    again; :class:`AnswerCache` answers a set from the first trial that
    evaluated it.  It is rebuilt from any storage's trials (:meth:`AnswerCache.prime`),
    so the objective stays a top-level, picklable class that parallel workers
    share; a worker that shares the study with other processes uses
    :class:`SharedAnswerCache`, which claims a set before evaluating it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
import optuna
from optuna.trial import FrozenTrial, TrialState

from .. import optuna_compat as compat
from ..columns import (
    ATTR_COST,
    ATTR_DESCRIPTION,
    ATTR_DUPLICATE,
    ATTR_FEASIBLE,
    ATTR_KEY,
    ATTR_REASON,
    ATTR_RESULT,
    ENERGY_COLUMNS,
    ROBUSTNESS_ATTRS,
    SEARCH_VALUES,
    TRIAL_OWN_ATTRS,
    VALIDATION_ATTRS,
)
from ..sensors import SensorCatalog, SensorSet
from ..storage import ATTR_CLAIM, StudyLock, retried_numbers
from .space import SearchSpace

__all__ = ["Answer", "AnswerCache", "SharedAnswerCache", "Objective", "counted_trials", "json_safe"]


def json_safe(value: Any) -> Any:
    """JSON-safe copy: NaN/inf → None, numpy scalars → Python, tuples → lists."""
    kind = type(value)
    # Most leaves of a trial's result are plain floats, ints and strings: answered before the
    # isinstance checks against abstract classes (Mapping), which cost more than the rest.
    if kind is float:
        return value if math.isfinite(value) else None
    if kind is str or kind is int or kind is bool:
        return value
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value



@dataclass
class Answer:
    """What a trial of one sensor set answered: enough to answer a duplicate without evaluating.

    Attributes
    ----------
    number : int
        The trial that evaluated the set (-1: outside a trial).
    values : tuple of float or None
        The objective values; None for a failed set (undefined error, empty set).
    constraints : dict
        Constraint name → value (≤ 0 is feasible).
    attrs : dict
        The user attributes its trial wrote (JSON-safe).
    """

    number: int
    values: tuple[float, ...] | None
    constraints: dict[str, float]
    attrs: dict[str, Any]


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


class AnswerCache:
    """Answers by ``config_key``, for one process that is the study's only writer.

    Parameters
    ----------
    answers : mapping config key → Answer, optional
        Answers to start from.
    """

    def __init__(self, answers: Mapping[str, Answer] | None = None) -> None:
        self._answers: dict[str, Answer] = dict(answers or {})

    def __len__(self) -> int:
        return len(self._answers)

    def __contains__(self, key: object) -> bool:
        return key in self._answers

    def answers(self) -> dict[str, Answer]:
        """A copy of every answer, by config key."""
        return dict(self._answers)

    def lookup(self, key: str) -> Answer | None:
        """The answer of ``key`` if it is known here; never waits, never claims."""
        return self._answers.get(key)

    def claim(self, key: str, trial: optuna.Trial) -> Answer | None:
        """The answer of ``key`` for ``trial``, or None: ``trial`` is to evaluate it.

        The only writer has nothing to claim against: a lookup.
        """
        return self.lookup(key)

    def store(self, key: str, answer: Answer) -> None:
        """Keep ``answer`` as the answer of ``key`` (a later trial of the set is its duplicate)."""
        self._answers[key] = answer

    def forget(self, key: str | None, number: int) -> None:
        """Drop the answer of ``key`` if trial ``number`` gave it (that trial did not finish)."""
        if key is None:
            return
        hit = self._answers.get(key)
        if hit is not None and hit.number == number:
            del self._answers[key]

    def prime(self, trials: Iterable[FrozenTrial]) -> int:
        """Add the answers of finished trials not known yet (lowest trial number first); returns the count."""
        added = 0
        for t in sorted(trials, key=lambda t: t.number):
            key = t.user_attrs.get(ATTR_KEY)
            if key is None or ATTR_DUPLICATE in t.user_attrs or key in self._answers:
                continue
            if t.state not in (TrialState.COMPLETE, TrialState.FAIL):
                continue
            values = tuple(t.values) if t.state == TrialState.COMPLETE and t.values is not None else None
            attrs = {k: v for k, v in t.user_attrs.items() if k not in TRIAL_OWN_ATTRS}
            self._answers[key] = Answer(t.number, values, dict(t.constraints), attrs)
            added += 1
        return added

    def prime_counted(self, trials: Sequence[FrozenTrial]) -> int:
        """:meth:`prime` from the counted trials only (a lost trial's partial answer is no answer)."""
        return self.prime(compat.without_legacy_constraints(t) for t in counted_trials(trials))


class SharedAnswerCache(AnswerCache):
    """The cache of a worker that shares the study with other processes.

    A claim that misses refreshes the cache from the storage, then either claims
    the key for the trial (a system attribute; returns None: evaluate it) or
    waits for the running trial that claimed it and returns its answer.

    Parameters
    ----------
    answers : mapping config key → Answer
    study : optuna.Study
    lock : StudyLock
        Held while a claim is looked for and written.
    poll_s : float
        Seconds between looks at the trial being waited for.
    on_wait : callable, optional
        Called at each look (the engine fails stale trials there on RDB storage).
    """

    def __init__(
        self,
        answers: Mapping[str, Answer],
        *,
        study: optuna.Study,
        lock: StudyLock,
        poll_s: float,
        on_wait: Callable[[], None] | None = None,
    ) -> None:
        super().__init__(answers)
        self._study = study
        self._lock = lock
        self._poll_s = poll_s
        self._on_wait = on_wait
        self.n_waited = 0

    def refresh(self) -> int:
        """Take in the answers other workers stored since; returns the count."""
        return self.prime_counted(self._study.get_trials(deepcopy=False))

    def claim(self, key: str, trial: optuna.Trial) -> Answer | None:
        hit = self.lookup(key)
        if hit is not None:
            return hit
        study = self._study
        storage = compat.study_storage(study)
        own = compat.trial_id(trial)
        while True:
            self.refresh()
            hit = self.lookup(key)
            if hit is not None:
                return hit
            with self._lock:
                holder = None
                for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
                    if compat.trial_id(t) != own and t.system_attrs.get(ATTR_CLAIM) == key:
                        holder = t.number
                        break
                if holder is None:
                    compat.set_trial_system_attr(trial.storage, trial, ATTR_CLAIM, key)
                    return None
            # Another worker is evaluating this configuration: wait for its answer
            # (or for its trial to be lost, then claim the key ourselves).
            self.n_waited += 1
            holder_id = storage.get_trial_id_from_study_id_trial_number(compat.study_id(study), holder)
            while True:
                time.sleep(self._poll_s)
                if self._on_wait is not None:
                    self._on_wait()
                if storage.get_trial(holder_id).state != TrialState.RUNNING:
                    break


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
        Adds ``update_hz``, the energy columns and (when asked) the one-lost errors
        to every trial, and their constraints ``min_update_hz`` / ``max_mre_one_lost``.
    max_power_uW, max_radio_kbps, max_harvest_speed_kmh : float, optional
        Constraints ``power_uW − max_power_uW ≤ 0`` (µW), ``radio_kbps − max_radio_kbps
        ≤ 0`` (kbit/s), ``harvest_speed_kmh − max_harvest_speed_kmh ≤ 0`` (km/h), on
        the energy metrics ``extras`` adds (``power_uW``/``radio_kbps`` may also be
        objectives, read from the same metrics).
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
        max_power_uW: float | None = None,
        max_radio_kbps: float | None = None,
        max_harvest_speed_kmh: float | None = None,
    ) -> None:
        self.limits = {"max_power_uW": max_power_uW, "max_radio_kbps": max_radio_kbps, "max_harvest_speed_kmh": max_harvest_speed_kmh}
        self.extras = extras  # placement.robustness.SearchExtras: update rate, one-lost fallbacks
        self.evaluator = evaluator
        self.space = space
        self.catalog = catalog
        self.metric_names = tuple(metric_names)
        self.budget = budget
        self.max_mre = max_mre
        self.cache: AnswerCache = AnswerCache()
        self.n_evaluated = 0
        self.n_duplicates = 0

    # cache ----------------------------------------------------------------------
    def prime(self, trials: Iterable[FrozenTrial]) -> int:
        """Fill the cache from finished trials (a resumed or shared study); returns the count."""
        return self.cache.prime(trials)

    # one trial -------------------------------------------------------------------
    def _answer(self, sensor_set: SensorSet, number: int) -> Answer:
        cost = sensor_set.cost(self.catalog)
        attrs: dict[str, Any] = {ATTR_KEY: sensor_set.key, ATTR_DESCRIPTION: sensor_set.describe(self.catalog), ATTR_COST: cost}
        if len(sensor_set) == 0:
            attrs.update({ATTR_FEASIBLE: False, ATTR_REASON: "empty sensor set", "mre": None})
            return Answer(number, None, self._constraints(cost, None), attrs)
        result = self.evaluator.evaluate(sensor_set)
        self.n_evaluated += 1
        metrics = {k: float(v) for k, v in result.metrics.items()}
        if self.extras is not None:
            metrics.update(self.extras.metrics(self.evaluator, sensor_set, result))
        # An objective may read another metric (mre_one_lost: the fallbacks' pool score).
        values = [float(result.cost)] + [metrics.get(SEARCH_VALUES.get(m, m), float("nan")) for m in self.metric_names[1:]]
        ok = all(math.isfinite(v) for v in values) and math.isfinite(metrics.get("mre", float("nan")))
        constraints = self._constraints(float(result.cost), metrics.get("mre"), metrics)
        if self.extras is not None:
            constraints.update(self.extras.constraints(metrics))
        attrs.update(
            {
                ATTR_COST: float(result.cost),
                "mre": json_safe(metrics.get("mre")),
                # Beside the search's own score, for the dashboard: the validated error of the
                # same set (never an objective or a constraint: the search does not see it).
                **{k: json_safe(metrics[k]) for k in VALIDATION_ATTRS if k in metrics},
                **{k: json_safe(metrics[k]) for k in ROBUSTNESS_ATTRS if k in metrics},
                **{k: json_safe(metrics[k]) for k in ENERGY_COLUMNS if k in metrics},
                ATTR_FEASIBLE: bool(ok and all(c <= 0 for c in constraints.values())),
                ATTR_RESULT: json_safe(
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
        return Answer(number, tuple(values) if ok else None, constraints, attrs)

    def _constraints(self, cost: float, mre: float | None, metrics: Mapping[str, float] | None = None) -> dict[str, float]:
        out: dict[str, float] = {}
        if self.budget is not None:
            out["budget"] = float(cost - self.budget)
        if self.max_mre is not None and mre is not None and math.isfinite(mre):
            out["max_mre"] = float(mre - self.max_mre)
        for name, limit in self.limits.items():
            if limit is None or metrics is None:
                continue
            value = float(metrics.get(name.removeprefix("max_"), math.nan))
            if math.isnan(value) and name == "max_radio_kbps":
                value = 0.0  # no estimate, nothing sent
            # inf (never self-powered) stays a finite violation: optuna's constraint values are floats.
            out[name] = float(value - limit) if math.isfinite(value) else 1e12
        return out

    def evaluate_set(self, sensor_set: SensorSet) -> dict[str, Any]:
        """The user attributes a trial of ``sensor_set`` would get, without a trial (a report's baseline)."""
        return self._answer(sensor_set, -1).attrs

    def resolve(self, sensor_set: SensorSet, number: int, cached: Answer | None) -> tuple[Answer, dict[str, Any]]:
        """The answer of trial ``number`` and the attributes to write: the cached one, or a new evaluation.

        A new answer enters the cache at once (a later trial of the same set is
        a duplicate of this one); :meth:`forget` takes it out again if the
        trial does not finish.
        """
        if cached is not None:
            self.n_duplicates += 1
            return cached, {**cached.attrs, ATTR_DUPLICATE: cached.number}
        answer = self._answer(sensor_set, number)
        self.cache.store(sensor_set.key, answer)
        return answer, answer.attrs

    def forget(self, key: str | None, number: int) -> None:
        """Drop the cached answer of trial ``number`` (its trial did not finish: a fault, an interrupt)."""
        self.cache.forget(key, number)

    def record(self, trial: optuna.Trial, answer: Answer, attrs: Mapping[str, Any]) -> FrozenTrial:
        """Write the answer into ``trial`` and finish it; returns the finished trial.

        Besides optuna 5's named constraints, the constraint values are written
        as the ``constraints`` list optuna-dashboard 0.21 reads (module docstring).
        The returned trial may be the storage's own record
        (:func:`placement.optuna_compat.tell`): read it, never modify it.
        """
        for k, v in attrs.items():
            trial.set_user_attr(k, v)
        for k, v in answer.constraints.items():
            trial.set_constraint(k, v)
        compat.set_legacy_constraints(trial, answer.constraints)
        if answer.values is None:
            # NaN-free FAIL: samplers ignore the trial (see the module docstring).
            return compat.tell(trial, None, TrialState.FAIL)
        return compat.tell(trial, list(answer.values), None)
