"""Tests of placement.metrics: hand-computed values, the zero-force cut, limits, properties."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from sklearn.metrics import (
    mean_absolute_error,
    mean_absolute_percentage_error,
    r2_score,
    root_mean_squared_error,
)

from placement.errors import ConfigError, DataError
from placement.metrics import (
    METRIC_NAMES,
    MetricWarning,
    force_metrics,
    force_metrics_table,
    mae,
    max_abs_error,
    mre,
    nrmse,
    r2,
    relative_errors,
    rmse,
    split_metrics,
)

# Hand example: the 4th sample (0.1 N) is below 5 % of the largest |F| (200 N) and is excluded.
Y_TRUE = np.array([100.0, -200.0, 50.0, 0.1])
Y_PRED = np.array([110.0, -190.0, 40.0, 5.0])


def test_hand_computed_values() -> None:
    out = force_metrics(Y_TRUE, Y_PRED)
    assert list(out) == list(METRIC_NAMES)
    # |err|/|F| = 0.1, 0.05, 0.2 over the three kept samples
    assert out["mre"] == pytest.approx(100 * (0.1 + 0.05 + 0.2) / 3, rel=1e-14)
    assert out["n_excluded"] == 1 and isinstance(out["n_excluded"], int)
    # RMSE = sqrt((100 + 100 + 100 + 4.9²)/4) = sqrt(81.0025); range 300 N
    assert out["rmse"] == pytest.approx(np.sqrt(81.0025), rel=1e-14)
    assert out["nrmse"] == pytest.approx(100 * np.sqrt(81.0025) / 300, rel=1e-14)
    assert out["max_abs_error"] == pytest.approx(10.0, rel=1e-14)
    assert out["mae"] == pytest.approx(34.9 / 4, rel=1e-14)
    # mean -12.475; SS_tot = 112.475² + 187.525² + 62.475² + 12.575² = 51877.5075; SS_res = 324.01
    assert out["r2"] == pytest.approx(1 - 324.01 / 51877.5075, rel=1e-12)


def test_reference_sets_the_cut() -> None:
    """Training forces up to 1000 N: cut 50 N (strict), so 50 N and 0.1 N are both excluded."""
    value, excluded = mre(Y_TRUE, Y_PRED, reference=[-1000.0, 300.0, 20.0])
    assert value == pytest.approx(100 * (0.1 + 0.05) / 2, rel=1e-14)
    assert excluded == 2


def test_zero_force_is_excluded_even_at_threshold_zero() -> None:
    value, excluded = mre([0.0, 10.0, -20.0], [3.0, 11.0, -18.0], threshold=0.0)
    assert excluded == 1
    assert value == pytest.approx(100 * (0.1 + 0.1) / 2, rel=1e-14)


def test_matches_sklearn_on_kept_samples() -> None:
    rng = np.random.default_rng(0)
    y = rng.normal(0, 1000, size=200)
    p = y + rng.normal(0, 50, size=200)
    keep = np.abs(y) > 0.05 * np.abs(y).max()
    out = force_metrics(y, p)
    assert out["mre"] == pytest.approx(100 * mean_absolute_percentage_error(y[keep], p[keep]), rel=1e-12)
    assert out["n_excluded"] == int((~keep).sum())
    assert out["r2"] == pytest.approx(r2_score(y, p), rel=1e-12)
    assert out["mae"] == pytest.approx(mean_absolute_error(y, p), rel=1e-12)
    assert out["rmse"] == pytest.approx(root_mean_squared_error(y, p), rel=1e-12)


def test_vectorised_over_outputs_equals_column_by_column() -> None:
    rng = np.random.default_rng(1)
    y = rng.normal(0, [1000.0, 300.0, 4000.0], size=(50, 3))
    p = y + rng.normal(0, 30, size=(50, 3))
    ref = rng.normal(0, [1200.0, 250.0, 4000.0], size=(80, 3))
    table = force_metrics_table(y, p, reference=ref)
    assert list(table) == ["Fx", "Fy", "Fz"]
    values, excluded = mre(y, p, reference=ref)
    for j, name in enumerate(table):
        single = force_metrics(y[:, j], p[:, j], reference=ref[:, j])
        assert table[name] == pytest.approx(single, rel=1e-13)
        assert values[j] == pytest.approx(single["mre"], rel=1e-13) and excluded[j] == single["n_excluded"]
    for fn in (nrmse, max_abs_error, mae, rmse, r2):
        col = fn(y, p)
        assert col.shape == (3,)
        np.testing.assert_allclose(col, [fn(y[:, j], p[:, j]) for j in range(3)], rtol=1e-13)


def test_every_sample_excluded_gives_nan_and_warning() -> None:
    with pytest.warns(MetricWarning, match="MRE undefined"):
        value, excluded = mre([0.0, 0.0], [1.0, -1.0])
    assert np.isnan(value) and excluded == 2


def test_constant_truth_gives_nan_nrmse_and_r2() -> None:
    with pytest.warns(MetricWarning, match="constant"):
        out = force_metrics([5.0, 5.0, 5.0], [5.0, 6.0, 4.0])
    assert np.isnan(out["nrmse"]) and np.isnan(out["r2"])
    assert out["mre"] == pytest.approx(100 * (0 + 0.2 + 0.2) / 3)


def test_non_finite_prediction_gives_nan_not_a_crash() -> None:
    with pytest.warns(MetricWarning, match="non-finite"):
        out = force_metrics([1.0, 2.0, 3.0], [1.0, np.nan, 3.0])
    assert all(np.isnan(out[k]) for k in ("mre", "nrmse", "max_abs_error", "r2", "mae", "rmse"))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"y_true": [1.0, np.inf], "y_pred": [1.0, 2.0]}, DataError, "y_true: non-finite value at row 1"),
        ({"y_true": [1.0, 2.0], "y_pred": [1.0, 2.0, 3.0]}, DataError, "y_pred: shape"),
        ({"y_true": [], "y_pred": []}, DataError, "y_true: empty"),
        ({"y_true": [1.0, 2.0], "y_pred": [1.0, 2.0], "threshold": 1.5}, ConfigError, "threshold:"),
        ({"y_true": [1.0, 2.0], "y_pred": [1.0, 2.0], "threshold": -0.1}, ConfigError, "threshold:"),
        ({"y_true": [1.0, 2.0], "y_pred": [1.0, 2.0], "reference": [1.0, np.nan]}, DataError, "reference:"),
        ({"y_true": [[1.0, 2.0]] * 3, "y_pred": [[1.0, 2.0]] * 3}, DataError, "force_metrics_table"),
    ],
)
def test_bad_input_names_the_argument(kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        force_metrics(**kwargs)


def test_table_names_must_match_columns() -> None:
    with pytest.raises(DataError, match="names:"):
        force_metrics_table(np.ones((3, 2)), np.ones((3, 2)), names=["Fx"])


# ----------------------------------------------------------------------------------------------
# properties

forces = arrays(
    np.float64,
    st.integers(3, 40),
    elements=st.floats(-5000.0, 5000.0, allow_nan=False, allow_subnormal=False),
)


@settings(max_examples=60, deadline=None)
@given(y=forces, noise_seed=st.integers(0, 1000), scale=st.floats(1e-3, 1e3), negate=st.booleans())
def test_relative_metrics_are_scale_invariant(y: np.ndarray, noise_seed: int, scale: float, negate: bool) -> None:
    """N vs kN, or flipping the sign convention, must not change MRE, NRMSE or R²."""
    assume(np.ptp(y) > 1e-3 and np.abs(y).max() > 1e-3)
    cut = 0.05 * np.abs(y).max()
    assume(np.all(np.abs(np.abs(y) - cut) > 1e-9 * cut))  # a sample on the cut may flip by rounding
    p = y + np.random.default_rng(noise_seed).normal(0.0, 0.1 * np.ptp(y), size=y.shape)
    c = -scale if negate else scale
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MetricWarning)
        a = force_metrics(y, p)
        b = force_metrics(c * y, c * p)
    for key in ("mre", "nrmse", "r2"):
        assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-12, nan_ok=True)
    assert b["n_excluded"] == a["n_excluded"]
    for key in ("max_abs_error", "mae", "rmse"):
        assert b[key] == pytest.approx(abs(c) * a[key], rel=1e-9, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(y=forces)
def test_perfect_prediction(y: np.ndarray) -> None:
    assume(np.ptp(y) > 1e-3)  # forces in N; a spread of 1e-200 N underflows the R² denominator
    out = force_metrics(y, y.copy())
    assert out["mre"] == 0.0 and out["nrmse"] == 0.0 and out["max_abs_error"] == 0.0
    assert out["mae"] == 0.0 and out["rmse"] == 0.0 and out["r2"] == 1.0


@settings(max_examples=60, deadline=None)
@given(y=forces, noise_seed=st.integers(0, 1000))
def test_order_of_samples_does_not_matter(y: np.ndarray, noise_seed: int) -> None:
    assume(np.ptp(y) > 1e-3 and np.abs(y).max() > 1e-3)
    rng = np.random.default_rng(noise_seed)
    p = y + rng.normal(0.0, 1.0, size=y.shape)
    perm = rng.permutation(y.size)
    a = force_metrics(y, p)
    b = force_metrics(y[perm], p[perm])
    assert b == pytest.approx(a, rel=1e-12, abs=1e-12)


def test_inputs_not_mutated() -> None:
    y, p = Y_TRUE.copy(), Y_PRED.copy()
    force_metrics(y, p, reference=y)
    np.testing.assert_array_equal(y, Y_TRUE)
    np.testing.assert_array_equal(p, Y_PRED)


# ------------------------------------------------------------------ every split at once


def _per_split(y, preds, splits, threshold):
    """The reference: force_metrics and relative_errors called split by split."""
    rows, rels, n_warn = [], [], 0
    for pred, (train, test) in zip(preds, splits):
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always")
            rows.append(force_metrics(y[test], pred, reference=y[train], threshold=threshold))
            rels.append(relative_errors(y[test], pred, reference=y[train], threshold=threshold)[:, 0])
        n_warn += sum(issubclass(w.category, MetricWarning) for w in rec)
    return rows, rels, n_warn


@settings(max_examples=150, deadline=None)
@given(
    n=st.integers(6, 40),
    k=st.integers(2, 5),
    seed=st.integers(0, 2**31 - 1),
    threshold=st.sampled_from([0.0, 0.05, 0.3]),
    bad=st.sampled_from(["none", "nan", "inf"]),
)
def test_split_metrics_equal_force_metrics_split_by_split(n, k, seed, threshold, bad) -> None:
    """Random folds of random forces (signs, small ones, a non-finite prediction): the same numbers and warnings."""
    rng = np.random.default_rng(seed)
    y = rng.normal(0.0, 1000.0, n) * rng.choice([1.0, 1e-3], n, p=[0.8, 0.2])
    fold = rng.permutation(np.arange(n) % k)
    splits = [(np.flatnonzero(fold != i), np.flatnonzero(fold == i)) for i in range(k)]
    preds = [y[test] + rng.normal(0.0, 50.0, test.size) for _, test in splits]
    if bad != "none":
        preds[0][0] = np.nan if bad == "nan" else np.inf
    assume(all(np.ptp(y[test]) > 0 for _, test in splits))
    rows, rels, n_warn = _per_split(y, preds, splits, threshold)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        table, rel = split_metrics(y, preds, splits, threshold=threshold)
    assert sum(issubclass(w.category, MetricWarning) for w in rec) == n_warn
    for m in METRIC_NAMES:
        want = np.array([float(r[m]) for r in rows])
        np.testing.assert_allclose(table[m], want, rtol=1e-10, atol=0.0, err_msg=m)
    for got, want in zip(rel, rels):
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=0.0)


def test_split_metrics_on_a_constant_truth_are_undefined_with_warnings() -> None:
    """A split whose true force is constant has no NRMSE and no R² (NaN, one warning each), its MRE stays."""
    y = np.array([5.0, 5.0, 5.0, 1.0, 2.0, 3.0])
    splits = [(np.array([3, 4, 5]), np.array([0, 1, 2])), (np.array([0, 1, 2]), np.array([3, 4, 5]))]
    preds = [np.array([5.5, 4.5, 5.0]), np.array([1.0, 2.0, 3.3])]
    with pytest.warns(MetricWarning) as rec:
        table, _ = split_metrics(y, preds, splits)
    assert len(rec) == 2
    assert np.isnan(table["nrmse"][0]) and np.isnan(table["r2"][0])
    assert table["mre"][0] == pytest.approx(100.0 * (0.1 + 0.1 + 0.0) / 3)
    assert table["r2"][1] == pytest.approx(1.0 - 0.09 / 2.0)


def test_split_metrics_refuse_mismatched_input() -> None:
    y = np.arange(1.0, 7.0)
    splits = [(np.array([0, 1, 2]), np.array([3, 4, 5]))]
    with pytest.raises(DataError, match="split 0 has 3 test row"):
        split_metrics(y, [np.zeros(2)], splits)
    with pytest.raises(DataError, match="1 prediction"):
        split_metrics(y, [np.zeros(3)], splits * 2)
    with pytest.raises(DataError, match="no test row"):
        split_metrics(y, [np.zeros(0)], [(np.arange(6), np.array([], dtype=int))])
