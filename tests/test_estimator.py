"""Tests of placement.estimator.RBFNetworkRegressor.

References used: a line-by-line numpy transcription of MATLAB's ``designrb``
(newrb.m, R2011+), brute-force greedy OLS, brute-force leave-one-out refits,
scikit-learn's Ridge / LinearRegression on the same basis features, and the
closed form of the Gaussian (0.5 at distance ``spread``).
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.linear_model import LinearRegression, Ridge
from sklearn.model_selection import GridSearchCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import parametrize_with_checks
from threadpoolctl import threadpool_limits

from placement.errors import ConfigError
from placement.estimator import (
    DEFAULT_GRID_FACTORS,
    DEFAULT_RIDGE_FACTORS,
    SPREAD_PER_SIGMA,
    STUDY_DEFAULT,
    EstimatorWarning,
    RBFNetworkRegressor,
    gaussian_basis,
    minmax_scaling,
)
from placement.estimator import _median_distance, _squared_distances


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread():
    """Small matrices: threaded LAPACK only oversubscribes the shared cores (10× slower SVDs)."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield


# ----------------------------------------------------------------------------------------------
# reference implementations


def _lstsq_with_bias(A: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """MATLAB solvelin2: least squares of t on [A 1]; returns (W, b, MSE)."""
    X = np.hstack([A, np.ones((A.shape[0], 1))])
    x, *_ = np.linalg.lstsq(X, t, rcond=None)
    mse = float(np.mean((t - X @ x) ** 2))
    return x[:-1], x[-1], mse


def matlab_designrb(p: np.ndarray, t: np.ndarray, goal: float, spread: float, mn: int):
    """Direct transcription of MATLAB newrb's designrb (explicit column deletion, refit per step).

    p: (Q, R) inputs, t: (Q, S2) targets (samples in rows here, columns in MATLAB).
    Returns the used sample indices (selection order), tr.perf and the output layer.
    """
    q = p.shape[0]
    b = math.sqrt(-math.log(0.5)) / spread
    dist = np.sqrt(np.maximum(((p[:, None, :] - p[None, :, :]) ** 2).sum(-1), 0.0))
    P = np.exp(-((dist * b) ** 2))
    PP = (P * P).sum(0)
    d = t
    dd = (d * d).sum(0)

    def find_large_column(e):  # e: (S2, n_left)
        e = np.where(np.isnan(e), 0.0, e)
        return int(np.argmax((e**2).sum(0)))

    def basis(used):
        return np.exp(-((dist[:, used] * b) ** 2))

    with np.errstate(divide="ignore", invalid="ignore"):
        e = ((P.T @ d).T ** 2) / (dd[:, None] * PP[None, :])
    pick = find_large_column(e)
    left = list(range(q))
    W = P[:, [pick]]
    P = np.delete(P, pick, axis=1)
    used = [left.pop(pick)]
    w2, b2, mse = _lstsq_with_bias(basis(used), t)
    perf = [float(np.mean((t - t.mean(0)) ** 2)), mse]
    for k in range(2, min(mn, q) + 1):
        wj = W[:, k - 2]
        a = wj @ P / (wj @ wj)
        P = P - np.outer(wj, a)
        PP = (P * P).sum(0)
        with np.errstate(divide="ignore", invalid="ignore"):
            e = ((P.T @ d).T ** 2) / (dd[:, None] * PP[None, :])
        pick = find_large_column(e)
        W = np.hstack([W, P[:, [pick]]])
        P = np.delete(P, pick, axis=1)
        used.append(left.pop(pick))
        w2, b2, mse = _lstsq_with_bias(basis(used), t)
        perf.append(mse)
        if mse < goal:
            break
    return np.array(used), np.array(perf), w2, b2


def greedy_ols(A_all: np.ndarray, t: np.ndarray, n_steps: int) -> tuple[list[int], list[float]]:
    """Brute force: at each step add the candidate whose refit (with bias) has the smallest SSE."""
    chosen: list[int] = []
    path = [float(np.mean((t - t.mean(0)) ** 2))]
    for _ in range(n_steps):
        best, best_mse = -1, np.inf
        for j in range(A_all.shape[1]):
            if j in chosen:
                continue
            mse = _lstsq_with_bias(A_all[:, chosen + [j]], t)[2]
            if mse < best_mse:
                best, best_mse = j, mse
        chosen.append(best)
        path.append(best_mse)
    return chosen, path


def brute_loo(A: np.ndarray, t: np.ndarray, ridge: float) -> float:
    """Leave each sample out, refit the output layer on the others with the same centres."""
    q = A.shape[0]
    errs = []
    for i in range(q):
        keep = np.arange(q) != i
        Ak, tk = A[keep], t[keep]
        if ridge > 0:
            pred = Ridge(alpha=ridge).fit(Ak, tk).predict(A[i : i + 1])
        else:
            # minimum-norm W with a free bias (the ridge -> 0+ limit)
            am, tm = Ak.mean(0), tk.mean(0)
            Wk = np.linalg.pinv(Ak - am, rcond=1e-13) @ (tk - tm)
            pred = tm + (A[i : i + 1] - am) @ Wk
        errs.append(np.asarray(pred).reshape(-1) - t[i])
    return float(np.mean(np.square(errs)))


def _data(q: int, n: int, m: int = 1, *, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, size=(q, n))
    cols = [np.sin(2.0 * X[:, 0]) + X[:, 1] * X[:, -1], np.cos(X[:, 0] + X[:, 1]) * 3.0 + 10.0]
    y = np.column_stack(cols[:m]) if m > 1 else cols[0]
    return X, y


# ----------------------------------------------------------------------------------------------
# scikit-learn conventions


@parametrize_with_checks(
    [
        RBFNetworkRegressor(),
        RBFNetworkRegressor(method="exact", ridge=1e-3),
        RBFNetworkRegressor(method="ols", spread="auto"),
        RBFNetworkRegressor(sigma=1.0, ridge=1e-2, max_centers=20),
        RBFNetworkRegressor(**STUDY_DEFAULT),
        RBFNetworkRegressor(method="newrb", spread="auto", ridge="auto", max_centers=15),
    ]
)
def test_sklearn_estimator_checks(estimator, check) -> None:
    check(estimator)


def test_pipeline_and_grid_search() -> None:
    X, y = _data(60, 3)
    pipe = make_pipeline(StandardScaler(), RBFNetworkRegressor(method="ols"))
    search = GridSearchCV(pipe, {"rbfnetworkregressor__spread": [0.3, 1.5]}, cv=3).fit(X, y)
    assert search.best_params_["rbfnetworkregressor__spread"] in (0.3, 1.5)
    assert search.predict(X).shape == (60,)
    # a clone refits to the same network: parameters are only stored in __init__
    again = pickle.loads(pickle.dumps(search.best_estimator_))
    np.testing.assert_array_equal(again.predict(X), search.predict(X))


def test_inputs_not_mutated() -> None:
    X, y = _data(30, 3, 2)
    X0, y0 = X.copy(), y.copy()
    RBFNetworkRegressor(spread="auto").fit(X, y).predict(X)
    np.testing.assert_array_equal(X, X0)
    np.testing.assert_array_equal(y, y0)


@pytest.mark.parametrize(
    ("params", "key"),
    [
        ({"method": "rbf"}, "method"),
        ({"spread": -1.0}, "spread"),
        ({"spread": "wide"}, "spread"),
        ({"spread": float("nan")}, "spread"),
        ({"sigma": 0.0}, "sigma"),
        ({"sigma": 1.0, "spread": "auto"}, "sigma"),
        ({"goal": -1e-3}, "goal"),
        ({"ridge": -1.0}, "ridge"),
        ({"max_centers": 0}, "max_centers"),
        ({"max_centers": 2.5}, "max_centers"),
        ({"scale_inputs": "yes"}, "scale_inputs"),
        ({"spread_grid": [1.0, 2.0]}, "spread_grid"),
        ({"spread": "auto", "spread_grid": [1.0, -2.0]}, "spread_grid"),
        ({"spread": "auto", "spread_grid": []}, "spread_grid"),
        ({"ridge": "big"}, "ridge"),
        ({"ridge": float("inf")}, "ridge"),
        ({"ridge_factors": [1e-6]}, "ridge_factors"),
        ({"ridge": "auto", "ridge_factors": [1e-6, 0.0]}, "ridge_factors"),
        ({"ridge": "auto", "ridge_factors": "1e-6"}, "ridge_factors"),
        ({"spread": 1.0, "spread_factors": [2.0]}, "spread_factors"),
        ({"spread": "auto", "spread_factors": [2.0], "spread_grid": [1.0]}, "spread_factors"),
        ({"spread": "auto", "spread_factors": [-2.0]}, "spread_factors"),
    ],
)
def test_bad_parameters_name_the_key(params: dict, key: str) -> None:
    X, y = _data(10, 2)
    with pytest.raises(ConfigError, match=f"^{key}:"):
        RBFNetworkRegressor(**params).fit(X, y)


# ----------------------------------------------------------------------------------------------
# basis, widths and scaling


def test_gaussian_is_half_at_spread_and_matches_sigma() -> None:
    c = np.zeros((1, 3))
    spread = 0.85
    x = np.array([[spread, 0.0, 0.0], [0.0, 0.0, 2 * spread], [0.3, -0.4, 0.0]])
    phi = gaussian_basis(x, c, spread)[:, 0]
    assert phi[0] == pytest.approx(0.5, rel=1e-14)
    assert phi[1] == pytest.approx(0.5**4, rel=1e-14)  # 0.5^((d/spread)^2)
    sigma = spread / SPREAD_PER_SIGMA
    assert sigma == pytest.approx(0.8493218 * spread, rel=1e-6)  # NOTES: σ = 0.8493 · spread
    np.testing.assert_allclose(phi, np.exp(-np.sum(x**2, 1) / (2 * sigma**2)), rtol=1e-13)
    # MATLAB radbas(dist · 0.8326/spread)
    np.testing.assert_allclose(phi, np.exp(-((np.linalg.norm(x, axis=1) * 0.8325546 / spread) ** 2)), rtol=1e-6)


def test_sigma_and_spread_give_the_same_network() -> None:
    X, y = _data(40, 3)
    a = RBFNetworkRegressor(sigma=0.7).fit(X, y)
    b = RBFNetworkRegressor(spread=0.7 * SPREAD_PER_SIGMA).fit(X, y)
    assert a.spread_ == pytest.approx(b.spread_, rel=1e-15)
    assert a.sigma_ == pytest.approx(0.7, rel=1e-15)
    np.testing.assert_allclose(a.predict(X), b.predict(X), rtol=1e-12, atol=1e-12)


def test_minmax_scaling_like_mapminmax() -> None:
    X = np.array([[1.0, 5.0, -3.0], [3.0, 5.0, 7.0], [2.0, 5.0, 2.0]])
    scale, offset = minmax_scaling(X)
    Xs = X * scale + offset
    np.testing.assert_allclose(Xs[:, 0], [-1.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(Xs[:, 2], [-1.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(Xs[:, 1], X[:, 1])  # constant feature left unchanged


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    gain=st.floats(1e-3, 1e3),
    shift=st.floats(-1e3, 1e3),
)
def test_input_affine_invariance_with_scaling(seed: int, gain: float, shift: float) -> None:
    """With mapminmax inputs, a per-feature rescaling of X (gain > 0) changes nothing.

    12 of 25 neurons: near interpolation the remaining scores are rounding noise and
    their order is not reproducible under any transformation.
    """
    X, y = _data(25, 3, seed=seed)
    gains = gain * np.array([1.0, 3.0, 0.5])
    a = RBFNetworkRegressor(method="ols", max_centers=12).fit(X, y)
    b = RBFNetworkRegressor(method="ols", max_centers=12).fit(X * gains + shift, y)
    np.testing.assert_array_equal(a.center_indices_, b.center_indices_)
    np.testing.assert_allclose(b.predict(X * gains + shift), a.predict(X), rtol=1e-7, atol=1e-7)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), gain=st.floats(1e-3, 1e4), shift=st.floats(-1e4, 1e4))
def test_target_affine_equivariance_with_scaling(seed: int, gain: float, shift: float) -> None:
    """With scaled targets the network of gain·y + shift predicts gain·ŷ + shift (forces in any unit)."""
    X, y = _data(25, 3, seed=seed)
    a = RBFNetworkRegressor(max_centers=12).fit(X, y)
    b = RBFNetworkRegressor(max_centers=12).fit(X, gain * y + shift)
    np.testing.assert_array_equal(a.center_indices_, b.center_indices_)
    np.testing.assert_allclose(b.predict(X), gain * a.predict(X) + shift, rtol=1e-7, atol=1e-7 * gain)


def test_scale_inputs_equals_manual_mapminmax() -> None:
    X, y = _data(30, 4, seed=3)
    X = X * np.array([1.0, 100.0, 1e-3, 7.0]) + 5.0
    scale, offset = minmax_scaling(X)
    a = RBFNetworkRegressor(spread=0.9).fit(X, y)
    b = RBFNetworkRegressor(spread=0.9, scale_inputs=False).fit(X * scale + offset, y)
    np.testing.assert_allclose(a.predict(X), b.predict(X * scale + offset), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(a.centers_, X[a.center_indices_])


# ----------------------------------------------------------------------------------------------
# newrb, ols, exact against references


@pytest.mark.parametrize("m", [1, 2])
@pytest.mark.parametrize("scale_targets", [False, True])
def test_newrb_matches_matlab_designrb(m: int, scale_targets: bool) -> None:
    X, y = _data(40, 3, m, seed=1)
    spread, mn = 0.6, 25
    est = RBFNetworkRegressor(
        spread=spread, max_centers=mn, goal=1e-12, scale_inputs=False, scale_targets=scale_targets
    ).fit(X, y)
    T = y.reshape(40, -1) * est.target_scale_ + est.target_offset_
    used, perf, w2, b2 = matlab_designrb(X, T, 1e-12, spread, mn)
    np.testing.assert_array_equal(est.center_indices_, used)
    np.testing.assert_allclose(est.mse_path_, perf, rtol=1e-8, atol=1e-14 * perf[0])
    # output layer mapped back to target units
    coef = np.atleast_2d(est.coef_)
    np.testing.assert_allclose(coef, (w2 / est.target_scale_).T, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(est.intercept_, ((b2 - est.target_offset_) / est.target_scale_).squeeze(), rtol=1e-8)
    assert est.stop_reason_ == "max_centers"


def test_newrb_goal_is_checked_from_the_second_neuron() -> None:
    X, y = _data(30, 2)
    est = RBFNetworkRegressor(goal=1e6).fit(X, y)  # any MSE is below this goal
    assert est.n_centers_ == 2 and est.stop_reason_ == "goal"
    est = RBFNetworkRegressor(method="ols", goal=1e6).fit(X, y)
    assert est.n_centers_ == 1 and est.stop_reason_ == "goal"
    est = RBFNetworkRegressor(goal=1e6, max_centers=1).fit(X, y)
    assert est.n_centers_ == 1


def test_ols_is_the_greedy_best_training_mse() -> None:
    X, y = _data(35, 3, 2, seed=4)
    est = RBFNetworkRegressor(method="ols", spread=0.8, max_centers=10, goal=0.0, scale_inputs=False).fit(X, y)
    T = y * est.target_scale_ + est.target_offset_
    A_all = gaussian_basis(X, X, 0.8)
    chosen, path = greedy_ols(A_all, T, 10)
    np.testing.assert_array_equal(est.center_indices_, chosen)
    np.testing.assert_allclose(est.mse_path_, path, rtol=1e-8)


@pytest.mark.parametrize("method", ["newrb", "ols"])
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), q=st.integers(5, 40), spread=st.floats(0.2, 3.0))
def test_mse_path_never_increases(method: str, seed: int, q: int, spread: float) -> None:
    X, y = _data(q, 3, seed=seed)
    est = RBFNetworkRegressor(method=method, spread=spread, goal=0.0).fit(X, y)
    path = est.mse_path_
    assert path.shape == (est.n_centers_ + 1,)
    # Near interpolation at a wide spread ‖1 − P_A 1‖² falls to rounding level; the path once dropped
    # the bias term there and rose (hypothesis: q = 15, spread 2.375, seed 15), now clamped.
    assert np.all(np.diff(path) <= 1e-12 * path[0])
    assert 1 <= est.n_centers_ <= q


@pytest.mark.parametrize(
    "params",
    [
        {"method": "exact", "spread": 0.5},
        {"method": "newrb", "spread": 0.5, "goal": 0.0},
        {"method": "ols", "spread": 0.5, "goal": 0.0},
    ],
)
def test_all_centres_no_ridge_interpolates(params: dict) -> None:
    X, y = _data(40, 3, 2, seed=5)
    est = RBFNetworkRegressor(**params).fit(X, y)
    assert est.n_centers_ >= 39  # with the bias, Q - 1 neurons already span the samples
    np.testing.assert_allclose(est.predict(X), y, atol=1e-8 * np.ptp(y))


def test_mse_path_with_the_bias_reaches_zero_at_interpolation() -> None:
    """Q − 1 neurons plus the bias span Q samples: that step's MSE is 0 (found by hypothesis)."""
    rng = np.random.default_rng(15)
    X = rng.uniform(-1.0, 1.0, size=(15, 3))
    y = np.sin(2.0 * X[:, 0]) + X[:, 1] * X[:, -1]
    est = RBFNetworkRegressor(method="newrb", spread=2.375, goal=0.0).fit(X, y)
    assert est.mse_path_[14] < 1e-12 * est.mse_path_[0]
    assert np.all(np.diff(est.mse_path_) <= 1e-12 * est.mse_path_[0])


def test_paper_setting_grows_until_it_interpolates() -> None:
    """spread 0.85, goal 1e-5 N² on raw forces: met only when the 80-sample network interpolates."""
    rng = np.random.default_rng(7)
    X = rng.uniform(0.0, 5.0, size=(80, 24))
    F = 3000.0 * np.tanh(X[:, 0] - 2.5) + 200.0 * X[:, 1]  # N
    est = RBFNetworkRegressor(spread=0.85, goal=1e-5, max_centers=1000, scale_targets=False).fit(X, F)
    assert est.n_centers_ >= 79
    assert est.mse_path_[-2] > 1e-5  # one neuron earlier the goal was not met
    np.testing.assert_allclose(est.predict(X), F, atol=1e-6)


@pytest.mark.parametrize("method", ["exact", "newrb"])
@pytest.mark.parametrize("ridge", [1e-3, 0.5])
def test_fixed_centres_equal_ridge_on_basis_features(method: str, ridge: float) -> None:
    X, y = _data(50, 3, 2, seed=6)
    Xnew, _ = _data(20, 3, seed=60)
    est = RBFNetworkRegressor(method=method, spread=0.7, ridge=ridge, max_centers=30).fit(X, y)
    F = est.transform_basis(X)
    ref = Ridge(alpha=ridge).fit(F, y)
    np.testing.assert_allclose(est.predict(Xnew), ref.predict(est.transform_basis(Xnew)), rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(est.coef_, ref.coef_, rtol=1e-6, atol=1e-8)
    # the last training MSE on the path is the ridge fit's (in scaled-target units)
    resid = (y - ref.predict(F)) * est.target_scale_
    assert est.mse_path_[-1] == pytest.approx(float(np.mean(resid**2)), rel=1e-8)


def test_selected_centres_no_ridge_equal_least_squares() -> None:
    X, y = _data(50, 3, seed=8)
    est = RBFNetworkRegressor(spread=0.7, max_centers=15).fit(X, y)
    F = est.transform_basis(X)
    ref = LinearRegression().fit(F, y)
    np.testing.assert_allclose(est.predict(X), ref.predict(F), rtol=1e-9, atol=1e-10)


def test_multi_output_shares_centres_and_keeps_shapes() -> None:
    X, y = _data(40, 3, 2)
    est = RBFNetworkRegressor().fit(X, y)
    assert est.predict(X[:5]).shape == (5, 2)
    assert est.coef_.shape == (2, est.n_centers_) and est.intercept_.shape == (2,)
    one = RBFNetworkRegressor().fit(X, y[:, 0])
    assert one.predict(X[:5]).shape == (5,) and one.coef_.shape == (one.n_centers_,)
    assert isinstance(one.intercept_, float)
    col = RBFNetworkRegressor().fit(X, y[:, :1])
    assert col.predict(X[:5]).shape == (5, 1)
    np.testing.assert_allclose(col.predict(X[:5])[:, 0], one.predict(X[:5]), rtol=1e-12)


# ----------------------------------------------------------------------------------------------
# spread selection by closed-form LOO


@pytest.mark.parametrize(
    "params",
    [
        {"method": "newrb", "max_centers": 10, "ridge": 0.0},  # fast route, regression
        {"method": "ols", "max_centers": 12, "ridge": 0.0},
        {"method": "newrb", "max_centers": 12, "ridge": 1e-2},  # augmented QR route
        {"method": "exact", "ridge": 1e-3},  # SVD route with ridge
        {"method": "exact", "ridge": 0.0},  # interpolating: the ridge -> 0+ limit
        {"method": "newrb", "goal": 0.0, "ridge": 0.0},  # newrb that ends interpolating
    ],
)
def test_closed_form_loo_equals_brute_force(params: dict) -> None:
    X, y = _data(25, 2, seed=9)
    spread = 0.35
    est = RBFNetworkRegressor(spread="auto", spread_grid=[spread], scale_targets=False, **params).fit(X, y)
    A = est.transform_basis(X)
    expected = brute_loo(A, y, params.get("ridge", 0.0))
    assert est.loo_mse_ == pytest.approx(expected, rel=1e-6)


def test_auto_spread_uses_the_documented_grid_and_the_smallest_loo() -> None:
    X, y = _data(40, 3, seed=10)
    est = RBFNetworkRegressor(spread="auto").fit(X, y)
    Xs = X * est.input_scale_ + est.input_offset_
    d = np.sqrt(((Xs[:, None] - Xs[None]) ** 2).sum(-1))[np.triu_indices(40, 1)]
    np.testing.assert_allclose(est.spread_grid_, np.median(d) * DEFAULT_GRID_FACTORS, rtol=1e-12)
    assert est.spread_ == est.spread_grid_[np.nanargmin(est.loo_mse_grid_)]
    assert est.loo_mse_ == np.nanmin(est.loo_mse_grid_)
    fixed = RBFNetworkRegressor(spread=est.spread_).fit(X, y)
    np.testing.assert_allclose(fixed.predict(X), est.predict(X), rtol=1e-12, atol=1e-12)


def test_auto_spread_beats_the_papers_spread_in_many_features() -> None:
    """24 scaled features, 80 samples (NOTES: spread 0.85 is far too narrow there)."""
    rng = np.random.default_rng(11)
    X = rng.uniform(-1, 1, size=(100, 24))
    y = np.tanh(2 * X[:, 0]) + 0.5 * X[:, 1] ** 2 + 0.3 * X[:, 2]
    train, test = slice(0, 80), slice(80, 100)
    err = {}
    for spread in (0.85, "auto"):
        est = RBFNetworkRegressor(spread=spread).fit(X[train], y[train])
        err[spread] = float(np.sqrt(np.mean((est.predict(X[test]) - y[test]) ** 2)))
    assert err["auto"] < 0.5 * err[0.85]


@pytest.mark.parametrize("method", ["newrb", "ols", "exact", "exact ridge auto"])
def test_error_falls_as_data_grows(method: str) -> None:
    """Smooth function on [-1, 1]²: test RMSE with 25, 100, 300 samples decreases, by > 10× overall."""

    def f(X: np.ndarray) -> np.ndarray:
        return np.sin(np.pi * X[:, 0]) * np.cos(0.5 * np.pi * X[:, 1]) + 0.5 * X[:, 0] * X[:, 1]

    rng = np.random.default_rng(12)
    X_test = rng.uniform(-1, 1, size=(2000, 2))
    errors = []
    for n in (25, 100, 300):
        X = rng.uniform(-1, 1, size=(n, 2))
        params = {"method": method, "spread": "auto"}
        if method == "exact ridge auto":  # the study default's method with a LOO spread search
            params = {**STUDY_DEFAULT, "spread_factors": 2.0 ** (np.arange(-2, 11) / 2)}
        est = RBFNetworkRegressor(**params).fit(X, f(X))
        errors.append(float(np.sqrt(np.mean((est.predict(X_test) - f(X_test)) ** 2))))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.1 * errors[0]


def test_duplicate_samples_exhaust_the_candidates() -> None:
    """Each point twice: once a point is a centre its twin adds nothing, so newrb stops at 5."""
    X0, y0 = _data(5, 2, seed=13)
    X, y = np.vstack([X0, X0]), np.concatenate([y0, y0])
    est = RBFNetworkRegressor(spread=0.5, goal=0.0).fit(X, y)
    assert est.n_centers_ == 5 and est.stop_reason_ == "exhausted"
    assert sorted(np.asarray(est.center_indices_) % 5) == [0, 1, 2, 3, 4]
    np.testing.assert_allclose(est.predict(X0), y0, atol=1e-8)


def test_auto_spread_without_any_loo_warns_and_still_fits() -> None:
    from placement.estimator import EstimatorWarning

    with pytest.warns(EstimatorWarning, match="no spread of the grid"):
        est = RBFNetworkRegressor(spread="auto").fit([[0.3, 1.0]], [4.0])
    assert np.isnan(est.loo_mse_)
    np.testing.assert_allclose(est.predict([[0.3, 1.0], [5.0, -2.0]]), [4.0, 4.0])


# ----------------------------------------------------------------------------------------------
# ridge="auto", the eigendecomposition route of "exact", spread_factors, the study default


@settings(max_examples=40, deadline=None)
@given(q=st.integers(2, 30), seed=st.integers(0, 10_000), dup=st.booleans())
def test_median_distance_equals_numpy_median(q: int, seed: int, dup: bool) -> None:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(q, 3))
    if dup:
        X[-1] = X[0]  # a zero distance is left out, as before
    d2 = _squared_distances(X, X)
    np.fill_diagonal(d2, 0.0)
    upper = d2[np.triu_indices(q, 1)]
    upper = upper[upper > 0]
    expected = float(np.median(np.sqrt(upper))) if upper.size else 1.0
    assert _median_distance(d2) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize(
    "params",
    [
        {"method": "exact"},  # eigendecomposition route
        {"method": "newrb", "max_centers": 12},  # SVD of the selected basis
        {"method": "ols", "goal": 0.0},  # selection to interpolation, then the ridge
    ],
)
def test_ridge_auto_loo_equals_brute_force_for_every_ridge(params: dict) -> None:
    X, y = _data(25, 2, seed=9)
    factors = [1e-8, 1e-5, 1e-3, 1e-1]
    est = RBFNetworkRegressor(
        spread="auto", spread_grid=[0.35], ridge="auto", ridge_factors=factors, scale_targets=False, **params
    ).fit(X, y)
    A = est.transform_basis(X)
    np.testing.assert_allclose(est.ridge_grid_, np.array(factors) * np.sum(A**2), rtol=1e-12)
    brute = [brute_loo(A, y, r) for r in est.ridge_grid_]
    np.testing.assert_allclose(est.loo_mse_ridge_grid_, brute, rtol=1e-6)
    best = int(np.argmin(brute))
    assert est.ridge_ == est.ridge_grid_[best] and est.loo_mse_ == pytest.approx(brute[best], rel=1e-6)


@pytest.mark.parametrize("method", ["exact", "newrb"])
def test_ridge_auto_solves_the_chosen_ridge_like_sklearn_ridge(method: str) -> None:
    X, y = _data(60, 3, 2, seed=14)
    Xnew, _ = _data(15, 3, seed=61)
    est = RBFNetworkRegressor(method=method, spread=1.2, ridge="auto", max_centers=40).fit(X, y)
    assert est.ridge_ in est.ridge_grid_ and est.ridge_ == est.ridge_grid_[np.nanargmin(est.loo_mse_ridge_grid_)]
    F = est.transform_basis(X)
    # the ridge is in scaled-target units: compare on the scaled targets
    ref = Ridge(alpha=est.ridge_).fit(F, y * est.target_scale_ + est.target_offset_)
    pred = (ref.predict(est.transform_basis(Xnew)) - est.target_offset_) / est.target_scale_
    np.testing.assert_allclose(est.predict(Xnew), pred, rtol=1e-6, atol=1e-8 * np.ptp(y))
    # the same network as a fixed ridge
    fixed = RBFNetworkRegressor(method=method, spread=1.2, ridge=est.ridge_, max_centers=40).fit(X, y)
    if method == "exact":
        np.testing.assert_allclose(fixed.predict(Xnew), est.predict(Xnew), rtol=1e-10, atol=1e-10)


def test_joint_spread_and_ridge_auto_takes_the_smallest_loo_over_pairs() -> None:
    X, y = _data(40, 3, seed=15)
    grid = [0.4, 0.8, 1.6, 3.2]
    est = RBFNetworkRegressor(method="exact", spread="auto", spread_grid=grid, ridge="auto").fit(X, y)
    per_spread = []
    for s in grid:
        one = RBFNetworkRegressor(method="exact", spread=s, ridge="auto").fit(X, y)
        per_spread.append(one.loo_mse_)
        assert one.loo_mse_ == pytest.approx(np.nanmin(one.loo_mse_ridge_grid_), rel=1e-12)
    np.testing.assert_allclose(est.loo_mse_grid_, per_spread, rtol=1e-10)
    assert est.spread_ == grid[int(np.argmin(per_spread))]
    assert est.ridge_grid_.shape == DEFAULT_RIDGE_FACTORS.shape


def test_spread_factors_scale_the_median_distance() -> None:
    X, y = _data(40, 3, seed=10)
    est = RBFNetworkRegressor(spread="auto", spread_factors=[0.5, 2.0]).fit(X, y)
    Xs = X * est.input_scale_ + est.input_offset_
    d = np.sqrt(((Xs[:, None] - Xs[None]) ** 2).sum(-1))[np.triu_indices(40, 1)]
    np.testing.assert_allclose(est.spread_grid_, np.median(d) * np.array([0.5, 2.0]), rtol=1e-12)
    one = RBFNetworkRegressor(**STUDY_DEFAULT).fit(X, y)
    assert one.spread_ == pytest.approx(16.0 * np.median(d), rel=1e-12) and one.spread_grid_.size == 1


def test_ridge_auto_without_any_loo_warns_and_uses_the_largest_ridge() -> None:
    with pytest.warns(EstimatorWarning, match="no ridge of the grid"):
        est = RBFNetworkRegressor(method="exact", spread=1.0, ridge="auto").fit([[0.3, 1.0]], [4.0])
    assert est.ridge_ == est.ridge_grid_.max() and np.isnan(est.loo_mse_)
    np.testing.assert_allclose(est.predict([[0.3, 1.0], [5.0, -2.0]]), [4.0, 4.0])


def test_exact_fixed_ridge_eig_route_equals_the_svd_route() -> None:
    """The eigendecomposition and the SVD of the centred basis solve the same ridge problem."""
    from placement.estimator import _dense_layer, _eig_layer

    X, y = _data(50, 3, 2, seed=16)
    K = gaussian_basis(X, X, 0.9)
    T = np.asarray(y)
    for ridge in (1e-6, 1e-2, 3.0):
        _, b1, W1, mse1, loo1, _ = _eig_layer(K, T, np.array([ridge]), want_loo=True)
        b2, W2, mse2, loo2 = _dense_layer(K, T, ridge, want_loo=True)
        np.testing.assert_allclose(K @ W1 + b1, K @ W2 + b2, rtol=1e-8, atol=1e-9)
        assert mse1 == pytest.approx(mse2, rel=1e-8) and loo1[0] == pytest.approx(loo2, rel=1e-7)


def test_study_default_is_accurate_where_the_papers_spread_is_not() -> None:
    """12 features (3 used), 200 samples, as in the inner loop; noise-free target.

    References on the same data: a linear least-squares fit (RMSE ≈ 0.27 of the
    target's standard deviation here), the paper's spread 0.85 (NOTES: far too
    narrow in many scaled features) and newrb with spread="auto".
    """
    from sklearn.linear_model import LinearRegression

    rng = np.random.default_rng(11)
    X = rng.uniform(-1, 1, size=(500, 12))
    y = np.tanh(2 * X[:, 0]) + 0.5 * X[:, 1] ** 2 + 0.3 * X[:, 2]
    train, test = slice(0, 200), slice(200, 500)

    def rel_rmse(model) -> float:
        pred = model.fit(X[train], y[train]).predict(X[test])
        return float(np.sqrt(np.mean((pred - y[test]) ** 2)) / np.std(y[test]))

    default = rel_rmse(RBFNetworkRegressor(**STUDY_DEFAULT))
    assert default < 0.35 * rel_rmse(RBFNetworkRegressor(spread=0.85))
    assert default < rel_rmse(RBFNetworkRegressor(spread="auto"))
    assert default < rel_rmse(LinearRegression())


def _withheld_layer_reference(net: RBFNetworkRegressor, X: np.ndarray, y: np.ndarray, fold: np.ndarray) -> np.ndarray:
    """The fitted network's layer refitted without ``fold``'s targets, by augmented least squares.

    Same input scaling, centres (every row), spread and ridge as ``net``; the bias
    unpenalised: ``min ‖t_T − b − Φ_T w‖² + r ‖w‖²`` over the other rows ``T``.
    """
    Phi = net.transform_basis(X)
    q = len(X)
    T = y * net.target_scale_ + net.target_offset_
    train = np.setdiff1d(np.arange(q), fold)
    A = np.vstack([
        np.hstack([np.ones((train.size, 1)), Phi[train]]),
        np.hstack([np.zeros((q, 1)), math.sqrt(net.ridge_) * np.eye(q)]),
    ])
    sol = np.linalg.lstsq(A, np.concatenate([T[train], np.zeros(q)]), rcond=None)[0]
    return (sol[0] + Phi[fold] @ sol[1:] - net.target_offset_) / net.target_scale_


@pytest.mark.parametrize("params", [STUDY_DEFAULT, {"method": "exact", "spread": 1.5, "ridge": 1e-3}, {"method": "exact", "spread": "auto", "ridge": "auto"}])
def test_fit_folds_equals_refitting_the_layer_without_each_fold(params: dict) -> None:
    """Closed-form held-out predictions = the same network's layer refitted on the other rows."""
    rng = np.random.default_rng(21)
    X = rng.uniform(-1, 1, size=(90, 6))
    y = np.tanh(2 * X[:, 0]) + 0.5 * X[:, 1] ** 2 + 0.05 * rng.normal(size=90)
    folds = np.array_split(rng.permutation(90), 5)
    net = RBFNetworkRegressor(**params)
    preds = net.fit_folds(X, y, folds)
    full = RBFNetworkRegressor(**params).fit(X, y)
    np.testing.assert_array_equal(net.coef_, full.coef_)  # the fit itself is fit()'s
    for fold, pred in zip(folds, preds):
        ref = _withheld_layer_reference(net, X, y, fold)
        # The reference solves the same problem less stably (a ridge ~1e-14 ‖Φ‖² at the default).
        np.testing.assert_allclose(pred, ref, rtol=0, atol=1e-6 * np.std(y))
        # Withholding the targets matters: the in-sample prediction is much closer to them.
        assert np.mean((pred - y[fold]) ** 2) > np.mean((full.predict(X[fold]) - y[fold]) ** 2)


def test_fit_folds_keeps_the_shape_of_y_and_allows_overlapping_folds() -> None:
    X, y = _data(40, 3, 2, seed=5)
    folds = [np.arange(0, 10), np.arange(5, 15), np.array([39, 0])]
    preds = RBFNetworkRegressor(**STUDY_DEFAULT).fit_folds(X, y, folds)
    assert [p.shape for p in preds] == [(10, 2), (10, 2), (2, 2)]
    one = RBFNetworkRegressor(**STUDY_DEFAULT).fit_folds(X, y[:, 0], folds)
    assert [p.shape for p in one] == [(10,), (10,), (2,)]


@pytest.mark.parametrize(
    ("params", "folds"),
    [
        ({"method": "newrb"}, [np.arange(5)]),
        ({"method": "exact", "ridge": 0.0}, [np.arange(5)]),
        (STUDY_DEFAULT, [np.array([1, 1, 2])]),
        (STUDY_DEFAULT, [np.array([], dtype=int)]),
        (STUDY_DEFAULT, [np.arange(30)]),
        (STUDY_DEFAULT, [np.array([0, 30])]),
    ],
)
def test_fit_folds_refuses_what_has_no_closed_form(params: dict, folds: list) -> None:
    X, y = _data(30, 2, 1, seed=3)
    with pytest.raises(ConfigError, match="fit_folds"):
        RBFNetworkRegressor(**params).fit_folds(X, y, folds)


# ---------------------------------------------------------------------- input checks


def test_plain_arrays_skip_validation_and_give_what_validated_input_gives() -> None:
    """A finite float64 ndarray bypasses validate_data; the fit and predictions are the same as from a list."""
    import pandas as pd

    rng = np.random.default_rng(4)
    X = rng.normal(size=(40, 3))
    y = np.sin(X[:, 0]) + X[:, 1] ** 2
    folds = [np.arange(0, 40, 4), np.arange(1, 40, 4)]
    plain = RBFNetworkRegressor(**STUDY_DEFAULT)
    listed = RBFNetworkRegressor(**STUDY_DEFAULT)
    held_plain = plain.fit_folds(X, y, folds)
    held_listed = listed.fit_folds(X.tolist(), y.tolist(), folds)
    assert plain.n_features_in_ == listed.n_features_in_ == 3
    assert np.array_equal(plain.coef_, listed.coef_) and plain.intercept_ == listed.intercept_
    assert all(np.array_equal(a, b) for a, b in zip(held_plain, held_listed))
    Xt = rng.normal(size=(7, 3))
    assert np.array_equal(plain.predict(Xt), listed.predict(Xt.tolist()))
    # What validate_data refuses is still refused, with its message.
    bad = X.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        RBFNetworkRegressor(**STUDY_DEFAULT).fit(bad, y)
    with pytest.raises(ValueError, match="NaN"):
        plain.predict(bad[:5])
    with pytest.raises(ValueError, match="3 features"):
        plain.predict(Xt[:, :2])
    # A refit on a plain array forgets the feature names of an earlier DataFrame fit, as validate_data does.
    named = RBFNetworkRegressor(**STUDY_DEFAULT).fit(pd.DataFrame(X, columns=["a", "b", "c"]), y)
    assert list(named.feature_names_in_) == ["a", "b", "c"]
    named.fit(X, y)
    assert not hasattr(named, "feature_names_in_")
