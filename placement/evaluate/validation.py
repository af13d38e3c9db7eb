"""The validation block: each set refit on the whole pool and scored on conditions the search never saw.

With ``validation_fraction > 0`` the conditions are split once
(:func:`placement.designs.validation_block`, the validation stream) into the
search pool and the validation block, which only the fit of each target on the
whole pool is scored on (``mre_validation`` with a bootstrap interval over
validation conditions; with ``fold_models="pool"`` it is the same fit whose
layer, blind to each split's test targets in turn, gives the pool score).  The
pool score's range ``mre_pool_lo``/``mre_pool_hi`` predicts, from the pool alone,
where the validated error should fall (:meth:`BlockValidation.pool_interval`).
"""

from __future__ import annotations

import math
import warnings
from collections import Counter

import numpy as np
import pandas as pd
from scipy.stats import norm

from ..errors import PlacementWarning
from ..metrics import METRIC_NAMES, bootstrap_mre, bootstrap_weights, force_metrics, predictive_weights, split_metrics
from .measured import _count_warnings
from .scoring import FitKey, PoolScorer, memo
from .settings import EvaluatorSettings

__all__ = ["BlockValidation"]


class BlockValidation:
    """Validated errors of a set's fits, the pool score's predicted range, and their resamples.

    Parameters
    ----------
    settings : EvaluatorSettings
        ``targets``, ``mre_threshold``, ``n_bootstrap`` and ``confidence`` are read.
    validation_seed : int
        Seed of the resamples (their own streams, shared by every set of the study).
    scorer : PoolScorer
        Whose pool fits the validation block scores; its true forces ``y`` (N), the
        rows of the search pool and the validation block (``pool``, ``val``; the
        block may be empty) and the pool's splits (without a validation block their
        median test size is the block size the pool interval predicts for) are read.

    Attributes
    ----------
    validated : dict
        Per fit key: ((validation metrics, relative errors), warning counts).
    """

    def __init__(
        self,
        settings: EvaluatorSettings,
        validation_seed: int,
        scorer: PoolScorer,
    ) -> None:
        self.settings = settings
        # The scorer's arrays, not copies: the two must always read the same rows.
        self.y, self.pool, self.val = scorer.y, scorer.pool, scorer.val
        pool, val, splits = scorer.pool, scorer.val, scorer.splits
        self.scorer = scorer
        s = settings
        self.boot = None
        if val.size:
            self.boot = bootstrap_weights(val.size, s.n_bootstrap, np.random.SeedSequence([validation_seed, 2]))
        # The pool score's spread: where the error of a block the validation block's
        # size should fall, predicted from the pool's own out-of-fold errors.
        block = val.size or max(1, int(np.median([test.size for _, test in splits])))
        self.pool_boot = predictive_weights(pool.size, block, s.n_bootstrap, np.random.SeedSequence([validation_seed, 3]))
        self.validated: dict[FitKey, tuple[tuple[dict[str, float], np.ndarray], Counter]] = {}

    def validate_target(
        self, X: np.ndarray, columns: np.ndarray, j: int, counts: Counter, tags: tuple[tuple[str, int], ...]
    ) -> tuple[dict[str, float], np.ndarray]:
        """Target ``j`` refit on the whole pool and scored on the validation block.

        Returns the validation metrics and the per-condition relative errors (%, NaN
        where the force is too small to count), for the bootstrap.  A feature the
        validation curves do not show (NaN) takes its pool median, as an on-board
        estimator must do with a reading it cannot reduce; those cells are counted
        in ``n_imputed``.  The pool fit is :meth:`PoolScorer.pool_fit`'s (shared with
        :meth:`score_on`), keyed by the columns' ``tags``.
        """
        pool, val = self.pool, self.val
        if columns.size == 0:
            return {m: math.nan for m in METRIC_NAMES} | {"n_imputed": 0.0}, np.full(val.size, math.nan)
        y = self.y[:, j]
        Xc = X[:, columns]
        Xv = Xc[val]
        missing = ~np.isfinite(Xv)
        if missing.any():
            Xv = np.where(missing, np.median(Xc[pool], axis=0)[None, :], Xv)
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            model, fit_warnings = self.scorer.pool_fit(self.settings.targets[j], j, list(tags), Xc)
            record.extend(fit_warnings)
            pred = np.asarray(model.predict(Xv), dtype=float).reshape(-1)
            table, (rel,) = split_metrics(y, [pred], [(pool, val)], threshold=self.settings.mre_threshold)
        _count_warnings(record, counts)
        return {m: float(table[m][0]) for m in METRIC_NAMES} | {"n_imputed": float(missing.sum())}, rel

    def pool_interval(self, oof: np.ndarray, metrics: dict[str, float]) -> None:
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
        boot = bootstrap_mre(oof, self.pool_boot, level=self.settings.confidence)
        score = metrics["mre"]
        z = float(norm.ppf(0.5 + 0.5 * self.settings.confidence))
        fold = z * metrics["mre_pool_sd"] if math.isfinite(metrics["mre_pool_sd"]) else 0.0
        metrics["mre_pool_lo"] = max(0.0, score - math.hypot(score - boot.mean_lo, fold))
        metrics["mre_pool_hi"] = score + math.hypot(boot.mean_hi - score, fold)

    def validate_targets(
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
        rels = []
        imputed = 0.0
        for j, t in enumerate(self.settings.targets):
            fit_key = (t, tuple(tags[i] for i in chosen[t]))
            (scores, rel), val_counts = memo(
                self.validated, fit_key, lambda c: self.validate_target(X, chosen[t], j, c, fit_key[1])
            )
            counts.update(val_counts)
            metrics[f"mre_validation_{t}"] = scores["mre"]
            metrics[f"nrmse_validation_{t}"] = scores["nrmse"]
            metrics[f"n_excluded_validation_{t}"] = scores["n_excluded"]
            imputed += scores["n_imputed"]
            rels.append(rel)
        boot = bootstrap_mre(np.column_stack(rels), self.boot, level=self.settings.confidence)
        for j, t in enumerate(self.settings.targets):
            metrics[f"mre_validation_{t}_lo"] = float(boot.lo[j])
            metrics[f"mre_validation_{t}_hi"] = float(boot.hi[j])
        metrics["mre_validation"] = float(np.mean([metrics[f"mre_validation_{t}"] for t in self.settings.targets]))
        metrics["mre_validation_lo"] = boot.mean_lo
        metrics["mre_validation_hi"] = boot.mean_hi
        metrics["n_imputed_validation"] = imputed

    def per_group(self, rel: np.ndarray, groups: np.ndarray, columns: list[str]) -> pd.DataFrame:
        """The validated MRE per group of validation conditions (a held-out tire), with its interval.

        Parameters
        ----------
        rel : ndarray, shape (n_validation, n_targets)
            Relative errors (%, NaN where not counted), as :meth:`validate_target` gives them.
        groups : ndarray of str, shape (n_validation,)
            Each validation condition's tire.
        columns : list of str
            The frame's columns (``tire, n_conditions, mre, mre_lo, mre_hi, mre_<F>…``).

        Notes
        -----
        The interval reuses the block's bootstrap counts on that tire's conditions
        only: each resample's ratio estimator over them is a resample of the tire's
        own conditions (their count varies as a multinomial's margin does), so no
        new stream is drawn and every set sees the same resamples.
        """
        rows = []
        for tire in dict.fromkeys(groups.tolist()):
            mask = groups == tire
            r = rel[mask]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a target without a counted condition: NaN
                per_target = np.nanmean(r, axis=0)
            boot = bootstrap_mre(r, self.boot[:, mask], level=self.settings.confidence)
            rows.append(
                {
                    "tire": tire,
                    "n_conditions": int(mask.sum()),
                    "mre": float(np.mean(per_target)),
                    "mre_lo": float(boot.mean_lo),
                    "mre_hi": float(boot.mean_hi),
                    **{f"mre_{t}": float(v) for t, v in zip(self.settings.targets, per_target)},
                }
            )
        return pd.DataFrame(rows, columns=columns)

    def score_on(
        self,
        features: dict[str, tuple[str, ...]],
        counts: dict[tuple[str, str], int],
        own_table: pd.DataFrame,
        other_table: pd.DataFrame,
        y_source: np.ndarray,
    ) -> dict[str, float]:
        """Each target's pool fit on its ``features`` scored on another source's validation rows.

        Parameters
        ----------
        features : dict
            Per target, the feature names selected for it.
        counts : dict
            Per (position, response), the sensor count behind its columns (0 without noise).
        own_table, other_table : DataFrame, shape (n_conditions, n_features)
            The set's features from this pool's signals and from the source's.
        y_source : ndarray, shape (n_conditions, n_targets)
            The source's true forces (N).

        Returns
        -------
        dict
            ``mre`` (%, mean over targets) and ``mre_<F>`` (%); NaN where a target
            has no feature.
        """
        out: dict[str, float] = {}
        column = {name: i for i, name in enumerate(own_table.columns)}
        own, other = own_table.to_numpy(dtype=float), other_table.to_numpy(dtype=float)
        pool, val = self.pool, self.val
        y_val = y_source[val]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlacementWarning)
            for j, t in enumerate(self.settings.targets):
                names = list(features[t])
                if not names:
                    out[f"mre_{t}"] = math.nan
                    continue
                idx = [column[n] for n in names]
                Xc = own[:, idx]
                Xv = other[np.ix_(val, idx)]
                missing = ~np.isfinite(Xv)
                if missing.any():
                    Xv = np.where(missing, np.median(Xc[pool], axis=0)[None, :], Xv)
                model, fit_warnings = self.scorer.pool_fit(t, j, [(n, counts[tuple(n.split(".", 2)[:2])]) for n in names], Xc)
                _count_warnings(fit_warnings, Counter())
                pred = np.asarray(model.predict(Xv), dtype=float).reshape(-1)
                metrics = force_metrics(y_val[:, j], pred, reference=self.y[pool, j], threshold=self.settings.mre_threshold)
                out[f"mre_{t}"] = float(metrics["mre"])
        out["mre"] = float(np.mean([out[f"mre_{t}"] for t in self.settings.targets]))
        return out
