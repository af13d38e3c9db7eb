"""Error metrics of a force estimate: thresholded MRE, NRMSE, largest error, R².

Why the paper's MRE is not reported literally
---------------------------------------------
The reference paper scores its networks by the test *mean relative error*

    MRE = 100 % · (1/n) Σ_i |F̂_i − F_i| / |F_i|.

It divides by the true force, so it is undefined where ``F_i = 0`` and explodes
near it: the paper's own design contains free-rolling conditions (0 % slip ratio,
0° slip angle), and in the pure-slip-angle runs ``Fx`` is only the rolling
resistance, in the pure-slip-ratio runs ``Fy`` is almost zero.  A 10 N error on a
1e-12 N force is a 1e15 % relative error, and one such sample decides the mean.
The published 1.42 % / 1.10 % are only possible if such samples were excluded
or the relative error was taken differently; the paper does not say.

What we report instead (all per force, over the test samples):

``mre``
    the MRE over the samples whose true force is *not small*:
    ``|F_i| > threshold · max|F_reference|`` (default threshold 5 %; the evaluator
    passes the *training* forces as the reference so the cut does not depend on
    which samples landed in the test set).  ``n_excluded`` says how many test
    samples the cut removed; it must be read with the number.
``nrmse``
    the RMS error in % of the range of the true test forces: defined at zero
    force, scale-free, comparable between ``Fx``, ``Fy`` and ``Fz``; this is what
    most intelligent-tire papers report (NRMS), and the preferred headline.
``max_abs_error``, ``mae``, ``rmse``
    in N: the worst case an engineer has to design a controller around, and the
    plain averages.
``r2``
    the coefficient of determination (1 is perfect, 0 is the mean predictor).

Limits: an MRE with every sample excluded, an NRMSE on a constant true force and
an R² on a constant true force are undefined; they are NaN with a
:class:`MetricWarning`, never an exception.  Non-finite *predictions* (a method
limit upstream) give NaN metrics with a warning; non-finite *true* forces are
bad data and raise :class:`~placement.errors.DataError`.

Every helper is vectorised over outputs: ``y`` of shape ``(n_samples,)`` gives a
float, ``(n_samples, n_outputs)`` gives an array of ``n_outputs`` values.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ConfigError, DataError, PlacementWarning
from .names import FORCES

__all__ = [
    "MetricWarning",
    "METRIC_NAMES",
    "mre",
    "nrmse",
    "max_abs_error",
    "mae",
    "rmse",
    "r2",
    "force_metrics",
    "force_metrics_table",
    "split_metrics",
    "relative_errors",
    "bootstrap_mre",
    "bootstrap_weights",
    "predictive_weights",
    "BootstrapMRE",
]

#: Keys of the dictionary returned by :func:`force_metrics`, in report order.
METRIC_NAMES: tuple[str, ...] = ("mre", "n_excluded", "nrmse", "max_abs_error", "r2", "mae", "rmse")


class MetricWarning(PlacementWarning):
    """A metric is undefined for this data (every sample excluded, constant truth) and is NaN."""


def _as_2d(name: str, values: ArrayLike) -> NDArray[np.float64]:
    """Return ``values`` as a float64 (n_samples, n_outputs) array (a copy, never the caller's)."""
    try:
        array = np.array(values, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name}: cannot convert to a float array ({exc}); pass numbers in N") from None
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2:
        raise DataError(f"{name}: expected shape (n_samples,) or (n_samples, n_outputs), got {array.shape}")
    if array.shape[0] == 0 or array.shape[1] == 0:
        raise DataError(f"{name}: empty array of shape {array.shape}; pass at least one sample")
    return array


def _check_truth(name: str, array: NDArray[np.float64]) -> None:
    bad = ~np.isfinite(array)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise DataError(f"{name}: non-finite value at row {row}, column {col}; remove or repair that sample")


def _prepare(
    y_true: ArrayLike, y_pred: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], bool]:
    """Validate a (truth, prediction) pair; return 2-D copies, per-output 'prediction finite' flags, 1-D flag."""
    one_d = np.ndim(y_true) == 1
    true = _as_2d("y_true", y_true)
    pred = _as_2d("y_pred", y_pred)
    if pred.shape != true.shape:
        raise DataError(
            f"y_pred: shape {np.shape(y_pred)} does not match y_true {np.shape(y_true)}; "
            "pass one prediction per true value"
        )
    _check_truth("y_true", true)
    finite = np.isfinite(pred).all(axis=0)
    if not finite.all():
        warnings.warn(
            f"y_pred has non-finite values in {int((~finite).sum())} output(s); their metrics are NaN",
            MetricWarning,
            stacklevel=3,
        )
    return true, pred, finite, one_d


def _out(values: NDArray[np.float64], one_d: bool) -> float | NDArray[np.float64]:
    return float(values[0]) if one_d else values


def _check_threshold(threshold: float) -> float:
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float, np.floating, np.integer)):
        raise ConfigError(f"threshold: expected a number in [0, 1), got {threshold!r}")
    value = float(threshold)
    if not (math.isfinite(value) and 0.0 <= value < 1.0):
        raise ConfigError(f"threshold: {threshold!r} is outside [0, 1); use e.g. 0.05 for 5 % of the largest |F|")
    return value


def _mre_arrays(
    true: NDArray[np.float64],
    pred: NDArray[np.float64],
    finite: NDArray[np.bool_],
    reference: ArrayLike | None,
    threshold: float,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    threshold = _check_threshold(threshold)
    if reference is None:
        ref = true
    else:
        ref = _as_2d("reference", reference)
        if ref.shape[1] != true.shape[1]:
            raise DataError(
                f"reference: {ref.shape[1]} output column(s) but y_true has {true.shape[1]}; "
                "pass the training forces of the same outputs"
            )
        _check_truth("reference", ref)
    cut = threshold * np.max(np.abs(ref), axis=0)  # (n_outputs,)
    kept = np.abs(true) > cut  # strict: a zero force is excluded even with threshold 0
    n_kept = kept.sum(axis=0)
    n_excluded = (true.shape[0] - n_kept).astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(kept, np.abs(pred - true) / np.where(kept, np.abs(true), 1.0), 0.0)
        value = 100.0 * rel.sum(axis=0) / n_kept
    value = np.where((n_kept > 0) & finite, value, np.nan)
    if (n_kept == 0).any():
        warnings.warn(
            f"MRE undefined: every sample has |F| <= {threshold:g}·max|F_reference| in "
            f"{int((n_kept == 0).sum())} output(s); reported as NaN (use nrmse)",
            MetricWarning,
            stacklevel=3,
        )
    return value, n_excluded


def mre(
    y_true: ArrayLike,
    y_pred: ArrayLike,
    *,
    reference: ArrayLike | None = None,
    threshold: float = 0.05,
) -> tuple[float | NDArray[np.float64], int | NDArray[np.int64]]:
    """Mean relative error in % over the samples whose true force is not small.

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples,) or (n_samples, n_outputs)
        True and estimated forces (any consistent unit, e.g. N).
    reference : array_like, shape (n_ref,) or (n_ref, n_outputs), optional
        Forces that set the cut, normally the *training* forces; defaults to ``y_true``.
    threshold : float, default 0.05
        A sample counts when ``|F| > threshold · max|reference|`` (strict, so zero
        forces never count).  In [0, 1).

    Returns
    -------
    mre : float or ndarray, shape (n_outputs,)
        ``100 · mean(|ŷ − y| / |y|)`` over the counted samples, in %; NaN with a
        :class:`MetricWarning` where no sample counts.
    n_excluded : int or ndarray of int, shape (n_outputs,)
        Number of samples the cut removed.
    """
    true, pred, finite, one_d = _prepare(y_true, y_pred)
    value, n_excluded = _mre_arrays(true, pred, finite, reference, threshold)
    if one_d:
        return float(value[0]), int(n_excluded[0])
    return value, n_excluded


def _undefined(mask: NDArray[np.bool_], what: str) -> None:
    if mask.any():
        warnings.warn(
            f"{what} undefined: the true force is constant in {int(mask.sum())} output(s); reported as NaN",
            MetricWarning,
            stacklevel=4,
        )


def _nrmse(true: NDArray[np.float64], pred: NDArray[np.float64], finite: NDArray[np.bool_]) -> NDArray[np.float64]:
    span = np.ptp(true, axis=0)
    _undefined(span == 0, "NRMSE")
    with np.errstate(divide="ignore", invalid="ignore"):
        value = 100.0 * np.sqrt(np.mean((pred - true) ** 2, axis=0)) / span
    return np.where((span > 0) & finite, value, np.nan)


def _r2(true: NDArray[np.float64], pred: NDArray[np.float64], finite: NDArray[np.bool_]) -> NDArray[np.float64]:
    ss_tot = np.sum((true - true.mean(axis=0)) ** 2, axis=0)
    _undefined(ss_tot == 0, "R²")
    with np.errstate(divide="ignore", invalid="ignore"):
        value = 1.0 - np.sum((pred - true) ** 2, axis=0) / ss_tot
    return np.where((ss_tot > 0) & finite, value, np.nan)


def nrmse(y_true: ArrayLike, y_pred: ArrayLike) -> float | NDArray[np.float64]:
    """Root-mean-square error in % of the range ``max(y_true) − min(y_true)``.

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples,) or (n_samples, n_outputs)

    Returns
    -------
    float or ndarray, shape (n_outputs,)
        In %; NaN with a :class:`MetricWarning` where ``y_true`` is constant.
    """
    true, pred, finite, one_d = _prepare(y_true, y_pred)
    return _out(_nrmse(true, pred, finite), one_d)


def max_abs_error(y_true: ArrayLike, y_pred: ArrayLike) -> float | NDArray[np.float64]:
    """Largest absolute error, in the unit of the forces (N).

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples,) or (n_samples, n_outputs)

    Returns
    -------
    float or ndarray, shape (n_outputs,)
    """
    true, pred, finite, one_d = _prepare(y_true, y_pred)
    return _out(np.where(finite, np.max(np.abs(pred - true), axis=0), np.nan), one_d)


def mae(y_true: ArrayLike, y_pred: ArrayLike) -> float | NDArray[np.float64]:
    """Mean absolute error, in the unit of the forces (N).

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples,) or (n_samples, n_outputs)

    Returns
    -------
    float or ndarray, shape (n_outputs,)
    """
    true, pred, finite, one_d = _prepare(y_true, y_pred)
    return _out(np.where(finite, np.mean(np.abs(pred - true), axis=0), np.nan), one_d)


def rmse(y_true: ArrayLike, y_pred: ArrayLike) -> float | NDArray[np.float64]:
    """Root-mean-square error, in the unit of the forces (N).

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples,) or (n_samples, n_outputs)

    Returns
    -------
    float or ndarray, shape (n_outputs,)
    """
    true, pred, finite, one_d = _prepare(y_true, y_pred)
    return _out(np.where(finite, np.sqrt(np.mean((pred - true) ** 2, axis=0)), np.nan), one_d)


def r2(y_true: ArrayLike, y_pred: ArrayLike) -> float | NDArray[np.float64]:
    """Coefficient of determination ``1 − SS_res / SS_tot`` (1 perfect, 0 the mean predictor).

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples,) or (n_samples, n_outputs)

    Returns
    -------
    float or ndarray, shape (n_outputs,)
        NaN with a :class:`MetricWarning` where ``y_true`` is constant (scikit-learn
        would return 0 or 1 there; a number would hide that the score is meaningless).
    """
    true, pred, finite, one_d = _prepare(y_true, y_pred)
    return _out(_r2(true, pred, finite), one_d)


def _all_metrics(
    true: NDArray[np.float64],
    pred: NDArray[np.float64],
    finite: NDArray[np.bool_],
    reference: ArrayLike | None,
    threshold: float,
) -> dict[str, NDArray[np.float64] | NDArray[np.int64]]:
    value, n_excluded = _mre_arrays(true, pred, finite, reference, threshold)
    err = pred - true
    nan = np.nan
    return {
        "mre": value,
        "n_excluded": n_excluded,
        "nrmse": _nrmse(true, pred, finite),
        "max_abs_error": np.where(finite, np.max(np.abs(err), axis=0), nan),
        "r2": _r2(true, pred, finite),
        "mae": np.where(finite, np.mean(np.abs(err), axis=0), nan),
        "rmse": np.where(finite, np.sqrt(np.mean(err**2, axis=0)), nan),
    }


def force_metrics(
    y_true: ArrayLike,
    y_pred: ArrayLike,
    *,
    reference: ArrayLike | None = None,
    threshold: float = 0.05,
) -> dict[str, float]:
    """All error metrics of one force estimate.

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples,)
        True and estimated force of the test samples, in N.
    reference : array_like, shape (n_ref,), optional
        Forces that set the MRE cut, normally the training forces; defaults to ``y_true``.
    threshold : float, default 0.05
        MRE counts samples with ``|F| > threshold · max|reference|``.

    Returns
    -------
    dict
        ``mre`` (%), ``n_excluded`` (int, samples left out of the MRE), ``nrmse``
        (% of the range of ``y_true``), ``max_abs_error`` (N), ``r2`` (–), ``mae``
        (N), ``rmse`` (N); keys in :data:`METRIC_NAMES` order.  Undefined values are
        NaN with a :class:`MetricWarning`.
    """
    if np.ndim(y_true) == 2 and np.shape(y_true)[1] == 1:
        y_true = np.asarray(y_true)[:, 0]
        y_pred = np.asarray(y_pred).reshape(-1)
    if np.ndim(y_true) != 1:
        raise DataError(
            f"y_true: force_metrics takes one force of shape (n_samples,), got {np.shape(y_true)}; "
            "use force_metrics_table for several"
        )
    if reference is not None and np.ndim(reference) == 2 and np.shape(reference)[1] == 1:
        reference = np.asarray(reference)[:, 0]
    true, pred, finite, _ = _prepare(y_true, y_pred)
    table = _all_metrics(true, pred, finite, reference, threshold)
    return {key: (int(table[key][0]) if key == "n_excluded" else float(table[key][0])) for key in METRIC_NAMES}


def force_metrics_table(
    y_true: ArrayLike,
    y_pred: ArrayLike,
    *,
    names: Sequence[str] | None = None,
    reference: ArrayLike | None = None,
    threshold: float = 0.05,
) -> dict[str, dict[str, float]]:
    """:func:`force_metrics` for several forces at once, vectorised over the columns.

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples, n_forces)
        True and estimated forces, in N.
    names : sequence of str, optional
        One name per column; defaults to ``FORCES[:n_forces]`` (``Fx``, ``Fy``, ``Fz``).
    reference : array_like, shape (n_ref, n_forces), optional
        Forces that set the MRE cut, normally the training forces.
    threshold : float, default 0.05

    Returns
    -------
    dict
        ``{name: {metric: value}}`` with the metrics of :func:`force_metrics`.
    """
    true, pred, finite, _ = _prepare(y_true, y_pred)
    n_out = true.shape[1]
    if names is None:
        if n_out > len(FORCES):
            raise DataError(f"names: {n_out} force columns but only {len(FORCES)} default names; pass names=")
        names = FORCES[:n_out]
    names = list(names)
    if len(names) != n_out:
        raise DataError(f"names: {len(names)} name(s) for {n_out} force column(s); pass one name per column")
    table = _all_metrics(true, pred, finite, reference, threshold)
    return {
        name: {key: (int(table[key][j]) if key == "n_excluded" else float(table[key][j])) for key in METRIC_NAMES}
        for j, name in enumerate(names)
    }


def split_metrics(
    y: ArrayLike,
    preds: Sequence[ArrayLike],
    splits: Sequence[tuple[ArrayLike, ArrayLike]],
    *,
    threshold: float = 0.05,
) -> tuple[dict[str, NDArray[np.float64]], list[NDArray[np.float64]]]:
    """:func:`force_metrics` and :func:`relative_errors` of one force on every split at once.

    The inner loop scores each sensor set on every split of the pool; one pass over
    the concatenated test rows replaces a call per split (the same values, to
    rounding, and the same :class:`MetricWarning` per split).  A split whose true
    force is constant has no NRMSE and no R² (NaN), decided on its range, where
    :func:`force_metrics`' rounding of the mean may leave a meaningless R².

    Parameters
    ----------
    y : array_like, shape (n,)
        True force of every condition, in N (finite).
    preds : sequence of array_like
        Per split, the prediction of its test rows, shape (len(test),), in N.
    splits : sequence of (train, test)
        Index arrays into ``y``; split ``i``'s MRE cut is
        ``threshold · max|y[train]|``.
    threshold : float, default 0.05

    Returns
    -------
    metrics : dict
        :data:`METRIC_NAMES` → ndarray of shape (n_splits,) (``n_excluded`` as int).
    rel : list of ndarray
        Per split, ``relative_errors(y[test], pred, reference=y[train])[:, 0]`` (%).

    Raises
    ------
    DataError
        A prediction of the wrong length, a non-finite ``y``, an empty test set.
    """
    threshold = _check_threshold(threshold)
    truth = np.asarray(y, dtype=np.float64).reshape(-1)
    _check_truth("y", truth[:, None])
    tests = [np.asarray(test, dtype=np.intp).reshape(-1) for _, test in splits]
    if len(preds) != len(tests):
        raise DataError(f"split_metrics: {len(preds)} prediction(s) for {len(tests)} split(s)")
    sizes = np.array([t.size for t in tests], dtype=np.int64)
    if (sizes == 0).any():
        raise DataError("split_metrics: a split has no test row; every split needs at least one")
    pred_list = [np.asarray(p, dtype=np.float64).reshape(-1) for p in preds]
    for i, (p, t) in enumerate(zip(pred_list, tests)):
        if p.size != t.size:
            raise DataError(f"split_metrics: split {i} has {t.size} test row(s) but {p.size} prediction(s)")
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    true = truth[np.concatenate(tests)]
    pred = np.concatenate(pred_list)
    cut = threshold * np.array([np.max(np.abs(truth[np.asarray(train, dtype=np.intp)])) for train, _ in splits])
    seg_cut = np.repeat(cut, sizes)
    finite_rows = np.isfinite(pred)
    finite = np.logical_and.reduceat(finite_rows, starts)
    kept = np.abs(true) > seg_cut
    n_kept = np.add.reduceat(kept.astype(np.int64), starts)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        err = pred - true
        abs_err = np.abs(err)
        safe = np.where(kept, np.abs(true), 1.0)
        rel_frac = np.where(kept, abs_err / safe, 0.0)
        value = 100.0 * np.add.reduceat(rel_frac, starts) / n_kept
        sq = np.add.reduceat(err * err, starts)
        mean_sq = sq / sizes
        hi = np.maximum.reduceat(true, starts)
        lo = np.minimum.reduceat(true, starts)
        span = hi - lo
        mean_true = np.add.reduceat(true, starts) / sizes
        dev = true - np.repeat(mean_true, sizes)
        ss_tot = np.where(span > 0, np.add.reduceat(dev * dev, starts), 0.0)
        out: dict[str, NDArray[np.float64]] = {
            "mre": np.where((n_kept > 0) & finite, value, np.nan),
            "n_excluded": (sizes - n_kept).astype(np.int64),
            "nrmse": np.where((span > 0) & finite, 100.0 * np.sqrt(mean_sq) / np.where(span > 0, span, 1.0), np.nan),
            "max_abs_error": np.where(finite, np.maximum.reduceat(abs_err, starts), np.nan),
            "r2": np.where((ss_tot > 0) & finite, 1.0 - sq / np.where(ss_tot > 0, ss_tot, 1.0), np.nan),
            "mae": np.where(finite, np.add.reduceat(abs_err, starts) / sizes, np.nan),
            "rmse": np.where(finite, np.sqrt(mean_sq), np.nan),
        }
        rel_all = np.where(kept, np.where(finite_rows, 100.0 * abs_err / safe, np.inf), np.nan)
    # One warning per split and cause, as force_metrics would issue.
    for _ in range(int((~finite).sum())):
        warnings.warn("y_pred has non-finite values in 1 output(s); their metrics are NaN", MetricWarning, stacklevel=2)
    for _ in range(int((n_kept == 0).sum())):
        warnings.warn(
            f"MRE undefined: every sample has |F| <= {threshold:g}·max|F_reference| in 1 output(s); reported as NaN (use nrmse)",
            MetricWarning,
            stacklevel=2,
        )
    for _ in range(int((span == 0).sum())):
        for what in ("NRMSE", "R²"):
            warnings.warn(f"{what} undefined: the true force is constant in 1 output(s); reported as NaN", MetricWarning, stacklevel=2)
    return out, np.split(rel_all, np.cumsum(sizes)[:-1])


# ---------------------------------------------------------------- validation intervals


def relative_errors(
    y_true: ArrayLike,
    y_pred: ArrayLike,
    *,
    reference: ArrayLike,
    threshold: float = 0.05,
) -> NDArray[np.float64]:
    """Per-sample relative errors in %, NaN where the sample is left out of the MRE.

    The same cut as :func:`mre` (``|F| > threshold · max|reference|``), so that the
    mean of the finite entries of a column is that column's MRE.

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n_samples, n_outputs) or (n_samples,)
        True and estimated forces, in N.
    reference : array_like
        Forces that set the cut (the training forces), same columns.
    threshold : float, default 0.05

    Returns
    -------
    ndarray, shape (n_samples, n_outputs)
        ``100 · |ŷ − y| / |y|`` (%) for counted samples, NaN for excluded ones.
        A non-finite prediction gives ``inf`` (the sample counts and its error is
        unbounded), so an MRE over it is not silently finite.
    """
    true = _as_2d("y_true", y_true)
    pred = _as_2d("y_pred", y_pred)
    if pred.shape != true.shape:
        raise DataError(f"y_pred: shape {pred.shape} does not match y_true {true.shape}")
    _check_truth("y_true", true)
    ref = _as_2d("reference", reference)
    if ref.shape[1] != true.shape[1]:
        raise DataError(f"reference: {ref.shape[1]} output column(s) but y_true has {true.shape[1]}")
    cut = _check_threshold(threshold) * np.max(np.abs(ref), axis=0)
    kept = np.abs(true) > cut
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = 100.0 * np.abs(pred - true) / np.where(kept, np.abs(true), 1.0)
    rel = np.where(np.isfinite(pred), rel, np.inf)
    return np.where(kept, rel, np.nan)


@dataclass(frozen=True)
class BootstrapMRE:
    """MRE on a validation block with a percentile bootstrap interval.

    Attributes
    ----------
    mre : ndarray, shape (n_outputs,)
        Per-output MRE in % on the whole block.
    lo, hi : ndarray, shape (n_outputs,)
        Per-output interval bounds in %.
    mean_mre, mean_lo, mean_hi : float
        The mean over outputs (the study's combined ``mre``) and its interval,
        from the *same* resamples for every output (the outputs of one condition
        are resampled together, so their correlation is kept).
    level : float
        Nominal coverage, e.g. 0.95.
    n_boot : int
        Number of resamples.
    """

    mre: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    mean_mre: float
    mean_lo: float
    mean_hi: float
    level: float
    n_boot: int


def bootstrap_weights(n: int, n_boot: int, seed: int | np.random.SeedSequence) -> NDArray[np.float64]:
    """Resample counts for a nonparametric bootstrap over ``n`` conditions.

    Returns
    -------
    ndarray, shape (n_boot, n)
        Row ``b`` counts how often each condition is drawn in resample ``b``
        (each row sums to ``n``); computing statistics as weighted sums of these
        counts makes a bootstrap of many sensor sets one matrix product each.
    """
    if n < 1 or n_boot < 1:
        raise ConfigError(f"bootstrap: need at least one condition and one resample, got n={n}, n_boot={n_boot}")
    rng = np.random.default_rng(seed)
    return rng.multinomial(n, np.full(n, 1.0 / n), size=n_boot).astype(np.float64)


def predictive_weights(n: int, n_block: int, n_boot: int, seed: int | np.random.SeedSequence) -> NDArray[np.float64]:
    """Resample counts for the error of a *new* block of ``n_block`` conditions, from ``n`` seen ones.

    Two stages: a bootstrap resample of the ``n`` conditions (the uncertainty of
    the error distribution they stand for), then ``n_block`` draws from that
    resample (the luck of which conditions a block of that size holds).  The
    spread of a statistic under these weights is that of the same statistic on
    an unseen block: the variance is about ``σ²/n + σ²/n_block``, against
    ``σ²/n`` for :func:`bootstrap_weights`, and the tails are those of the
    observed errors rather than a normal's.

    Returns
    -------
    ndarray, shape (n_boot, n)
        Row ``b`` counts how often each seen condition is drawn into predicted
        block ``b`` (each row sums to ``n_block``).
    """
    if n < 1 or n_block < 1 or n_boot < 1:
        raise ConfigError(f"bootstrap: need at least one condition and one resample, got n={n}, n_block={n_block}, n_boot={n_boot}")
    rng = np.random.default_rng(seed)
    first = rng.integers(0, n, size=(n_boot, n))
    drawn = np.take_along_axis(first, rng.integers(0, n, size=(n_boot, n_block)), axis=1)
    flat = (np.arange(n_boot)[:, None] * n + drawn).ravel()
    return np.bincount(flat, minlength=n_boot * n).reshape(n_boot, n).astype(np.float64)


def bootstrap_mre(
    rel: ArrayLike,
    weights: NDArray[np.float64],
    *,
    level: float = 0.95,
) -> BootstrapMRE:
    """Percentile bootstrap interval of the MRE from per-sample relative errors.

    Parameters
    ----------
    rel : array_like, shape (n_samples, n_outputs)
        :func:`relative_errors` (%, NaN for samples left out of the MRE).
    weights : ndarray, shape (n_boot, n_samples)
        :func:`bootstrap_weights`; the same weights for every sensor set of a
        study make their intervals comparable (common random numbers).
    level : float
        Coverage of the two-sided interval, in (0, 1).

    Returns
    -------
    BootstrapMRE
        NaN bounds where an output has no counted sample (or a resample has none
        and more than ``1 − level`` of resamples are so affected).

    Notes
    -----
    The statistic of resample ``b`` is ``Σ_i w_bi r_i / Σ_i w_bi k_i`` over the
    counted samples ``k_i`` (a ratio estimator, as the MRE itself excludes small
    forces); resamples that happen to draw no counted sample are dropped.  The
    percentile interval of the mean of a skewed positive quantity (relative
    errors) undercovers slightly at small ``n``; ``tests/test_metrics.py``
    simulates its coverage on a known case.
    """
    r = np.asarray(rel, dtype=np.float64)
    if r.ndim == 1:
        r = r[:, None]
    if weights.ndim != 2 or weights.shape[1] != r.shape[0]:
        raise DataError(f"bootstrap_mre: weights of shape {weights.shape} for {r.shape[0]} samples")
    if not 0.0 < level < 1.0:
        raise ConfigError(f"bootstrap_mre.level: expected a number in (0, 1), got {level!r}")
    kept = ~np.isnan(r)  # inf (a non-finite prediction) counts, with an unbounded error
    vals = np.where(kept, r, 0.0)
    n_kept = kept.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        point = np.where(n_kept > 0, vals.sum(axis=0) / np.maximum(n_kept, 1), np.nan)
        num = weights @ vals  # (B, outputs)
        den = weights @ kept.astype(np.float64)
        boot = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
    alpha = 0.5 * (1.0 - level)

    def interval(samples: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if not np.isnan(samples).any():  # the usual case, and np.nanquantile is much slower than np.quantile
            lo, hi = np.quantile(samples, [alpha, 1.0 - alpha], axis=0)
            return lo, hi
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns stay NaN
            lo = np.nanquantile(samples, alpha, axis=0)
            hi = np.nanquantile(samples, 1.0 - alpha, axis=0)
        lost = np.isnan(samples).mean(axis=0) > alpha
        return np.where(lost, np.nan, lo), np.where(lost, np.nan, hi)

    lo, hi = interval(boot)
    mean_boot = boot.mean(axis=1, keepdims=True)
    mlo, mhi = interval(mean_boot)
    return BootstrapMRE(
        mre=point,
        lo=lo,
        hi=hi,
        mean_mre=float(np.mean(point)),
        mean_lo=float(mlo[0]),
        mean_hi=float(mhi[0]),
        level=float(level),
        n_boot=int(weights.shape[0]),
    )
