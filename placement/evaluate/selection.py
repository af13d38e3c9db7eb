"""Feature selection by first-order Sobol index (MDRM), once per study and per set.

:func:`feature_indices` computes, once per study on clean features at the MDRM
design runs, the first-order index of every feature for every input.  A
:class:`FeatureSelector` turns them into one selection score per feature and
target (the sum of the indices over the target's driving inputs: the share of
the feature's variance those inputs explain alone, so a fraction too) and picks,
for each set, the usable features that reach ``settings.threshold``.

Features with NaN in any pool condition (their curve point could not be found)
or with zero range over the pool carry no information and are not usable
(counted in the metric ``n_dropped_features``).  When no usable feature reaches
the threshold, the ``fallback_k`` best-scored ones are used and ``fallback``
says so; when no usable feature has a defined score at all, every usable feature
is used (still flagged as a fallback).  A missing or NaN index is counted under
``SensitivityWarning``.
"""

from __future__ import annotations

from collections import Counter
from typing import Any, Mapping

import numpy as np
import pandas as pd

from .. import sensitivity
from ..data import Signals
from ..errors import ConfigError, DataError
from ..features import WINDOW_MODES, extract
from ..names import CONDITION_COLUMNS
from .settings import EvaluatorSettings

__all__ = ["FeatureSelector", "feature_indices"]


class FeatureSelector:
    """Per target, which of a set's usable features the estimator gets.

    Parameters
    ----------
    settings : EvaluatorSettings
        ``targets``, ``driving_inputs``, ``selection``, ``threshold``,
        ``fallback_k`` and ``feature_kinds`` are read.
    indices : DataFrame or None
        First-order indices, features × inputs (:func:`feature_indices`);
        required when ``settings.selection == "mdrm"``.

    Raises
    ------
    ConfigError
        Missing indices for MDRM selection, or indices without a driving input's column.
    """

    def __init__(self, settings: EvaluatorSettings, indices: pd.DataFrame | None) -> None:
        self.settings = settings
        self.scores = self._make_scores(indices)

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

    def usable(self, Xp: np.ndarray, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """Which columns may be selected, judged on the search pool's rows ``Xp``.

        Returns
        -------
        usable : ndarray of bool, shape (n_columns,)
            Finite on every pool row, varying over the pool, and of a wanted kind.
        wanted : ndarray of bool, shape (n_columns,)
            Of a kind in ``settings.feature_kinds`` (every column without it).
        """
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
        return usable, wanted

    def select(self, names: list[str], usable: np.ndarray, counts: Counter) -> tuple[dict[str, np.ndarray], dict[str, bool]]:
        """Per target, column indices into ``names`` and the fallback flag."""
        s = self.settings
        chosen: dict[str, np.ndarray] = {}
        fallback: dict[str, bool] = {}
        candidates = np.flatnonzero(usable)
        for t in s.targets:
            if s.selection == "none" or candidates.size == 0:
                chosen[t], fallback[t] = candidates, False
                continue
            table = self.scores[t]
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


def pooled_indices(frames: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Several tires' first-order indices, averaged over the tires: one index table.

    Each tire's indices come from its own MDRM runs (:func:`feature_indices`);
    the pooled index of a feature and input is their arithmetic mean over the
    tires where it is defined (NaN only where it is undefined on every tire), so
    each tire weighs the same whatever its spread.  Averaging indices, not runs:
    MDRM's quadrature needs each tire's runs on the same nodes, and a feature's
    share of variance is a property of one tire's response.

    Parameters
    ----------
    frames : mapping of str to DataFrame
        Per tire label, :func:`feature_indices` (features × inputs).

    Returns
    -------
    DataFrame
        Features in the first tire's order (then any the others add), inputs as columns.
    """
    tables = list(frames.values())
    if len(tables) == 1:
        return tables[0]
    order = list(dict.fromkeys(name for t in tables for name in t.index))
    stacked = pd.concat(tables, keys=list(frames), names=["tire", "feature"])
    return stacked.groupby(level="feature", sort=False).mean().reindex(order)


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
