"""The :class:`Evaluator` facade: one :class:`~placement.sensors.SensorSet` in, scores out.

It composes the inner loop's parts in their order: the measured features
(:mod:`.measured`), the selection (:mod:`.selection`), the pool score
(:mod:`.scoring`) and the validation block (:mod:`.validation`); it caches each
set's :class:`EvaluationResult` by :attr:`SensorSet.key`.  No other file of the
package imports this one.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, fields, replace
from typing import Any, Iterable

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, clone
from threadpoolctl import ThreadpoolController

# Warning classes every result counts, zero where none was seen (the report's columns).
from ..columns import WARNING_CLASSES as _WARNING_CLASSES
from ..data import Signals, tire_groups
from ..designs import splits as make_splits
from ..designs import validation_block
from ..errors import ConfigError, DataError
from ..folds import check_validation, checked_splits, group_splits, tire_block
from ..estimator import RBFNetworkRegressor
from ..sensors import SensorCatalog, SensorSet, default_catalog
from .measured import MeasuredFeatures
from .scoring import PoolScorer, memo
from .selection import FeatureSelector
from .settings import EvaluatorSettings
from .validation import BlockValidation

__all__ = ["EvaluationResult", "Evaluator"]


@dataclass(frozen=True)
class EvaluationResult:
    """What :meth:`Evaluator.evaluate` returns for one sensor set.

    Attributes
    ----------
    key : str
        :attr:`SensorSet.key`.
    description : str
        :meth:`SensorSet.describe`.
    cost : float
        Euro.
    metrics : dict
        ``mre`` (mean over targets of ``mre_<F>``, in %), and per target F
        ``mre_F`` (%), ``nrmse_F`` (% of the test range), ``max_abs_error_F`` (N),
        ``r2_F`` (–), ``mae_F`` (N), ``rmse_F`` (N),
        ``n_excluded_F`` (test samples left out of the MRE, mean over splits),
        ``n_features_F``; plus ``n_dropped_features``.  NaN where undefined.
    features : dict
        Per target, the feature names used.
    fallback : dict
        Per target, True where selection fell back to the best k.
    timings : dict
        Seconds spent in ``gather``, ``select``, ``fit`` and ``total`` when the
        result was computed (a cached answer keeps them).
    warnings : dict
        Counts by warning class name: ``FeatureWarning`` curves (condition ×
        passage) on which a feature was not found, or whose windows fell back to
        the rated contact length because the curve did not show the patch
        (``rated_window``, with ``windows="estimated"``); ``MeasurementWarning`` channel
        readings that clipped; ``SensitivityWarning`` candidate features whose index
        is missing or NaN (per target); ``MetricWarning`` undefined metrics.
    cached : bool
        Answered from the cache.
    """

    key: str
    description: str
    cost: float
    metrics: dict[str, float]
    features: dict[str, tuple[str, ...]]
    fallback: dict[str, bool]
    timings: dict[str, float]
    warnings: dict[str, int]
    cached: bool = False

    def to_dict(self) -> dict[str, Any]:
        """Flat and ``json.dumps``-able (NaN stays a float NaN, as Python's json writes it).

        Keys: ``key, description, cost, cached``, every metric by its own name,
        ``features_<F>`` (list of str), ``fallback_<F>``, ``time_<name>``,
        ``warnings_<class>``.
        """
        out: dict[str, Any] = {"key": self.key, "description": self.description, "cost": float(self.cost), "cached": bool(self.cached)}
        out.update({k: float(v) for k, v in self.metrics.items()})
        out.update({f"features_{k}": list(v) for k, v in self.features.items()})
        out.update({f"fallback_{k}": bool(v) for k, v in self.fallback.items()})
        out.update({f"time_{k}": float(v) for k, v in self.timings.items()})
        out.update({f"warnings_{k}": int(v) for k, v in self.warnings.items()})
        return out



class Evaluator:
    """Scores sensor sets on one data set (see :mod:`placement.evaluate`).

    Parameters
    ----------
    signals : Signals
        Training/test data: the design conditions with their forces.
    catalog : SensorCatalog
        Sensor types (noise, range, rate, cost).
    settings : EvaluatorSettings
    indices : DataFrame, optional
        First-order MDRM indices, index = feature names
        ``"{position}.{response}.{feature}"``, columns = input names (condition
        columns); required when ``settings.selection == "mdrm"``.
        :func:`feature_indices` computes it.
    estimator : scikit-learn regressor, optional
        A prototype cloned for every fit instead of
        ``RBFNetworkRegressor(**settings.estimator)`` (for comparisons with other
        regressors on the same features).

    Raises
    ------
    ConfigError
        Missing indices for MDRM selection, indices without a driving input's
        column, bad estimator parameters, or too few conditions for the split.
    DataError
        Non-finite target forces, or (with noise) a condition without wheel spin.
    """

    def __init__(
        self,
        signals: Signals,
        catalog: SensorCatalog | None = None,
        settings: EvaluatorSettings | None = None,
        *,
        indices: pd.DataFrame | None = None,
        estimator: BaseEstimator | None = None,
    ) -> None:
        if not isinstance(signals, Signals):
            raise DataError(f"Evaluator: signals must be a placement.data.Signals, got {type(signals).__name__}")
        self.signals = signals
        self.catalog = catalog if catalog is not None else default_catalog()
        self.settings = settings if settings is not None else EvaluatorSettings()
        s = self.settings
        forces = signals.forces.loc[:, list(s.targets)].to_numpy(dtype=float)
        bad = ~np.isfinite(forces)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise DataError(f"Evaluator: force {s.targets[col]} is missing or not finite at condition row {row}")
        self._y = forces
        #: Each condition's tire when the validation block and the folds hold out whole tires, else None.
        self.tire_groups = self._tire_groups()
        if self.tire_groups is not None:
            self._pool, self._val = tire_block(self.tire_groups, s.validation_fraction, seed=self._validation_seed(), hold_out=s.hold_out)
        else:
            self._pool, self._val = validation_block(len(signals), s.validation_fraction, seed=self._validation_seed())
        pool_groups = None if self.tire_groups is None else self.tire_groups[self._pool]
        n = self._pool.size
        if n < 2:  # before the fold count, which needs 2 conditions at least
            raise ConfigError(f"evaluation.validation_fraction: leaves {n} condition(s) of {len(signals)} to search on; add conditions (at least 2 in the pool) or lower it")
        if s.split == "kfold" and s.n_folds > n:
            raise ConfigError(f"evaluation.n_folds: {s.n_folds} folds for {n} conditions in the search pool; use at most {n}")
        # Splits index the search pool only: the validation block never reaches a fit.
        if pool_groups is not None:
            raw = group_splits(pool_groups, kind=s.split, n_folds=s.n_folds, n_repeats=s.n_repeats, test_fraction=s.test_fraction, seed=s.seed)
        else:
            raw = make_splits(n, kind=s.split, test_fraction=s.test_fraction, n_repeats=s.n_repeats, n_folds=s.n_folds, seed=s.seed)
        # Every fold and the validation block must score every target (placement.folds): the
        # seed's plain folds are kept where they do, else stratified on |F|, else refused.
        raw, self.stratified_folds = checked_splits(
            self._y[self._pool], raw, targets=s.targets, kind=s.split, n_folds=s.n_folds,
            n_repeats=s.n_repeats, test_fraction=s.test_fraction, seed=s.seed, threshold=s.mre_threshold, groups=pool_groups,
        )
        check_validation(self._y[self._pool], self._y[self._val], targets=s.targets, threshold=s.mre_threshold)
        self._splits = [(self._pool[train], self._pool[test]) for train, test in raw]
        # The parts in the order their checks report: a bad estimator before bad
        # indices, bad indices before a condition without wheel spin.
        self._estimator = self._make_estimator(estimator)
        self._closed_form = s.fold_models == "pool" and bool(getattr(self._estimator, "closed_form_folds", False))
        self._scorer = PoolScorer(s, self._y, self._pool, self._val, self._splits, self._estimator, self._closed_form)
        self._validation = BlockValidation(s, self._validation_seed(), self._scorer)
        self._indices = indices
        self._selector = FeatureSelector(s, indices)
        self._measured = MeasuredFeatures(signals, self.catalog, s, self._pool, self._val, self._validation_seed())
        self._results: dict[str, EvaluationResult] = {}
        self._blas: Any = None
        if s.blas_threads is not None:
            self._blas = ThreadpoolController()  # inspecting the loaded libraries once; limit() is then cheap

    # ----------------------------------------------------------------- set-up
    def _tire_groups(self) -> np.ndarray | None:
        """The tire labels the split groups by (``settings.validation_by``), else None."""
        s = self.settings
        groups = tire_groups(self.signals)
        if s.validation_by == "condition":
            return None
        if groups is None and (s.validation_by == "tire" or s.hold_out is not None):
            tires = self.signals.tires
            if tires is not None and len(np.unique(tires)) == len(tires) > 1:
                return None  # every condition its own tire (the simulated line): the condition split is that split
            n = 0 if tires is None else len(np.unique(tires))
            raise ConfigError(
                f"evaluation.validation.by: tire needs several tires, and the data has {max(n, 1)}; list one dataset file per tire "
                "in data.path (data.path: [tire_a.npz, tire_b.npz, ...]) or use by: condition"
            )
        return groups

    def _validation_seed(self) -> int:
        """Seed of the pool/validation split and the validation noise (its own stream)."""
        s = self.settings
        if s.validation_seed is not None:
            return int(s.validation_seed)
        return int(np.random.SeedSequence([s.seed, 1]).generate_state(1)[0])

    def _make_estimator(self, estimator: BaseEstimator | None) -> BaseEstimator:
        """A clone of ``estimator``, else the network of ``settings.estimator``."""
        if estimator is not None:
            return clone(estimator)
        try:
            proto = RBFNetworkRegressor(**dict(self.settings.estimator))
        except TypeError as exc:
            raise ConfigError(f"evaluator.estimator: {exc}; see RBFNetworkRegressor's parameters") from None
        return proto

    # ----------------------------------------------------------- public bits
    @property
    def available_channels(self) -> list[tuple[str, str]]:
        """(position, response) pairs the data has."""
        return list(self.signals.channels)

    @property
    def splits(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The (train, test) index pairs every evaluation uses."""
        return list(self._splits)

    @property
    def pool(self) -> np.ndarray:
        """Row indices of the search pool (every split's train and test rows)."""
        return self._pool.copy()

    @property
    def validation(self) -> np.ndarray:
        """Row indices of the validation block (empty without one)."""
        return self._val.copy()

    @property
    def held_out_tires(self) -> list[str]:
        """The tires of the validation block, in data order (empty unless it holds out whole tires)."""
        if self.tire_groups is None:
            return []
        return list(dict.fromkeys(self.tire_groups[self._val].tolist()))

    def validation_by_tire(self, sensor_set: SensorSet) -> pd.DataFrame:
        """The set's validated error on each held-out tire (the fits of ``mre_validation``).

        Returns
        -------
        DataFrame
            One row per held-out tire: ``tire``, ``n_conditions``, ``mre`` (%, mean
            over targets) with ``mre_lo``/``mre_hi`` (the validation block's
            bootstrap resamples restricted to that tire's conditions), and
            ``mre_<F>`` (%); empty unless the block holds out whole tires.
        """
        columns = ["tire", "n_conditions", "mre", "mre_lo", "mre_hi", *[f"mre_{t}" for t in self.settings.targets]]
        if self.tire_groups is None or not self._val.size:
            return pd.DataFrame(columns=columns)
        result = self.evaluate(sensor_set)
        names, tags, X, _ = self._measured.gather(self._measured.check(sensor_set))
        column = {name: i for i, name in enumerate(names)}
        rels = []
        with self._blas_limit():
            for j, t in enumerate(self.settings.targets):
                chosen = np.array([column[name] for name in result.features[t]], dtype=np.intp)
                fit_key = (t, tuple(tags[i] for i in chosen))
                (_, rel), _ = memo(self._validation.validated, fit_key, lambda c: self._validation.validate_target(X, chosen, j, c, fit_key[1]))
                rels.append(rel)
        return self._validation.per_group(np.column_stack(rels), self.tire_groups[self._val], columns)

    @property
    def closed_form(self) -> bool:
        """Whether the pool score's folds come from the pool fit in closed form (``fold_models``)."""
        return self._closed_form

    @property
    def n_cached(self) -> int:
        """Number of sensor sets whose result is cached."""
        return len(self._results)

    # -------------------------------------------------------------- features
    def extract_passages(self, channels: Iterable[tuple[str, str, int]], *, processes: int = 1) -> int:
        """Measure and extract, ahead of the search, every passage these channels can need.

        See :meth:`MeasuredFeatures.extract_passages
        <placement.evaluate.measured.MeasuredFeatures.extract_passages>`.

        Returns
        -------
        int
            Passages made here (those not cached already).
        """
        return self._measured.extract_passages(channels, processes=processes)

    def feature_table(self, sensor_set: SensorSet) -> pd.DataFrame:
        """Measured features of a sensor set, one row per condition (NaN where not found).

        Returns
        -------
        DataFrame, shape (n_conditions, n_features)
            Columns are feature names, in channel order.
        """
        return self._measured.feature_table(sensor_set)

    # -------------------------------------------------------------- evaluate
    def evaluate(self, sensor_set: SensorSet) -> EvaluationResult:
        """Score one sensor set; a set seen before is answered from the cache.

        Raises
        ------
        ConfigError
            An empty set, or a channel the data does not have.
        """
        key = sensor_set.key if isinstance(sensor_set, SensorSet) else None
        if key is not None and key in self._results:
            hit = self._results[key]
            # Copies, so a caller editing a result cannot change the cache.
            return EvaluationResult(
                **{f.name: (dict(v) if isinstance(v := getattr(hit, f.name), dict) else v) for f in fields(hit) if f.name != "cached"},
                cached=True,
            )
        t0 = time.perf_counter()
        channels = self._measured.check(sensor_set)
        names, tags, X, counts = self._measured.gather(channels)
        t1 = time.perf_counter()
        # Usable features are judged on the search pool alone.
        usable, wanted = self._selector.usable(X[self._pool], names)
        chosen, fallback = self._selector.select(names, usable, counts)
        t2 = time.perf_counter()
        metrics: dict[str, float] = {}
        with self._blas_limit():
            try:
                self._scorer.prefit(X, tags, chosen, self._validation.validated)
                per_split, oof = self._scorer.fit_targets(X, tags, chosen, metrics, counts)
                if self._val.size:
                    self._validation.validate_targets(X, tags, chosen, metrics, counts)
            finally:
                self._scorer.prefitted.clear()
        metrics["mre"] = float(np.mean([metrics[f"mre_{t}"] for t in self.settings.targets]))
        # Spread of the pool score over the splits: the search's own uncertainty.
        metrics["mre_pool_sd"] = float(np.std(per_split.mean(axis=0), ddof=1)) if per_split.shape[1] > 1 else math.nan
        self._validation.pool_interval(oof, metrics)
        metrics["n_dropped_features"] = float((wanted & ~usable).sum())
        t3 = time.perf_counter()
        result = EvaluationResult(
            key=sensor_set.key,
            description=sensor_set.describe(self.catalog),
            cost=sensor_set.cost(self.catalog),
            metrics=metrics,
            features={t: tuple(names[i] for i in chosen[t]) for t in self.settings.targets},
            fallback=fallback,
            timings={"gather": t1 - t0, "select": t2 - t1, "fit": t3 - t2, "total": t3 - t0},
            warnings={**{c: 0 for c in _WARNING_CLASSES}, **{c: int(v) for c, v in counts.items()}},
        )
        self._results[result.key] = result
        return result

    def with_signals(self, signals: Signals) -> "Evaluator":
        """A feature source for other signals of the same conditions, measured the same way.

        The returned evaluator has this one's catalog and settings (so the same
        pool/validation split, the same noise streams and windows) but reads
        ``signals``, e.g. the same conditions simulated on another tire of the line
        (:mod:`placement.robustness`).  It selects nothing (``selection="none"``):
        pass it to :meth:`score_on`, which uses this evaluator's selection and fits.
        It measures and extracts the validation block only (the only rows
        :meth:`score_on` reads; the others are NaN), with the same noise draws and
        noise levels as when every row is read.

        Raises
        ------
        DataError
            ``signals`` with another number of conditions or other channels.
        """
        if len(signals) != len(self.signals) or tuple(signals.channels) != tuple(self.signals.channels):
            raise DataError(
                f"Evaluator.with_signals: expected {len(self.signals)} conditions with the same channels, got {len(signals)}"
            )
        source = Evaluator(signals, self.catalog, replace(self.settings, selection="none", threads=1), estimator=self._estimator)
        source._measured.rows_read = self._val.copy()
        return source

    def refit_on(self, signals: Signals) -> "Evaluator":
        """This study's inner loop on other signals: the same catalog, settings, indices and estimator.

        Unlike :meth:`with_signals` the returned evaluator is complete: it selects,
        fits on its own pool and validates on its own validation block, so its
        ``mre_validation`` is what an estimator trained on ``signals`` reaches (e.g. the
        design simulated on the tires of a wider line: the matched reference of the
        transfer stress test, :func:`placement.robustness.matched_reference`).

        Raises
        ------
        ConfigError, DataError
            As the constructor does for ``signals``.
        """
        return Evaluator(signals, self.catalog, self.settings, indices=self._indices, estimator=self._estimator)

    def score_on(self, sensor_set: SensorSet, source: "Evaluator") -> dict[str, float]:
        """The set's estimator, fitted on this pool, scored on ``source``'s validation block.

        Each target's network is fitted exactly as for ``mre_validation`` (the
        features this evaluator selects, refit on the whole pool, a NaN reading
        replaced by its pool median) and predicts the validation rows of
        ``source`` (an evaluator from :meth:`with_signals`), whose true forces
        are the reference.  With ``source`` built on this evaluator's own signals
        the result equals the validated error to rounding (the source extracts the
        validation rows on their own).

        Returns
        -------
        dict
            ``mre`` (%, mean over targets) and ``mre_<F>`` (%); NaN where a target
            has no feature or there is no validation block.
        """
        result = self.evaluate(sensor_set)
        if not self._val.size:
            out = {f"mre_{t}": math.nan for t in self.settings.targets}
            return {"mre": math.nan, **out}
        own_table = self.feature_table(sensor_set)
        # A column depends on its name and on how many sensors' passages it averages.
        counts = {(p, r): (c if self.settings.noise else 0) for p, r, c in sensor_set.channels(self.catalog)}
        other_table = source.feature_table(sensor_set)
        y_source = source.signals.forces.loc[:, list(self.settings.targets)].to_numpy(dtype=float)
        with self._blas_limit():
            return self._validation.score_on(result.features, counts, own_table, other_table, y_source)

    def _blas_limit(self) -> Any:
        """Context limiting BLAS to ``settings.blas_threads`` (a no-op with None)."""
        if self._blas is None:
            return contextlib.nullcontext()
        return self._blas.limit(limits=int(self.settings.blas_threads), user_api="blas")

