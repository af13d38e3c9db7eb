"""The inner loop's settings: :class:`EvaluatorSettings` and the checks of its values.

Every option of the evaluation a study file can set (``evaluation:`` in
``study.yaml``, :class:`placement.config.EvaluationConfig`) is validated here once,
with a message that names the key and the fix; the other files of
:mod:`placement.evaluate` read the settings and check nothing again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from ..errors import ConfigError
from ..estimator import STUDY_DEFAULT
from ..features import WINDOW_MODES
from ..names import CONDITION_COLUMNS, FORCES

__all__ = ["FOLD_MODELS", "EvaluatorSettings"]

_DRIVING_DEFAULT: dict[str, tuple[str, ...]] = {"Fx": ("slip_ratio",), "Fy": ("slip_angle_deg",), "Fz": ("load_N",)}
#: Where the pool score's held-out predictions come from (``EvaluatorSettings.fold_models``).
FOLD_MODELS = ("pool", "refit")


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
        (its fit time: ``docs/performance.md``, "Inner loop (evaluate)"; the
        estimator's "Speed and the study default").  A non-empty mapping is passed as is, so unnamed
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
        "Search pool and validation block" in :mod:`placement.evaluate`); 0 (the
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
    validation_by : {"tire", "condition"} or None
        What the validation block and the pool's splits hold out when the signals
        label several tires (``Signals.tires``): whole tires, or conditions.  None
        (default): ``tire`` when there are several tires, else ``condition``;
        signals without labels, or with every condition on its own tire, always
        take the condition split (the same draws as before tires existed).
    hold_out : tuple of str, optional
        With ``validation_by="tire"``: the tires of the validation block, instead
        of a seeded ``validation_fraction`` of the tires.
    n_revolutions : int
        Passages averaged into each measured curve (``data.tires.n_revolutions``;
        1 for the nominal tire).  The sensor's white noise on the averaged curve has
        standard deviation ``sd / √n_revolutions``; with 1 the measurement is
        today's exactly.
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
    validation_by: str | None = None
    hold_out: tuple[str, ...] | None = None
    n_revolutions: int = 1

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
        for name, minimum in (("fallback_k", 1), ("n_repeats", 1), ("n_folds", 2), ("seed", 0), ("n_revolutions", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
                raise ConfigError(f"evaluator.{name}: expected an integer >= {minimum}, got {value!r}")
        if self.windows not in WINDOW_MODES:
            raise ConfigError(f"evaluator.windows: unknown {self.windows!r}; use one of {list(WINDOW_MODES)} ('estimated' is measurable)")
        if self.validation_by not in (None, "tire", "condition"):
            raise ConfigError(f"evaluation.validation.by: unknown {self.validation_by!r}; use 'tire' or 'condition'")
        if self.hold_out is not None:
            object.__setattr__(self, "hold_out", (self.hold_out,) if isinstance(self.hold_out, str) else tuple(str(t) for t in self.hold_out))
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
        object.__setattr__(self, "estimator", MappingProxyType(dict(self.estimator) or dict(STUDY_DEFAULT)))
