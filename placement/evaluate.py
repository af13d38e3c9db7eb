"""The inner loop: one :class:`~placement.sensors.SensorSet` in, accuracy and cost out.

An :class:`Evaluator` is built once per study from the training/test signals, the
sensor catalog and :class:`EvaluatorSettings`.  :meth:`Evaluator.evaluate` then

1. **gathers** the features of the set's channels: each sensor's measurement
   (range and clipping, noise, sampling rate; :func:`placement.sensors.measure`)
   is applied to the clean channel, and the characteristic values of the
   measured curve are extracted (:func:`placement.features.extract_channel`) on
   windows of ``settings.windows``: by default each curve's own contact-length
   estimate, from what a car measures only (the measured spin Ω, or Ω from wheel
   speed with the nominal rolling radius, and the nominal liner radius;
   :func:`placement.features.measurable_geometry`); ``"oracle"`` reads the
   simulator's true contact length instead;
2. **selects**, per target force, the features whose first-order MDRM index for
   the force's driving inputs reaches ``threshold`` (``selection="mdrm"``), or
   keeps them all (``selection="none"``);
3. **fits** one estimator per target force (the paper trains separate networks)
   and scores its held-out predictions on every train/test split of the pool
   with :func:`placement.metrics.split_metrics`; metrics are averaged over
   splits.  With the study default network (``fold_models="pool"``) the split
   predictions come from the one pool fit in closed form, each split's test
   targets withheld from its output layer; other estimators, and
   ``fold_models="refit"``, fit once per split.  The fits of one set are
   independent and run side by side in ``settings.threads`` threads
   (:mod:`placement.fitting`).

Search pool and validation block
--------------------------------
With ``validation_fraction > 0`` the conditions are split once
(:func:`placement.designs.validation_block`, the validation stream) into the
search pool, which every split, fit and usable-feature test reads, and the
validation block, which only the fit of each target on the whole pool is
scored on (``mre_validation`` with a bootstrap interval over validation
conditions; with ``fold_models="pool"`` it is the same fit whose layer, blind
to each split's test targets in turn, gives the pool score).  The pool score ``mre`` comes with ``mre_pool_sd`` (its spread over
folds) and ``mre_pool_lo``/``mre_pool_hi``, the range it predicts for the
validated error (:meth:`Evaluator._pool_interval`).

Measurement model
-----------------
A placement of ``count`` sensors at one position puts them evenly around the
circumference, so one revolution gives ``count`` passages through the contact
patch.  The tire is in steady state over a revolution, so every passage sees the
same clean curve (gravity, where modelled, has the same phase at each passage
because each sensor is at the bottom when it passes the contact centre); the
passages differ by their sensor's independent noise.  Passage ``k`` of channel
(position, response) is therefore the clean channel measured with its own noise
realisation, its features are extracted, and the ``count`` passages' feature
vectors are averaged (NaN-aware: a feature found on some passages only is the mean
of those; found on none, it is NaN).  Averaging features, not curves, is what an
on-board unit that reduces each passage to characteristic values would do; for
smooth features it divides the noise variance by ``count``.

Common random numbers
---------------------
The noise of passage ``k`` of a channel is drawn from a generator seeded with
``(settings.seed, position index, response index, k)``, not from one generator
advanced in call order.  So a channel has the same realisation in every sensor set
that reads it, whatever the order of evaluation; two sets differ only by their
channels, which makes their scores comparable with much less noise, and a cached
channel is exactly what a recomputation would give.  ``count = 2`` shares passage
0 with ``count = 1``.

What is computed once
---------------------
The splits; per target the selection score of every feature (the sum over the
force's driving inputs of the first-order indices, computed once per study on
clean features at the MDRM design runs by :func:`feature_indices`); the features of
each passage of each channel, on first use; and the result of each sensor set,
keyed by :attr:`SensorSet.key`.  The fit of one target is also cached by its
selected columns (feature names and the sensor count behind each): two sets that
differ only in channels whose features a target does not use share that target's
fit, exactly (features, splits and the estimator are deterministic).

Selection details
-----------------
Features with NaN in any condition (their curve point could not be found) or with
zero range over the conditions carry no information and are dropped before
selection (counted in the metric ``n_dropped_features``).  A feature's score for a
target is the sum of its first-order indices over the target's driving inputs —
the share of its variance those inputs explain alone (first-order indices sum to
at most one, so the score is a fraction too).  When no usable feature reaches the
threshold, the ``fallback_k`` best-scored ones are used and ``fallback`` says so;
when no usable feature has a defined score at all, every usable feature is used
(still flagged as a fallback).  A missing or NaN index is counted under
``SensitivityWarning`` in the result's ``warnings``.
"""

from __future__ import annotations

import contextlib
import math
import time
import warnings
from collections import Counter, OrderedDict
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any, Iterable, Mapping

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, clone

from .data import Signals
from .designs import splits as make_splits
from .designs import validation_block
from .folds import check_validation, checked_splits  # issue 22
from .errors import ConfigError, DataError, PlacementWarning
from .fitting import FitPool
from .names import CONDITION_COLUMNS, FORCES, POSITIONS, RESPONSES
from .metrics import METRIC_NAMES
from .paper import PAPER_FEATURE_KINDS, PAPER_MODELS, PAPER_TABLE5_MRE_PCT  # noqa: F401 - re-exported for callers of the inner loop
from .sensors import SensorCatalog, SensorSet, default_catalog, measure

__all__ = [
    "FOLD_MODELS",
    "EvaluatorSettings",
    "EvaluationResult",
    "Evaluator",
    "feature_indices",
]

_DRIVING_DEFAULT: dict[str, tuple[str, ...]] = {"Fx": ("slip_ratio",), "Fy": ("slip_angle_deg",), "Fz": ("load_N",)}
_WARNING_CLASSES = ("FeatureWarning", "SensitivityWarning", "MeasurementWarning")
#: Where the pool score's held-out predictions come from (``EvaluatorSettings.fold_models``).
FOLD_MODELS = ("pool", "refit")
#: Pool fits kept for reuse (a set's validation and ``score_on`` of the latest sets); older ones are refitted.
_POOL_MODELS_KEPT = 64
#: Noise levels within this factor share one feature extraction (see ``Evaluator._extract``).
_SD_BAND = 1.25


@dataclass(frozen=True)
class EvaluatorSettings:
    """Options of the inner loop (validated on construction).

    Parameters
    ----------
    targets : tuple of str
        Forces to estimate, a subset of ``names.FORCES``.
    driving_inputs : mapping
        Per target, the condition columns that drive it; a feature is selected for
        the target by its first-order indices for these inputs.
    selection : {"mdrm", "none"}
        Feature selection by MDRM index, or every usable feature of the set.
    threshold : float
        Score (sum of first-order indices over the driving inputs) a feature must
        reach; 0.6 is the paper's lower bound of "moderate" sensitivity.
    fallback_k : int
        Number of best-scored features used when none reaches the threshold.
    estimator : mapping
        Parameters of :class:`placement.estimator.RBFNetworkRegressor`; empty (the
        default) means :data:`placement.estimator.STUDY_DEFAULT`, ``{"method":
        "exact", "spread": "auto", "spread_factors": (16.0,), "ridge": "auto"}``
        (~4 ms per fit at 200 training samples; see the estimator's "Speed and the
        study default").  A non-empty mapping is passed as is, so unnamed
        parameters take the estimator's own defaults (``method="newrb"``,
        ``spread=0.85``: the paper's network is ``{"method": "newrb", "spread": 0.85}``).
    split : {"holdout", "kfold"}
    test_fraction : float
        Holdout test share; the paper's 0.2.
    n_repeats : int
        Repeated holdout splits (or k-fold repeats); metrics are averaged.
    n_folds : int
    mre_threshold : float
        Samples whose true force is below this fraction of max |F| on the training
        rows are left out of the MRE (relative error is meaningless near zero).
    noise : bool
        Apply the sensor measurement (noise, range, rate); False uses clean curves.
    seed : int
        Seed of the splits and of every noise realisation.
    feature_kinds : tuple of str, optional
        Keep only features whose short name (after ``position.response.``) is listed,
        e.g. :data:`PAPER_FEATURE_KINDS`; None (default) keeps every extracted one.
    threads : int
        Estimator fits run side by side (:class:`placement.fitting.FitPool`):
        the fits of one set (every target and pool split, and the validation
        refit) are independent and release the GIL in LAPACK, so they overlap;
        prediction and scoring stay in the calling thread.  The numbers do not
        change.  Default 1; a study uses its cores (``evaluation.threads: auto``).
    fold_models : {"pool", "refit"}
        Where the pool score's held-out predictions come from.  ``"pool"`` (the
        default): the network fitted on the whole pool, each fold's targets
        withheld from its output layer, in closed form from that one fit
        (:meth:`placement.estimator.RBFNetworkRegressor.fit_folds`: same input
        scaling, centres, spread and ridge, the ridge chosen by LOO on the pool);
        the same fit is the validation refit.  ``"refit"``: a network fitted
        from scratch on each fold's training conditions (its own scaling, spread
        and ridge), as any other estimator is.  An estimator without a closed
        form (``newrb``, ``ols``, ridge 0, a prototype) always refits.
    blas_threads : int or None
        BLAS/LAPACK threads while fitting (``threadpoolctl``); default 1, because the
        inner loop's matrices (~200 × 200) lose to threading overhead, most of all on
        a loaded machine or with several search workers.  None leaves BLAS alone.
    validation_fraction : float
        Share of the conditions held out once as the *validation block* (see
        "Search pool and validation block" in the module docstring); 0 (the
        default of a bare evaluator) scores on every condition and reports no
        validated error.  A study uses 0.2.
    validation_seed : int, optional
        Seed of the pool/validation split and of the validation block's own sensor
        noise; by default derived from ``seed``.
    n_bootstrap : int
        Resamples of the validation conditions for the interval.
    confidence : float
        Coverage of the validated error's bootstrap interval (0.95).
    windows : {"estimated", "rated", "oracle"}
        Where feature windows and sub-area edges come from
        (:mod:`placement.features`): each measured curve's own contact-length
        estimate (default), the rated contact length, or the simulator's true one
        (``"oracle"``: the car does not know it; for comparison only).  Use the
        same for :func:`feature_indices`.
    """

    targets: tuple[str, ...] = ("Fx", "Fy")
    driving_inputs: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: dict(_DRIVING_DEFAULT))
    selection: str = "mdrm"
    threshold: float = 0.6
    fallback_k: int = 8
    estimator: Mapping[str, Any] = field(default_factory=dict)
    split: str = "holdout"
    test_fraction: float = 0.2
    n_repeats: int = 1
    n_folds: int = 5
    mre_threshold: float = 0.05
    noise: bool = True
    seed: int = 0
    feature_kinds: tuple[str, ...] | None = None
    threads: int = 1
    fold_models: str = "pool"
    blas_threads: int | None = 1
    validation_fraction: float = 0.0
    validation_seed: int | None = None
    n_bootstrap: int = 2000
    confidence: float = 0.95
    windows: str = "estimated"

    def __post_init__(self) -> None:
        targets = (self.targets,) if isinstance(self.targets, str) else tuple(self.targets)
        if not targets or len(set(targets)) != len(targets) or any(t not in FORCES for t in targets):
            raise ConfigError(f"evaluator.targets: expected distinct forces from {list(FORCES)}, got {list(targets)}")
        driving = {**_DRIVING_DEFAULT, **{k: tuple([v] if isinstance(v, str) else v) for k, v in dict(self.driving_inputs).items()}}
        for force, inputs in driving.items():
            if force not in FORCES:
                raise ConfigError(f"evaluator.driving_inputs: unknown force {force!r}; valid: {list(FORCES)}")
            bad = [i for i in inputs if i not in CONDITION_COLUMNS]
            if not inputs or bad:
                raise ConfigError(
                    f"evaluator.driving_inputs.{force}: expected condition columns from {list(CONDITION_COLUMNS)}, got {list(inputs)}"
                )
        if self.selection not in ("mdrm", "none"):
            raise ConfigError(f"evaluator.selection: unknown {self.selection!r}; use 'mdrm' or 'none'")
        if not (isinstance(self.threshold, (int, float)) and math.isfinite(self.threshold)):
            raise ConfigError(f"evaluator.threshold: expected a finite number (0.6 = moderate), got {self.threshold!r}")
        for name, minimum in (("fallback_k", 1), ("n_repeats", 1), ("n_folds", 2), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
                raise ConfigError(f"evaluator.{name}: expected an integer >= {minimum}, got {value!r}")
        from .features import WINDOW_MODES

        if self.windows not in WINDOW_MODES:
            raise ConfigError(f"evaluator.windows: unknown {self.windows!r}; use one of {list(WINDOW_MODES)} ('estimated' is measurable)")
        if self.fold_models not in FOLD_MODELS:
            raise ConfigError(f"evaluation.fold_models: unknown {self.fold_models!r}; use one of {list(FOLD_MODELS)}")
        if self.split not in ("holdout", "kfold"):
            raise ConfigError(f"evaluator.split: unknown {self.split!r}; use 'holdout' or 'kfold'")
        if not (0.0 < float(self.test_fraction) < 1.0):
            raise ConfigError(f"evaluator.test_fraction: expected a number in (0, 1), got {self.test_fraction!r}")
        if not (math.isfinite(float(self.mre_threshold)) and 0.0 <= float(self.mre_threshold) < 1.0):
            raise ConfigError(f"evaluator.mre_threshold: expected a fraction in [0, 1), got {self.mre_threshold!r}")
        if not isinstance(self.estimator, Mapping):
            raise ConfigError(f"evaluator.estimator: expected a mapping of RBFNetworkRegressor parameters, got {self.estimator!r}")
        if not (isinstance(self.validation_fraction, (int, float)) and 0.0 <= float(self.validation_fraction) < 0.9):
            raise ConfigError(
                f"evaluation.validation_fraction: expected a fraction in [0, 0.9) (0.2 = a fifth held out), got {self.validation_fraction!r}"
            )
        if self.validation_seed is not None and (
            isinstance(self.validation_seed, bool) or not isinstance(self.validation_seed, (int, np.integer)) or self.validation_seed < 0
        ):
            raise ConfigError(f"evaluator.validation_seed: expected an integer >= 0 or None, got {self.validation_seed!r}")
        if isinstance(self.n_bootstrap, bool) or not isinstance(self.n_bootstrap, (int, np.integer)) or self.n_bootstrap < 100:
            raise ConfigError(f"evaluation.n_bootstrap: expected an integer >= 100, got {self.n_bootstrap!r}")
        if not (isinstance(self.confidence, (int, float)) and 0.5 <= float(self.confidence) < 1.0):
            raise ConfigError(f"evaluation.confidence: expected a level in [0.5, 1), e.g. 0.95, got {self.confidence!r}")
        if isinstance(self.threads, bool) or not isinstance(self.threads, (int, np.integer)) or self.threads < 1:
            raise ConfigError(f"evaluation.threads: expected an integer >= 1, got {self.threads!r}")
        if self.blas_threads is not None and (
            isinstance(self.blas_threads, bool) or not isinstance(self.blas_threads, (int, np.integer)) or self.blas_threads < 1
        ):
            raise ConfigError(f"evaluator.blas_threads: expected an integer >= 1 or None, got {self.blas_threads!r}")
        if self.feature_kinds is not None:
            kinds = (self.feature_kinds,) if isinstance(self.feature_kinds, str) else tuple(self.feature_kinds)
            if not kinds or any(not isinstance(k, str) or "." in k for k in kinds):
                raise ConfigError(
                    f"evaluator.feature_kinds: expected short feature names such as 'h0' or 'S1', got {self.feature_kinds!r}"
                )
            object.__setattr__(self, "feature_kinds", kinds)
        object.__setattr__(self, "targets", targets)
        object.__setattr__(self, "driving_inputs", MappingProxyType(driving))
        from .estimator import STUDY_DEFAULT

        object.__setattr__(self, "estimator", MappingProxyType(dict(self.estimator) or dict(STUDY_DEFAULT)))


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


@dataclass(frozen=True)
class _Block:
    """Features of one channel as measured by ``count`` sensors (or clean)."""

    names: tuple[str, ...]
    values: np.ndarray  # (n_conditions, n_features), read-only
    warnings: Counter


def _count_warnings(record: list[warnings.WarningMessage], into: Counter) -> None:
    """Count placement warnings by class; re-issue anything else."""
    for w in record:
        if issubclass(w.category, PlacementWarning):
            into[w.category.__name__] += 1
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _nanmean_stack(stack: np.ndarray) -> np.ndarray:
    """Mean over axis 0 of the finite entries; NaN where there are none (no RuntimeWarning)."""
    finite = np.isfinite(stack)
    n = finite.sum(axis=0)
    total = np.where(finite, stack, 0.0).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, total / np.maximum(n, 1), np.nan)


class Evaluator:
    """Scores sensor sets on one data set (see the module docstring).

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
        self._pool, self._val = validation_block(len(signals), s.validation_fraction, seed=self._validation_seed())
        n = self._pool.size
        if n < 2:  # issue 22: before the fold count, which needs 2 conditions at least
            raise ConfigError(f"evaluation.validation_fraction: leaves {n} condition(s) of {len(signals)} to search on; add conditions (at least 2 in the pool) or lower it")
        if s.split == "kfold" and s.n_folds > n:
            raise ConfigError(f"evaluation.n_folds: {s.n_folds} folds for {n} conditions in the search pool; use at most {n}")
        # Splits index the search pool only: the validation block never reaches a fit.
        raw = make_splits(n, kind=s.split, test_fraction=s.test_fraction, n_repeats=s.n_repeats, n_folds=s.n_folds, seed=s.seed)
        # issue 22: every fold and the validation block must score every target (placement.folds).
        raw, self.stratified_folds = checked_splits(self._y[self._pool], raw, targets=s.targets, kind=s.split, n_folds=s.n_folds, n_repeats=s.n_repeats, test_fraction=s.test_fraction, seed=s.seed, threshold=s.mre_threshold)
        check_validation(self._y[self._pool], self._y[self._val], targets=s.targets, threshold=s.mre_threshold)
        self._splits = [(self._pool[train], self._pool[test]) for train, test in raw]
        from .metrics import bootstrap_weights, predictive_weights

        self._boot = None
        if self._val.size:
            self._boot = bootstrap_weights(self._val.size, s.n_bootstrap, np.random.SeedSequence([self._validation_seed(), 2]))
        # The pool score's spread: where the error of a block the validation block's
        # size should fall, predicted from the pool's own out-of-fold errors.
        block = self._val.size or max(1, int(np.median([test.size for _, test in self._splits])))
        self._pool_boot = predictive_weights(n, block, s.n_bootstrap, np.random.SeedSequence([self._validation_seed(), 3]))
        self._estimator = self._make_estimator(estimator)
        # Closed-form folds: each split's test rows as positions in the pool, for fit_folds.
        self._closed_form = s.fold_models == "pool" and bool(getattr(self._estimator, "closed_form_folds", False))
        where = np.full(len(signals), -1, dtype=np.intp)
        where[self._pool] = np.arange(n)
        self._pool_folds = [where[test] for _, test in self._splits]
        self._scores = self._make_scores(indices)
        self._geometry = self._make_geometry()
        self._spin = self._geometry["spin_rad_s"].to_numpy(dtype=float)
        self._radius = self._geometry["liner_radius_m"].to_numpy(dtype=float)
        # Rows whose features are extracted (None: every row).  A feature source from
        # with_signals reads only the validation block: score_on uses no other row.
        self._rows_read: np.ndarray | None = None
        self._passages: dict[tuple[str, str, int], _Block] = {}
        self._blocks: dict[tuple[str, str, int], _Block] = {}
        self._results: dict[str, EvaluationResult] = {}
        # Per (target, column tags): ((metrics, per-split MRE), counts) and ((metrics, relative errors), counts).
        self._fits: dict[tuple[str, tuple[tuple[str, int], ...]], tuple[tuple[dict[str, float], np.ndarray], Counter]] = {}
        self._validated: dict[tuple[str, tuple[tuple[str, int], ...]], tuple[tuple[dict[str, float], np.ndarray], Counter]] = {}
        # The latest pool fits, for the validation of the set being evaluated and for
        # score_on: a fitted network holds its centres (pool × features), several MB for a
        # large set, so only the most recent are kept; an evicted one is refitted, exactly.
        self._pool_models: OrderedDict[tuple[str, tuple[tuple[str, int], ...]], BaseEstimator] = OrderedDict()
        self._fitter = FitPool(s.threads)
        # Fits made ahead, side by side, for the set being evaluated: (fit key, split index or "pool").
        # Values: (model, warnings) per split or pool; (model, held-out predictions, warnings) for "folds".
        self._prefitted: dict[tuple[Any, Any], Any] = {}
        self._blas: Any = None
        if s.blas_threads is not None:
            from threadpoolctl import ThreadpoolController

            self._blas = ThreadpoolController()  # inspecting the loaded libraries once; limit() is then cheap

    # ----------------------------------------------------------------- set-up
    def _validation_seed(self) -> int:
        """Seed of the pool/validation split and the validation noise (its own stream)."""
        s = self.settings
        if s.validation_seed is not None:
            return int(s.validation_seed)
        return int(np.random.SeedSequence([s.seed, 1]).generate_state(1)[0])

    def _make_geometry(self) -> pd.DataFrame:
        """What the extraction may read per condition: measurable spin and radius,
        plus the true derived lengths in oracle mode only."""
        from .features import measurable_geometry

        sig = self.signals
        geometry = measurable_geometry(sig.derived, sig.conditions)
        if self.settings.noise and not np.isfinite(geometry["spin_rad_s"].to_numpy()).all():
            row = int(np.flatnonzero(~np.isfinite(geometry["spin_rad_s"].to_numpy()))[0])
            raise DataError(f"Evaluator: no spin_rad_s and no speed_kmh/slip_ratio at condition row {row}; the sensor noise needs the wheel spin")
        if self.settings.windows == "oracle":
            return sig.derived.assign(**{c: geometry[c].to_numpy() for c in geometry.columns})
        return geometry

    def _make_estimator(self, estimator: BaseEstimator | None) -> BaseEstimator:
        if estimator is not None:
            return clone(estimator)
        from .estimator import RBFNetworkRegressor

        try:
            proto = RBFNetworkRegressor(**dict(self.settings.estimator))
        except TypeError as exc:
            raise ConfigError(f"evaluator.estimator: {exc}; see RBFNetworkRegressor's parameters") from None
        return proto

    def _make_scores(self, indices: pd.DataFrame | None) -> dict[str, dict[str, float]]:
        """Per target, feature name → selection score (NaN where undefined)."""
        s = self.settings
        if s.selection == "none":
            return {t: {} for t in s.targets}
        if indices is None:
            raise ConfigError(
                "Evaluator: selection 'mdrm' needs indices=feature_indices(...); or set selection: none"
            )
        if not isinstance(indices, pd.DataFrame):
            raise ConfigError(f"Evaluator.indices: expected a DataFrame (features × inputs), got {type(indices).__name__}")
        scores: dict[str, dict[str, float]] = {}
        for t in s.targets:
            missing = [i for i in s.driving_inputs[t] if i not in indices.columns]
            if missing:
                raise ConfigError(
                    f"Evaluator.indices: no column {missing[0]!r} (driving input of {t}); "
                    f"the indices have {list(indices.columns)}: compute them over that input or change driving_inputs.{t}"
                )
            block = indices.loc[:, list(s.driving_inputs[t])].to_numpy(dtype=float)
            # A NaN index for any driving input leaves the score undefined.
            total = block.sum(axis=1)
            scores[t] = dict(zip(map(str, indices.index), total.tolist()))
        return scores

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
    def closed_form(self) -> bool:
        """Whether the pool score's folds come from the pool fit in closed form (``fold_models``)."""
        return self._closed_form

    @property
    def n_cached(self) -> int:
        """Number of sensor sets whose result is cached."""
        return len(self._results)

    # -------------------------------------------------------------- features
    def _passage(self, position: str, response: str, k: int) -> _Block:
        """Features of passage ``k`` of a channel (``k = -1``: the clean curve)."""
        key = (position, response, k)
        hit = self._passages.get(key)
        if hit is not None:
            return hit
        sig = self.signals
        clean = sig.sel(position, response)
        counts: Counter = Counter()
        if k < 0:
            # As features.extract does for the indices: the noise level is estimated per curve.
            names, values = self._extract(clean, position, response, None, counts)
        else:
            sensor = self.catalog.type_of_response(response)
            reading = np.empty(clean.shape, dtype=float)
            # The pool and the validation block draw their noise from separate streams,
            # so the validation readings are independent of everything the search saw.
            for rows, stream in ((self._pool, self.settings.seed), (self._val, self._validation_seed())):
                if not rows.size or (self._rows_read is not None and not np.isin(rows, self._rows_read).all()):
                    # Draws are per block (pool, validation), so a block is measured whole or not at all.
                    reading[rows] = np.nan
                    continue
                seed = np.random.SeedSequence([stream, POSITIONS.index(position), RESPONSES.index(response), k])
                with warnings.catch_warnings(record=True) as record:
                    warnings.simplefilter("always")
                    part = measure(
                        clean[rows, None, :],
                        sensor,
                        axes=(int(response[-1]),),
                        spin_rad_s=self._spin[rows],
                        radius_m=self._radius[rows],
                        angle=sig.angle,
                        rng=np.random.default_rng(seed),
                    )
                _count_warnings(record, counts)
                reading[rows] = part.values[:, 0, :]
            sd = sensor.noise + sensor.noise_rel_centripetal * self._spin**2 * self._radius
            names, values = self._extract(reading, position, response, sd, counts)
        values.setflags(write=False)
        block = _Block(tuple(names), values, counts)
        self._passages[key] = block
        return block

    def extract_passages(self, channels: Iterable[tuple[str, str, int]], *, processes: int = 1) -> int:
        """Measure and extract, ahead of the search, every passage these channels can need.

        A set's channels are otherwise measured and extracted on first use, in the
        main thread, between fits.  Given every (position, response, largest count)
        the search space can reach, the passages are made here at once, in
        ``processes`` forked processes side by side (Linux; elsewhere, or with one
        process, in this one), and the search finds them cached; search workers
        forked afterwards inherit them.  Each passage is the same deterministic
        computation from its own seed wherever it runs, so the features are the
        same bit for bit.  A passage that fails is left to its first use, which
        raises the error there.

        Returns
        -------
        int
            Passages made here (those not cached already).
        """
        from .fitting import fork_map

        ks = (lambda c: range(int(c))) if self.settings.noise else (lambda c: (-1,) if int(c) > 0 else ())
        keys = sorted({(p, r, k) for p, r, c in channels for k in ks(c)} - set(self._passages))

        def made(key: tuple[str, str, int]) -> _Block | None:
            try:
                return self._passage(*key)
            except Exception:  # left to the first use, which raises it where the set is named
                return None

        for key, block in zip(keys, fork_map(made, keys, processes)):
            if block is not None:
                block.values.setflags(write=False)  # unpickled arrays are writeable
                self._passages[key] = block
        return len(keys)

    def _extract(
        self, curves: np.ndarray, position: str, response: str, sd: np.ndarray | None, counts: Counter
    ) -> tuple[list[str], np.ndarray]:
        """Features of one channel's curves; ``sd`` the per-condition noise level or None.

        The extractor takes one noise level per call, while an accelerometer's grows
        with Ω²R.  Conditions are grouped into bands of noise level within a factor
        :data:`_SD_BAND` and each band is extracted with its largest level, so the
        significance threshold is never below a curve's own noise and at most 25 %
        above it.
        """
        from .features import extract_channel

        sig = self.signals
        kwargs = {"position": position, "response": response, "angle": sig.angle, "warn": False, "windows": self.settings.windows}
        # The bands and their noise levels come from every row, so a row's features do not
        # depend on which rows are read; each curve is extracted on its own.
        if sd is None or np.ptp(sd) <= 1e-12 * np.max(sd):
            band = np.zeros(len(curves), dtype=int)
            levels = {0: None if sd is None else float(np.max(sd))}
        else:
            band = np.floor(np.log(sd / np.min(sd)) / np.log(_SD_BAND)).astype(int)
            levels = {int(b): float(sd[band == b].max()) for b in np.unique(band)}
        read = np.ones(len(curves), dtype=bool)
        if self._rows_read is not None:
            read[:] = False
            read[self._rows_read] = True
        values = None
        names: list[str] = []
        for b, level in levels.items():
            rows = np.flatnonzero((band == b) & read)
            if not rows.size:
                continue
            whole = rows.size == len(curves)
            names, part, found = extract_channel(
                curves if whole else curves[rows],
                derived=self._geometry if whole else self._geometry.iloc[rows].reset_index(drop=True),
                noise_sd=level,
                **kwargs,
            )
            counts["FeatureWarning"] += int(sum(found.values()))
            if whole:
                return list(names), np.array(part, dtype=float)
            if values is None:
                values = np.full((len(curves), len(names)), np.nan)
            values[rows] = part
        if values is None:  # no row read
            from .features import feature_names

            names = feature_names(position, response)
            values = np.full((len(curves), len(names)), np.nan)
        return list(names), values

    def _block(self, position: str, response: str, count: int) -> _Block:
        """Features of a channel read by ``count`` sensors, averaged over passages."""
        count = 0 if not self.settings.noise else count
        key = (position, response, count)
        hit = self._blocks.get(key)
        if hit is not None:
            return hit
        if count == 0:
            block = self._passage(position, response, -1)
        else:
            parts = [self._passage(position, response, k) for k in range(count)]
            if count == 1:
                block = parts[0]
            else:
                values = _nanmean_stack(np.stack([p.values for p in parts]))
                values.setflags(write=False)
                block = _Block(parts[0].names, values, sum((p.warnings for p in parts), Counter()))
        self._blocks[key] = block
        return block

    def _check(self, sensor_set: SensorSet) -> list[tuple[str, str, int]]:
        if not isinstance(sensor_set, SensorSet):
            raise ConfigError(f"Evaluator.evaluate: expected a SensorSet, got {type(sensor_set).__name__}")
        if len(sensor_set) == 0:
            raise ConfigError("Evaluator.evaluate: empty sensor set; add at least one placement")
        channels = sensor_set.channels(self.catalog)
        have = set(self.signals.channels)
        for position, response, _ in channels:
            if (position, response) not in have:
                raise ConfigError(
                    f"Evaluator.evaluate: channel {position} {response} is not in the data; "
                    f"available: {[f'{p} {r}' for p, r in self.signals.channels]}"
                )
        return channels

    def feature_table(self, sensor_set: SensorSet) -> pd.DataFrame:
        """Measured features of a sensor set, one row per condition (NaN where not found).

        Returns
        -------
        DataFrame, shape (n_conditions, n_features)
            Columns are feature names, in channel order.
        """
        blocks = [self._block(p, r, c) for p, r, c in self._check(sensor_set)]
        return pd.DataFrame(
            np.hstack([b.values for b in blocks]), columns=[n for b in blocks for n in b.names]
        )

    # ------------------------------------------------------------- selection
    def _select(self, names: list[str], usable: np.ndarray, counts: Counter) -> tuple[dict[str, np.ndarray], dict[str, bool]]:
        """Per target, column indices into ``names`` and the fallback flag."""
        s = self.settings
        chosen: dict[str, np.ndarray] = {}
        fallback: dict[str, bool] = {}
        candidates = np.flatnonzero(usable)
        for t in s.targets:
            if s.selection == "none" or candidates.size == 0:
                chosen[t], fallback[t] = candidates, False
                continue
            table = self._scores[t]
            score = np.array([table.get(names[i], np.nan) for i in candidates], dtype=float)
            undefined = ~np.isfinite(score)
            counts["SensitivityWarning"] += int(undefined.sum())
            keep = candidates[score >= s.threshold]
            if keep.size:
                chosen[t], fallback[t] = keep, False
            elif undefined.all():
                chosen[t], fallback[t] = candidates, True
            else:
                ranked = np.argsort(np.where(undefined, np.inf, -score), kind="stable")  # undefined last
                best = ranked[: min(s.fallback_k, int((~undefined).sum()))]
                chosen[t], fallback[t] = np.sort(candidates[best]), True
        return chosen, fallback

    # ------------------------------------------------------------------- fit
    def _score(
        self, X: np.ndarray, columns: np.ndarray, j: int, counts: Counter, key: Any
    ) -> tuple[dict[str, float], tuple[np.ndarray, np.ndarray]]:
        """Metrics of target ``j`` on its columns, averaged over the pool's splits.

        The split fits are taken from :meth:`_prefit` where it made them (``key``
        is the fit's cache key), else fitted here.

        Also returns the per-split MRE (%) and the out-of-fold relative error (%)
        of every pool condition, averaged over the splits that test it (NaN where
        none does or the force is too small to count), for the pool's interval.
        """
        from .metrics import split_metrics

        if columns.size == 0:
            return {m: math.nan for m in METRIC_NAMES}, (np.full(len(self._splits), math.nan), np.full(self._pool.size, math.nan))
        y = self._y[:, j]
        Xc = X[:, columns]
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            table, rels = split_metrics(y, self._held_out(Xc, y, key, record), self._splits, threshold=self.settings.mre_threshold)
        _count_warnings(record, counts)
        # Out-of-fold relative errors per condition (summed over the splits that test it).
        tests = np.concatenate([test for _, test in self._splits])
        rel = np.concatenate(rels)
        counted = ~np.isnan(rel)
        oof_sum = np.zeros(y.size)
        oof_n = np.zeros(y.size)
        np.add.at(oof_sum, tests[counted], rel[counted])
        np.add.at(oof_n, tests[counted], 1.0)
        with np.errstate(invalid="ignore"):
            oof = np.where(oof_n > 0, oof_sum / np.maximum(oof_n, 1.0), np.nan)[self._pool]
        # A metric undefined on one split (NaN) makes the average undefined too.
        return {m: float(np.mean(table[m])) for m in METRIC_NAMES}, (table["mre"].astype(float), oof)

    def _held_out(self, Xc: np.ndarray, y: np.ndarray, key: Any, record: list) -> list[np.ndarray]:
        """Each split's test predictions, and the fits' warnings into ``record``.

        Closed form (``fold_models="pool"``): one pool fit by ``fit_folds``, which
        is also kept as the validation refit; otherwise one fit per split.  Fits
        made ahead by :meth:`_prefit` are used where there.
        """
        if self._closed_form:
            made = self._prefitted.pop((key, "folds"), None)
            if made is None:
                made = self._fitter.fit_folds_many(self._estimator, [(Xc[self._pool], y[self._pool], self._pool_folds)])[0]
            model, preds, fit_warnings = made
            record.extend(fit_warnings)
            self._keep_pool_model(key, model)
            return [np.asarray(p, dtype=float).reshape(-1) for p in preds]
        fits = [self._prefitted.pop((key, i), None) for i in range(len(self._splits))]
        missing = [i for i, f in enumerate(fits) if f is None]
        for i, f in zip(missing, self._fitter.fit_many(self._estimator, [(Xc[self._splits[i][0]], y[self._splits[i][0]]) for i in missing])):
            fits[i] = f
        out = []
        for (model, fit_warnings), (_, test) in zip(fits, self._splits):
            record.extend(fit_warnings)
            out.append(np.asarray(model.predict(Xc[test]), dtype=float).reshape(-1))
        return out

    def _validate_target(
        self, X: np.ndarray, columns: np.ndarray, j: int, counts: Counter, tags: tuple[tuple[str, int], ...]
    ) -> tuple[dict[str, float], np.ndarray]:
        """Target ``j`` refit on the whole pool and scored on the validation block.

        Returns the validation metrics and the per-condition relative errors (%, NaN
        where the force is too small to count), for the bootstrap.  A feature the
        validation curves do not show (NaN) takes its pool median, as an on-board
        estimator must do with a reading it cannot reduce; those cells are counted
        in ``n_imputed``.  The pool fit is :meth:`_pool_fit`'s (shared with
        :meth:`score_on`), keyed by the columns' ``tags``.
        """
        from .metrics import split_metrics

        pool, val = self._pool, self._val
        if columns.size == 0:
            return {m: math.nan for m in METRIC_NAMES} | {"n_imputed": 0.0}, np.full(val.size, math.nan)
        y = self._y[:, j]
        Xc = X[:, columns]
        Xv = Xc[val]
        missing = ~np.isfinite(Xv)
        if missing.any():
            Xv = np.where(missing, np.median(Xc[pool], axis=0)[None, :], Xv)
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            model, fit_warnings = self._pool_fit(self.settings.targets[j], j, list(tags), Xc)
            record.extend(fit_warnings)
            pred = np.asarray(model.predict(Xv), dtype=float).reshape(-1)
            table, (rel,) = split_metrics(y, [pred], [(pool, val)], threshold=self.settings.mre_threshold)
        _count_warnings(record, counts)
        return {m: float(table[m][0]) for m in METRIC_NAMES} | {"n_imputed": float(missing.sum())}, rel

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
        channels = self._check(sensor_set)
        blocks = [self._block(p, r, c) for p, r, c in channels]
        names = [n for b in blocks for n in b.names]
        # What a column's values depend on: its name and how many sensors read it.
        noise = self.settings.noise
        tags = [(n, c if noise else 0) for (_, _, c), b in zip(channels, blocks) for n in b.names]
        X = np.hstack([b.values for b in blocks]) if blocks else np.empty((len(self.signals), 0))
        counts: Counter = sum((b.warnings for b in blocks), Counter())
        t1 = time.perf_counter()
        # Usable features are judged on the search pool alone.
        Xp = X[self._pool]
        finite = np.isfinite(Xp).all(axis=0)
        with np.errstate(invalid="ignore"):
            varies = np.ptp(np.where(np.isfinite(Xp), Xp, 0.0), axis=0) > 0
        usable = finite & varies
        if self.settings.feature_kinds is not None:
            kinds = set(self.settings.feature_kinds)
            wanted = np.array([n.split(".", 2)[2] in kinds for n in names], dtype=bool)
            usable &= wanted
        else:
            wanted = np.ones(len(names), dtype=bool)
        chosen, fallback = self._select(names, usable, counts)
        t2 = time.perf_counter()
        metrics: dict[str, float] = {}
        with self._blas_limit():
            try:
                self._prefit(X, tags, chosen)
                per_split, oof = self._fit_targets(X, tags, chosen, metrics, counts)
                if self._val.size:
                    self._validate_targets(X, tags, chosen, metrics, counts)
            finally:
                self._prefitted.clear()
        metrics["mre"] = float(np.mean([metrics[f"mre_{t}"] for t in self.settings.targets]))
        # Spread of the pool score over the splits: the search's own uncertainty.
        metrics["mre_pool_sd"] = float(np.std(per_split.mean(axis=0), ddof=1)) if per_split.shape[1] > 1 else math.nan
        self._pool_interval(oof, metrics)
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
        import dataclasses

        if len(signals) != len(self.signals) or tuple(signals.channels) != tuple(self.signals.channels):
            raise DataError(
                f"Evaluator.with_signals: expected {len(self.signals)} conditions with the same channels, got {len(signals)}"
            )
        source = Evaluator(signals, self.catalog, dataclasses.replace(self.settings, selection="none", threads=1), estimator=self._estimator)
        source._rows_read = self._val.copy()
        return source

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
        from .metrics import force_metrics

        result = self.evaluate(sensor_set)
        out: dict[str, float] = {}
        if not self._val.size:
            out = {f"mre_{t}": math.nan for t in self.settings.targets}
            return {"mre": math.nan, **out}
        own_table = self.feature_table(sensor_set)
        # A column depends on its name and on how many sensors' passages it averages.
        counts = {(p, r): (c if self.settings.noise else 0) for p, r, c in sensor_set.channels(self.catalog)}
        other_table = source.feature_table(sensor_set)
        column = {name: i for i, name in enumerate(own_table.columns)}
        own, other = own_table.to_numpy(dtype=float), other_table.to_numpy(dtype=float)
        pool, val = self._pool, self._val
        y_val = source.signals.forces.loc[:, list(self.settings.targets)].to_numpy(dtype=float)[val]
        with self._blas_limit(), warnings.catch_warnings():
            warnings.simplefilter("ignore", PlacementWarning)
            for j, t in enumerate(self.settings.targets):
                names = list(result.features[t])
                if not names:
                    out[f"mre_{t}"] = math.nan
                    continue
                idx = [column[n] for n in names]
                Xc = own[:, idx]
                Xv = other[np.ix_(val, idx)]
                missing = ~np.isfinite(Xv)
                if missing.any():
                    Xv = np.where(missing, np.median(Xc[pool], axis=0)[None, :], Xv)
                model, fit_warnings = self._pool_fit(t, j, [(n, counts[tuple(n.split(".", 2)[:2])]) for n in names], Xc)
                _count_warnings(fit_warnings, Counter())
                pred = np.asarray(model.predict(Xv), dtype=float).reshape(-1)
                metrics = force_metrics(y_val[:, j], pred, reference=self._y[pool, j], threshold=self.settings.mre_threshold)
                out[f"mre_{t}"] = float(metrics["mre"])
        out["mre"] = float(np.mean([out[f"mre_{t}"] for t in self.settings.targets]))
        return out

    def _pool_fit(
        self, target: str, j: int, tags: list[tuple[str, int]], Xc: np.ndarray
    ) -> tuple[BaseEstimator, list[warnings.WarningMessage]]:
        """Target ``j``'s estimator fitted on the whole pool on the columns of ``Xc``, and its fit's warnings.

        Cached by the columns' (feature name, sensor count) tags, like the fits (a
        cached model has no new warnings); made ahead by :meth:`_prefit` when it can.
        """
        key = (target, tuple(tags))
        model = self._pool_models.get(key)
        if model is not None:
            self._pool_models.move_to_end(key)
            return model, []
        fitted = self._prefitted.pop((key, "pool"), None)
        if fitted is None:
            fitted = self._fitter.fit_many(self._estimator, [(Xc[self._pool], self._y[self._pool, j])])[0]
        self._keep_pool_model(key, fitted[0])
        return fitted

    def _keep_pool_model(self, key: tuple[str, tuple[tuple[str, int], ...]], model: BaseEstimator) -> None:
        """Keep ``model`` among the :data:`_POOL_MODELS_KEPT` most recent pool fits."""
        self._pool_models[key] = model
        self._pool_models.move_to_end(key)
        while len(self._pool_models) > _POOL_MODELS_KEPT:
            self._pool_models.popitem(last=False)

    def _prefit(self, X: np.ndarray, tags: list[tuple[str, int]], chosen: dict[str, np.ndarray]) -> None:
        """Every fit the set needs and the caches lack, side by side (with ``threads`` > 1).

        The results wait in ``_prefitted`` for :meth:`_score` and :meth:`_pool_fit`,
        which would otherwise fit them one after another.
        """
        if self._fitter.threads == 1:
            return
        jobs, slots = [], []
        for j, t in enumerate(self.settings.targets):
            cols = chosen[t]
            if cols.size == 0:
                continue
            key = (t, tuple(tags[i] for i in cols))
            Xc, y = X[:, cols], self._y[:, j]
            if self._closed_form:
                if key not in self._fits:
                    jobs.append((Xc[self._pool], y[self._pool], self._pool_folds))
                    slots.append((key, "folds"))
                continue
            if key not in self._fits:
                for i, (train, _) in enumerate(self._splits):
                    jobs.append((Xc[train], y[train]))
                    slots.append((key, i))
            if self._val.size and key not in self._validated and key not in self._pool_models:
                jobs.append((Xc[self._pool], y[self._pool]))
                slots.append((key, "pool"))
        if len(jobs) > 1:
            fit = self._fitter.fit_folds_many if self._closed_form else self._fitter.fit_many
            self._prefitted.update(zip(slots, fit(self._estimator, jobs)))

    def _blas_limit(self) -> Any:
        """Context limiting BLAS to ``settings.blas_threads`` (a no-op with None)."""
        if self._blas is None:
            return contextlib.nullcontext()
        return self._blas.limit(limits=int(self.settings.blas_threads), user_api="blas")

    @staticmethod
    def _memo(cache: dict, key: Any, compute: Any) -> tuple[Any, Counter]:
        """``compute(counts)`` once per key, with the warnings it counted.

        A cached answer replays its counts, so a set answered from the cache reports
        the same warnings as the set that computed it.
        """
        hit = cache.get(key)
        if hit is None:
            found: Counter = Counter()
            hit = (compute(found), found)
            cache[key] = hit
        return hit

    def _fit_targets(
        self,
        X: np.ndarray,
        tags: list[tuple[str, int]],
        chosen: dict[str, np.ndarray],
        metrics: dict[str, float],
        counts: Counter,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per target, the (cached) fit scores into ``metrics``; warnings into ``counts``.

        Returns the per-split MRE, shape (n_targets, n_splits), and the pool's
        out-of-fold relative errors, shape (n_pool, n_targets).
        """
        per_split, oof = [], []
        for j, t in enumerate(self.settings.targets):
            # Sets that differ only in channels no target uses share the fit.
            fit_key = (t, tuple(tags[i] for i in chosen[t]))
            (scores, (split_mre, rel)), fit_counts = self._memo(self._fits, fit_key, lambda c: self._score(X, chosen[t], j, c, fit_key))
            counts.update(fit_counts)
            for m, v in scores.items():
                metrics[f"{m}_{t}"] = v
            metrics[f"n_features_{t}"] = float(chosen[t].size)
            per_split.append(split_mre)
            oof.append(rel)
        return np.array(per_split), np.column_stack(oof)

    def _pool_interval(self, oof: np.ndarray, metrics: dict[str, float]) -> None:
        """``mre_pool_lo``/``_hi`` (%): where the set's validated error is predicted to fall.

        Two sources of spread, added in quadrature (they are independent):

        * *which conditions a block holds*: a predictive bootstrap of the pool's
          out-of-fold errors for a block the size of the validation block
          (:func:`~placement.metrics.predictive_weights`), asymmetric as relative
          errors are;
        * *which conditions the network was trained on*: the fold-to-fold spread
          of the pool score, ``z · mre_pool_sd`` with ``z`` the normal quantile of
          ``settings.confidence`` (1.96 at 95 %).

        Either alone is too narrow for a validated error: the bootstrap holds
        every fold's network fixed, and five fold means estimate a skewed spread
        poorly; the validation refit also trains on a quarter more conditions
        than a fold.  ``benchmarks/bench_validation.py`` measures how often the
        front's validated errors fall inside.  A single split (no fold spread)
        gives the bootstrap part alone; the lower bound is never below 0.
        """
        from scipy.stats import norm

        from .metrics import bootstrap_mre

        boot = bootstrap_mre(oof, self._pool_boot, level=self.settings.confidence)
        score = metrics["mre"]
        z = float(norm.ppf(0.5 + 0.5 * self.settings.confidence))
        fold = z * metrics["mre_pool_sd"] if math.isfinite(metrics["mre_pool_sd"]) else 0.0
        metrics["mre_pool_lo"] = max(0.0, score - math.hypot(score - boot.mean_lo, fold))
        metrics["mre_pool_hi"] = score + math.hypot(boot.mean_hi - score, fold)

    def _validate_targets(
        self,
        X: np.ndarray,
        tags: list[tuple[str, int]],
        chosen: dict[str, np.ndarray],
        metrics: dict[str, float],
        counts: Counter,
    ) -> None:
        """Validated errors of every target and their bootstrap intervals into ``metrics``.

        Keys (all %): ``mre_validation`` (mean over targets) with ``_lo``/``_hi``,
        and per target ``mre_validation_<F>`` with ``_lo``/``_hi``; also
        ``nrmse_validation_<F>``, ``n_excluded_validation_<F>`` and
        ``n_imputed_validation``.  The same resamples serve every target and every
        sensor set of the study (common random numbers).
        """
        from .metrics import bootstrap_mre

        rels = []
        imputed = 0.0
        for j, t in enumerate(self.settings.targets):
            fit_key = (t, tuple(tags[i] for i in chosen[t]))
            (scores, rel), val_counts = self._memo(
                self._validated, fit_key, lambda c: self._validate_target(X, chosen[t], j, c, fit_key[1])
            )
            counts.update(val_counts)
            metrics[f"mre_validation_{t}"] = scores["mre"]
            metrics[f"nrmse_validation_{t}"] = scores["nrmse"]
            metrics[f"n_excluded_validation_{t}"] = scores["n_excluded"]
            imputed += scores["n_imputed"]
            rels.append(rel)
        boot = bootstrap_mre(np.column_stack(rels), self._boot, level=self.settings.confidence)
        for j, t in enumerate(self.settings.targets):
            metrics[f"mre_validation_{t}_lo"] = float(boot.lo[j])
            metrics[f"mre_validation_{t}_hi"] = float(boot.hi[j])
        metrics["mre_validation"] = float(np.mean([metrics[f"mre_validation_{t}"] for t in self.settings.targets]))
        metrics["mre_validation_lo"] = boot.mean_lo
        metrics["mre_validation_hi"] = boot.mean_hi
        metrics["n_imputed_validation"] = imputed


def feature_indices(
    model: Any,
    inputs: Mapping[str, Any],
    *,
    n_nodes: int = 5,
    n_samples: int = 512,
    signals: Signals | None = None,
    windows: str = "estimated",
) -> pd.DataFrame:
    """First-order MDRM indices of every clean feature, once per study.

    Parameters
    ----------
    model : TireModel or None
        Simulates the design runs (``model.simulate(conditions, n_samples=...)``);
        unused when ``signals`` is given.
    inputs : mapping
        ``{condition column: distribution}`` (``placement.sensitivity.Uniform``
        etc.); the other condition columns stay at ``names.RATED_CONDITIONS``.
    n_nodes : int
        Gauss nodes per input (the paper's 5).
    n_samples : int
        Samples per revolution of the simulation.
    signals : Signals, optional
        Signals already simulated or measured at the design runs, in the design's
        row order (``placement.sensitivity.design(inputs, n_nodes=n_nodes)``).
    windows : {"estimated", "rated", "oracle"}
        Feature windows as in :class:`EvaluatorSettings` (pass the evaluator's, so
        that the indices describe the features the inner loop selects from).

    Returns
    -------
    DataFrame, shape (n_features, n_inputs)
        Index: feature names ``"{position}.{response}.{feature}"``; columns: the
        input names.  NaN (with a SensitivityWarning from the analysis) where an
        index is undefined, e.g. a feature whose mean is zero.

    Raises
    ------
    ConfigError
        Unknown input names, ``signals`` whose rows do not match the design, or an
        unknown ``windows``.
    """
    from . import sensitivity
    from .features import WINDOW_MODES, extract

    if windows not in WINDOW_MODES:
        raise ConfigError(f"feature_indices: unknown windows {windows!r}; use one of {list(WINDOW_MODES)}")

    bad = [k for k in inputs if k not in CONDITION_COLUMNS]
    if bad:
        raise ConfigError(f"feature_indices: unknown input {bad[0]!r}; inputs must be condition columns {list(CONDITION_COLUMNS)}")
    runs = sensitivity.design(inputs, n_nodes=n_nodes)
    if signals is None and model is None:
        raise ConfigError("feature_indices: give a model to simulate the design runs, or their signals")
    try:
        signals = sensitivity.simulate_design(runs, model, n_samples=n_samples, signals=signals)
    except DataError as exc:
        raise ConfigError(f"feature_indices: {exc}") from None
    bank = extract(signals, windows=windows)
    Y = pd.DataFrame(np.asarray(bank.values, dtype=float), columns=list(bank.names))
    result = sensitivity.analyze(runs, Y)
    return pd.DataFrame(
        np.asarray(result.S, dtype=float).reshape(len(result.outputs), len(result.inputs)),
        index=pd.Index(result.outputs, name="feature"),
        columns=pd.Index(result.inputs, name="input"),
    )
