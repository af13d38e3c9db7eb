"""The cross-validated score on the search pool, and the fit caches behind it.

Per target force one estimator is fitted (the paper trains separate networks) and
its held-out predictions on every train/test split of the pool are scored with
:func:`placement.metrics.split_metrics`; metrics are averaged over splits.  With
the study default network (``fold_models="pool"``) the split predictions come from
the one pool fit in closed form, each split's test targets withheld from its
output layer; other estimators, and ``fold_models="refit"``, fit once per split.
The fits of one set are independent and run side by side in ``settings.threads``
threads (:mod:`placement.fitting`).

A fit is cached by its selected columns (feature names and the sensor count
behind each): two sets that differ only in channels whose features a target does
not use share that target's fit, exactly (features, splits and the estimator are
deterministic).
"""

from __future__ import annotations

import math
import warnings
from collections import Counter, OrderedDict
from typing import Any, Callable, Container

import numpy as np
from sklearn.base import BaseEstimator

from ..fitting import FitPool
from ..metrics import METRIC_NAMES, split_metrics
from .measured import _count_warnings
from .settings import EvaluatorSettings

__all__ = ["PoolScorer", "memo"]

#: Pool fits kept for reuse (a set's validation and ``score_on`` of the latest sets); older ones are refitted.
_POOL_MODELS_KEPT = 64

#: A fit's cache key: (target, the (feature name, sensor count) tag of each column).
FitKey = tuple[str, tuple[tuple[str, int], ...]]


def memo(cache: dict, key: Any, compute: Callable[[Counter], Any]) -> tuple[Any, Counter]:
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


class PoolScorer:
    """Scores a set's selected columns on the search pool's splits, caching every fit.

    Parameters
    ----------
    settings : EvaluatorSettings
        ``targets``, ``mre_threshold`` and ``threads`` are read.
    y : ndarray, shape (n_conditions, n_targets)
        The true forces (N) of every condition.
    pool : ndarray of int
        Row indices of the search pool.
    val : ndarray of int
        Row indices of the validation block (whether a pool fit is needed for it).
    splits : list of (ndarray, ndarray)
        The (train, test) row indices of each split, inside the pool.
    estimator : BaseEstimator
        The unfitted prototype cloned for every fit.
    closed_form : bool
        Split predictions from the pool fit in closed form (``fit_folds``).

    Attributes
    ----------
    fits : dict
        Per fit key: ((metrics, (per-split MRE, out-of-fold relative errors)), warning counts).
    pool_models : OrderedDict
        The latest pool fits per fit key (at most ``_POOL_MODELS_KEPT``).
    prefitted : dict
        Fits made ahead for the set being scored: (fit key, split index, ``"pool"``
        or ``"folds"``) → (model, warnings) or (model, held-out predictions, warnings).
    """

    def __init__(
        self,
        settings: EvaluatorSettings,
        y: np.ndarray,
        pool: np.ndarray,
        val: np.ndarray,
        splits: list[tuple[np.ndarray, np.ndarray]],
        estimator: BaseEstimator,
        closed_form: bool,
    ) -> None:
        self.settings = settings
        self.y = y
        self.pool = pool
        self.val = val
        self.splits = splits
        self.estimator = estimator
        self.closed_form = closed_form
        # Closed-form folds: each split's test rows as positions in the pool, for fit_folds.
        where = np.full(len(y), -1, dtype=np.intp)
        where[pool] = np.arange(pool.size)
        self.pool_folds = [where[test] for _, test in splits]
        self.fits: dict[FitKey, tuple[tuple[dict[str, float], tuple[np.ndarray, np.ndarray]], Counter]] = {}
        # The latest pool fits, for the validation of the set being evaluated and for
        # score_on: a fitted network holds its centres (pool × features), several MB for a
        # large set, so only the most recent are kept; an evicted one is refitted, exactly.
        self.pool_models: OrderedDict[FitKey, BaseEstimator] = OrderedDict()
        self.fitter = FitPool(settings.threads)
        # Fits made ahead, side by side, for the set being evaluated: (fit key, split index or "pool").
        # Values: (model, warnings) per split or pool; (model, held-out predictions, warnings) for "folds".
        self.prefitted: dict[tuple[Any, Any], Any] = {}

    def score(
        self, X: np.ndarray, columns: np.ndarray, j: int, counts: Counter, key: Any
    ) -> tuple[dict[str, float], tuple[np.ndarray, np.ndarray]]:
        """Metrics of target ``j`` on its columns, averaged over the pool's splits.

        The split fits are taken from :meth:`prefit` where it made them (``key``
        is the fit's cache key), else fitted here.

        Also returns the per-split MRE (%) and the out-of-fold relative error (%)
        of every pool condition, averaged over the splits that test it (NaN where
        none does or the force is too small to count), for the pool's interval.
        """
        if columns.size == 0:
            return {m: math.nan for m in METRIC_NAMES}, (np.full(len(self.splits), math.nan), np.full(self.pool.size, math.nan))
        y = self.y[:, j]
        Xc = X[:, columns]
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            table, rels = split_metrics(y, self.held_out(Xc, y, key, record), self.splits, threshold=self.settings.mre_threshold)
        _count_warnings(record, counts)
        # Out-of-fold relative errors per condition (summed over the splits that test it).
        tests = np.concatenate([test for _, test in self.splits])
        rel = np.concatenate(rels)
        counted = ~np.isnan(rel)
        oof_sum = np.zeros(y.size)
        oof_n = np.zeros(y.size)
        np.add.at(oof_sum, tests[counted], rel[counted])
        np.add.at(oof_n, tests[counted], 1.0)
        with np.errstate(invalid="ignore"):
            oof = np.where(oof_n > 0, oof_sum / np.maximum(oof_n, 1.0), np.nan)[self.pool]
        # A metric undefined on one split (NaN) makes the average undefined too.
        return {m: float(np.mean(table[m])) for m in METRIC_NAMES}, (table["mre"].astype(float), oof)

    def held_out(self, Xc: np.ndarray, y: np.ndarray, key: Any, record: list) -> list[np.ndarray]:
        """Each split's test predictions, and the fits' warnings into ``record``.

        Closed form (``fold_models="pool"``): one pool fit by ``fit_folds``, which
        is also kept as the validation refit; otherwise one fit per split.  Fits
        made ahead by :meth:`prefit` are used where there.
        """
        if self.closed_form:
            made = self.prefitted.pop((key, "folds"), None)
            if made is None:
                made = self.fitter.fit_folds_many(self.estimator, [(Xc[self.pool], y[self.pool], self.pool_folds)])[0]
            model, preds, fit_warnings = made
            record.extend(fit_warnings)
            self.keep_pool_model(key, model)
            return [np.asarray(p, dtype=float).reshape(-1) for p in preds]
        fits = [self.prefitted.pop((key, i), None) for i in range(len(self.splits))]
        missing = [i for i, f in enumerate(fits) if f is None]
        for i, f in zip(missing, self.fitter.fit_many(self.estimator, [(Xc[self.splits[i][0]], y[self.splits[i][0]]) for i in missing])):
            fits[i] = f
        out = []
        for (model, fit_warnings), (_, test) in zip(fits, self.splits):
            record.extend(fit_warnings)
            out.append(np.asarray(model.predict(Xc[test]), dtype=float).reshape(-1))
        return out

    def pool_fit(
        self, target: str, j: int, tags: list[tuple[str, int]], Xc: np.ndarray
    ) -> tuple[BaseEstimator, list[warnings.WarningMessage]]:
        """Target ``j``'s estimator fitted on the whole pool on the columns of ``Xc``, and its fit's warnings.

        Cached by the columns' (feature name, sensor count) tags, like the fits (a
        cached model has no new warnings); made ahead by :meth:`prefit` when it can.
        """
        key = (target, tuple(tags))
        model = self.pool_models.get(key)
        if model is not None:
            self.pool_models.move_to_end(key)
            return model, []
        fitted = self.prefitted.pop((key, "pool"), None)
        if fitted is None:
            fitted = self.fitter.fit_many(self.estimator, [(Xc[self.pool], self.y[self.pool, j])])[0]
        self.keep_pool_model(key, fitted[0])
        return fitted

    def keep_pool_model(self, key: tuple[str, tuple[tuple[str, int], ...]], model: BaseEstimator) -> None:
        """Keep ``model`` among the :data:`_POOL_MODELS_KEPT` most recent pool fits."""
        self.pool_models[key] = model
        self.pool_models.move_to_end(key)
        while len(self.pool_models) > _POOL_MODELS_KEPT:
            self.pool_models.popitem(last=False)

    def prefit(
        self, X: np.ndarray, tags: list[tuple[str, int]], chosen: dict[str, np.ndarray], validated: Container[Any]
    ) -> None:
        """Every fit the set needs and the caches lack, side by side (with ``threads`` > 1).

        ``validated`` holds the fit keys whose validation is cached already (they
        need no pool fit).  The results wait in ``prefitted`` for :meth:`score` and
        :meth:`pool_fit`, which would otherwise fit them one after another.
        """
        if self.fitter.threads == 1:
            return
        jobs, slots = [], []
        for j, t in enumerate(self.settings.targets):
            cols = chosen[t]
            if cols.size == 0:
                continue
            key = (t, tuple(tags[i] for i in cols))
            Xc, y = X[:, cols], self.y[:, j]
            if self.closed_form:
                if key not in self.fits:
                    jobs.append((Xc[self.pool], y[self.pool], self.pool_folds))
                    slots.append((key, "folds"))
                continue
            if key not in self.fits:
                for i, (train, _) in enumerate(self.splits):
                    jobs.append((Xc[train], y[train]))
                    slots.append((key, i))
            if self.val.size and key not in validated and key not in self.pool_models:
                jobs.append((Xc[self.pool], y[self.pool]))
                slots.append((key, "pool"))
        if len(jobs) > 1:
            fit = self.fitter.fit_folds_many if self.closed_form else self.fitter.fit_many
            self.prefitted.update(zip(slots, fit(self.estimator, jobs)))

    def fit_targets(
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
            (scores, (split_mre, rel)), fit_counts = memo(self.fits, fit_key, lambda c: self.score(X, chosen[t], j, c, fit_key))
            counts.update(fit_counts)
            for m, v in scores.items():
                metrics[f"{m}_{t}"] = v
            metrics[f"n_features_{t}"] = float(chosen[t].size)
            per_split.append(split_mre)
            oof.append(rel)
        return np.array(per_split), np.column_stack(oof)
