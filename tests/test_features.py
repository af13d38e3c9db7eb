"""Tests of placement.features: characteristic values of channel curves and the FeatureBank.

Reference values are analytic (Gaussian bumps and parabolic caps at known
sub-sample positions, linear ramps whose sub-area means are known in closed form);
tolerances are stated beside each check.  Tests on the embedded tire model run when
``placement.tire.TireModel`` is importable.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import placement.features as features_module
from placement.data import Signals
from placement.errors import ConfigError, DataError, FeatureWarning
from placement.features import (
    WINDOW_FACTOR,
    FeatureBank,
    FeatureOptions,
    extract,
    extract_channel,
    feature_names,
)
from placement.names import CONDITION_COLUMNS, FORCES, RATED_CONDITIONS

N_SAMPLES = 512
TAU = np.linspace(-np.pi, np.pi, N_SAMPLES, endpoint=False)
DTAU = TAU[1] - TAU[0]
R_LINER = 0.3035  # m
A_HALF = 0.074  # m, the paper's 148 mm contact length
SPIN = 64.0  # rad/s, about 70 km/h
W_U = WINDOW_FACTOR["displacement"]  # the tests' default channel is a displacement
MM = 1e3 * R_LINER  # mm of arc per rad


def derived(n: int, *, a: float | np.ndarray = A_HALF, radius: float = R_LINER, spin: float = SPIN) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "contact_half_length_m": np.broadcast_to(np.asarray(a, dtype=float), (n,)).copy(),
            "deflection_m": np.full(n, 0.025),
            "spin_rad_s": np.full(n, spin),
            "rolling_radius_m": np.full(n, 0.308),
            "liner_radius_m": np.full(n, radius),
        }
    )


def gauss(centre: np.ndarray, width: float, tau: np.ndarray = TAU) -> np.ndarray:
    """Unit Gaussian bumps, one row per centre (rad), width in rad."""
    return np.exp(-0.5 * ((tau[None, :] - np.asarray(centre, dtype=float)[:, None]) / width) ** 2)


def run(curves, *, response="U1", position="crown", der=None, **kw):
    # These tests check the numerics on windows of a known contact length: oracle mode.
    kw.setdefault("windows", "oracle")
    curves = np.asarray(curves, dtype=float)
    der = derived(len(curves)) if der is None else der
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeatureWarning)
        names, values, counts = extract_channel(curves, position=position, response=response, angle=kw.pop("angle", TAU), derived=der, **kw)
    short = [n.split(".", 2)[2] for n in names]
    return pd.DataFrame(values, columns=short), counts


def three_extrema(n: int, rng: np.random.Generator, width_samples: float = 6.0):
    """max – min – max at random sub-sample positions inside the window.

    Returns the curves (n, N_SAMPLES), the exact extremum positions (n, 3) in rad
    and the exact extremum values (n, 3) of the analytic sum of bumps (the tails
    overlap, so these differ slightly from the bump centres and heights).
    """
    c = np.column_stack(
        [rng.uniform(-0.45, -0.30, n), rng.uniform(-0.05, 0.05, n), rng.uniform(0.30, 0.45, n)]
    )
    amp = np.column_stack([rng.uniform(1, 3, n), -rng.uniform(1, 3, n), rng.uniform(1, 3, n)])
    w = width_samples * DTAU

    def f(t, order=0):
        z = (t[..., None] - c[:, None, :]) / w  # (n, points, bumps)
        g = amp[:, None, :] * np.exp(-0.5 * z**2)
        if order == 0:
            return 5.0 + g.sum(axis=2)
        if order == 1:
            return (-z / w * g).sum(axis=2)
        return ((z**2 - 1) / w**2 * g).sum(axis=2)

    y = f(np.broadcast_to(TAU, (n, TAU.size)))
    t = c.copy()
    for _ in range(30):  # Newton on the analytic derivative, from the bump centres
        t = t - f(t, 1) / f(t, 2)
    return y, t, f(t)


# ------------------------------------------------------------------------ names, table
def test_feature_names_fixed_length_and_documented():
    u = feature_names("crown", "U2")
    acc = feature_names("sidewall_r", "A3")
    assert len(u) == 43 and len(acc) == 62 and len(set(acc)) == 62
    assert all(n.startswith("crown.U2.") for n in u)
    assert [n.split(".", 2)[2] for n in acc[:43]] == [n.split(".", 2)[2] for n in u]
    assert all(n.endswith("_n") for n in acc[43:])
    # every name is in the module docstring's table, ranges written "h1 … h5", "A_max … C_max"
    documented = set(re.findall(r"``([A-Za-z0-9_*]+)``", features_module.__doc__))
    for name in acc:
        short = name.split(".", 2)[2]
        family = re.sub(r"^[BC]_", "A_", re.sub(r"^d\d\d$", "d12", re.sub(r"^([ht])\d$", r"\g<1>1", short)))
        assert short in documented or family in documented or (short.endswith("_n") and "*_n" in documented), short
    assert len(feature_names("crown", "A1", options=FeatureOptions(n_extrema=3))) == 62 - 2 * 2 - 2 - 2


def test_unknown_channel_and_bad_inputs_raise_named_errors():
    y = np.ones((3, N_SAMPLES))
    with pytest.raises(ConfigError, match="position 'hub'"):
        extract_channel(y, position="hub", response="A1", angle=TAU, derived=derived(3))
    with pytest.raises(ConfigError, match="response 'A4'"):
        extract_channel(y, position="crown", response="A4", angle=TAU, derived=derived(3))
    with pytest.raises(DataError, match="shape"):
        extract_channel(y[0], position="crown", response="A1", angle=TAU, derived=derived(3))
    with pytest.raises(DataError, match="angle"):
        extract_channel(y, position="crown", response="A1", angle=TAU[::-1], derived=derived(3))
    with pytest.raises(DataError, match="2 rows for 3"):
        extract_channel(y, position="crown", response="A1", angle=TAU, derived=derived(2))
    with pytest.raises(DataError, match="spin_rad_s"):
        extract_channel(y, position="crown", response="A1", angle=TAU, derived=derived(3).drop(columns="spin_rad_s"))
    with pytest.raises(ConfigError, match="noise_sd"):
        extract_channel(y, position="crown", response="A1", angle=TAU, derived=derived(3), noise_sd=-1.0)
    with pytest.raises(ConfigError, match="noise_sd"):
        extract_channel(y, position="crown", response="A1", angle=TAU, derived=derived(3), noise_sd=np.ones(2))
    with pytest.raises(ConfigError, match="n_extrema"):
        FeatureOptions(n_extrema=0)


# ----------------------------------------------------------------- sub-sample extrema
@pytest.mark.parametrize("width_samples", [3.0, 6.0, 12.0])
def test_extrema_of_gaussian_bumps_recovered_to_subsample_accuracy(width_samples):
    rng = np.random.default_rng(11)
    y, c, peak = three_extrema(200, rng, width_samples)
    f, counts = run(y)
    assert (f["n_extrema"] == 3).all()
    t = f[["t1", "t2", "t3"]].to_numpy() / MM
    h = f[["h1", "h2", "h3"]].to_numpy()
    # 3-point parabola on a Gaussian: location within 0.02 sample spacings (the
    # nearest sample alone is off by up to 0.5), value within 0.1 % of the bump height.
    assert np.abs(t - c).max() < 0.02 * DTAU
    assert np.abs(h - peak).max() < 1e-3 * np.abs(peak - 5.0).max()
    nearest = TAU[np.abs(TAU[None, None, :] - c[..., None]).argmin(axis=2)]
    assert np.abs(nearest - c).max() > 0.3 * DTAU  # the test can tell interpolation from none
    np.testing.assert_allclose(f["d12"], (c[:, 1] - c[:, 0]) * MM, atol=0.04 * DTAU * MM)
    np.testing.assert_allclose(f["S"], (c[:, 2] - c[:, 0]) * MM, atol=0.04 * DTAU * MM)
    np.testing.assert_allclose(f["S1"], -c[:, 0] * MM, atol=0.02 * DTAU * MM)
    np.testing.assert_allclose(f["S2"], c[:, 2] * MM, atol=0.02 * DTAU * MM)
    assert f[["h4", "h5", "t4", "t5", "d34", "d45"]].isna().all().all()
    assert counts["fewer_extrema"] == 200
    np.testing.assert_allclose(f["h0"], 5.0, rtol=0, atol=1e-12)


def test_parabolic_cap_is_exact_on_a_nonuniform_grid():
    """A curve that is exactly a parabola around its peak is recovered to round-off, any spacing."""
    rng = np.random.default_rng(5)
    grid = np.sort(TAU + rng.uniform(-0.3, 0.3, TAU.size) * DTAU)
    centres = rng.uniform(-0.2, 0.2, 50)
    y = np.maximum(2.0 - ((grid[None, :] - centres[:, None]) / (4 * DTAU)) ** 2, 0.0)
    f, _ = run(y, angle=grid)
    np.testing.assert_allclose(f["t1"] / MM, centres, rtol=0, atol=1e-12)
    np.testing.assert_allclose(f["h1"], 2.0, rtol=1e-12)
    np.testing.assert_allclose(f["max_at"] / MM, centres, rtol=0, atol=1e-12)


def test_selection_matches_scipy_per_curve():
    """The one-call search over all conditions equals scipy.signal.find_peaks run curve by curve."""
    from scipy.signal import find_peaks

    rng = np.random.default_rng(8)
    n = 40
    a = rng.uniform(0.05, 0.1, n)
    y = np.zeros((n, N_SAMPLES))
    for _ in range(9):  # more extrema than slots on most curves
        y += rng.uniform(-3, 3, (n, 1)) * gauss(rng.uniform(-0.5, 0.5, n), rng.uniform(3, 10) * DTAU)
    f, _ = run(y, der=derived(n, a=a), noise_sd=0.0)
    for i in range(n):
        own = np.abs(TAU) <= W_U * a[i] / R_LINER
        yw, tw = y[i, own], TAU[own]
        thr = max(0.01 * np.ptp(yw), 1e-12 * np.abs(yw).max(), 1e-12)
        found = [find_peaks(s * yw, prominence=thr) for s in (1.0, -1.0)]
        idx = np.concatenate([found[0][0], found[1][0]])
        prom = np.concatenate([found[0][1]["prominences"], found[1][1]["prominences"]])
        assert f.loc[i, "n_extrema"] == idx.size
        top = np.sort(idx[np.argsort(-prom, kind="stable")[:5]])
        got = f.loc[i, [f"t{k}" for k in range(1, 6)]].to_numpy(dtype=float) / MM
        got = got[np.isfinite(got)]
        assert got.size == top.size
        # the interpolated location lies within half a sample of scipy's peak sample
        assert np.all(np.abs(got - tw[top]) <= 0.5 * DTAU + 1e-12), i


# ------------------------------------------------------------------------ noise
def test_noise_aware_threshold_suppresses_spurious_extrema():
    rng = np.random.default_rng(21)
    n = 400
    clean = 1.0 * gauss(np.full(n, 0.05), 8 * DTAU)
    for sd in (0.01, 0.1):
        noisy = clean + sd * rng.standard_normal(clean.shape)
        f, _ = run(noisy, response="A1")  # the ~100-sample window of an acceleration
        # documented rate at the default 7 σ: about 0.5 % of curves; allow 2 %
        assert (f["n_extrema"] != 1).mean() <= 0.02
        # Location noise: the peak sample wanders where the bump is within ~2 σ of its
        # top, |x| < w·sqrt(4σ/A) = 1.6 samples (σ = 0.01) and 5 samples (σ = 0.1).
        err = np.abs(f["t1"] / MM - 0.05) / DTAU
        assert np.nanpercentile(err, 95) < (2.0 if sd == 0.01 else 6.0)
    # a fixed threshold without the noise term lets noise through: the test can fail
    f_fixed, _ = run(clean + 0.1 * rng.standard_normal(clean.shape), response="A1", noise_sd=0.0)
    assert (f_fixed["n_extrema"] > 1).mean() > 0.5


def test_noise_estimate_matches_the_true_level():
    """With noise_sd=None the estimate from the baseline region gives the same result as the true σ."""
    rng = np.random.default_rng(4)
    clean = 3.0 * gauss(np.zeros(300), 6 * DTAU)
    sd = 0.05
    noisy = clean + sd * rng.standard_normal(clean.shape)
    f_est, _ = run(noisy, response="A1")
    f_true, _ = run(noisy, response="A1", noise_sd=sd)
    agree = (f_est["n_extrema"] == f_true["n_extrema"]).mean()
    assert agree >= 0.97
    # per-condition noise levels: a huge level on one row makes only that row flat
    levels = np.full(300, sd)
    levels[7] = 10.0
    f_rows, counts = run(noisy, response="A1", noise_sd=levels)
    assert np.isnan(f_rows.loc[7, "t1"]) and counts["flat"] == 1
    pd.testing.assert_frame_equal(f_rows.drop(index=7), f_true.drop(index=7))


# ------------------------------------------------------------ flat, truncated, inf
def test_flat_curve_gives_nan_locations_and_one_counted_warning():
    y = np.full((4, N_SAMPLES), 3.5)
    with pytest.warns(FeatureWarning) as record:
        names, values, counts = extract_channel(y, position="crown", response="A1", angle=TAU, derived=derived(4))
    assert len([w for w in record if issubclass(w.category, FeatureWarning)]) == 1
    assert "crown.A1:flat 4" in str(record[0].message)
    f = pd.DataFrame(values, columns=[n.split(".", 2)[2] for n in names])
    assert counts["flat"] == 4
    for col in ["h1", "t1", "S", "S1", "max_at", "B_min_at", "contact_len", "contact_len_slope"]:
        assert f[col].isna().all(), col
    for col in ["h0", "max", "min", "A_mean", "B_mean", "C_max"]:
        np.testing.assert_allclose(f[col], 3.5, err_msg=col)
    np.testing.assert_allclose(f["ptp"], 0.0, atol=0)
    np.testing.assert_allclose(f["auc"], 0.0, atol=1e-9)
    np.testing.assert_allclose(f["h0_n"], 3.5 / (SPIN**2 * R_LINER))
    assert (f["n_extrema"] == 0).all()


def test_round_off_on_a_physically_zero_channel_is_flat():
    rng = np.random.default_rng(0)
    y = 1e-19 * rng.standard_normal((5, N_SAMPLES))  # e.g. crown U3 in free rolling
    f, counts = run(y, response="U3")
    assert counts["flat"] == 5 and f["t1"].isna().all()


def test_truncated_and_non_finite_curves_give_nan_and_counts_without_touching_others():
    rng = np.random.default_rng(2)
    y, c, amp = three_extrema(6, rng)
    ref, _ = run(y)
    bad = y.copy()
    bad[1, TAU > 0.2] = np.nan  # truncated through the window's exit side
    bad[2, TAU > 2.5] = np.nan  # truncated in the baseline region only
    bad[3, 100] = np.inf
    bad[4, 256] = -np.inf
    bad[5, :] = np.nan
    f, counts = run(bad)
    assert counts["truncated"] == 2 and counts["non_finite"] == 2
    assert f.loc[1].drop(["h0", "h0_n"], errors="ignore").isna().all()
    assert np.isfinite(f.loc[1, "h0"])
    assert f.loc[[3, 4]].isna().all().all()
    assert f.loc[5].isna().all()
    pd.testing.assert_series_equal(f.loc[0], ref.loc[0])
    # NaN only in the baseline region: every window feature as before, h0 from the rest
    window = [col for col in f.columns if col not in ("h0", "auc")]
    pd.testing.assert_series_equal(f.loc[2, window], ref.loc[2, window])
    np.testing.assert_allclose(f.loc[2, "h0"], 5.0, atol=1e-12)


def test_inputs_are_not_modified_and_float32_is_accepted():
    rng = np.random.default_rng(3)
    y, _, _ = three_extrema(10, rng)
    y[0, 3] = np.nan
    y[1, 5] = np.inf
    keep = y.copy()
    der = derived(10)
    der_keep = der.copy()
    run(y, der=der)
    np.testing.assert_array_equal(y, keep)
    pd.testing.assert_frame_equal(der, der_keep)
    f32, _ = run(y.astype(np.float32))
    f64, _ = run(y.astype(np.float32).astype(np.float64))
    pd.testing.assert_frame_equal(f32, f64)


def test_empty_batch():
    f, counts = run(np.empty((0, N_SAMPLES)), response="A1")
    assert f.shape == (0, 62) and not counts


# --------------------------------------------------------------- areas and lengths
def test_sub_area_means_and_extremes_of_a_ramp_are_exact():
    """y = τ: the mean over [lo, hi] is (lo + hi)/2, the max sits on the upper edge."""
    a = np.array([0.06, 0.074, 0.09])
    y = np.tile(TAU, (3, 1))
    f, _ = run(y, der=derived(3, a=a))
    half = a / R_LINER
    tw = np.minimum(W_U * half, np.pi / 2)  # the window is capped at a quarter revolution
    np.testing.assert_allclose(f["A_mean"], (-tw - half) / 2, atol=1e-12)
    np.testing.assert_allclose(f["B_mean"], 0.0, atol=1e-12)
    np.testing.assert_allclose(f["C_mean"], (tw + half) / 2, atol=1e-12)
    np.testing.assert_allclose(f["A_max"], -half, atol=1e-12)
    np.testing.assert_allclose(f["A_max_at"], -half * MM, atol=1e-9)
    np.testing.assert_allclose(f["C_min"], half, atol=1e-12)
    np.testing.assert_allclose(f["max_at"], tw * MM, atol=1e-9)
    # ∫ (τ − h0) ds over a symmetric window, h0 the median of the top quarter (≈ 0)
    np.testing.assert_allclose(f["auc"], -f["h0"] * 2 * tw * MM, atol=1e-9)


def test_area_under_a_bump_and_contact_length_from_entry_exit_peaks():
    """Crown-A1-like curve: baseline Ω²R, peaks at ±a, a trough in the patch."""
    rng = np.random.default_rng(6)
    n = 50
    a = rng.uniform(0.06, 0.09, n)
    half = a / R_LINER
    base = SPIN**2 * R_LINER
    w = 5 * DTAU
    wt = 0.25 * half  # trough width, rad: its tails at ±a are e^-8 of it, too small to move the peaks
    trough = np.exp(-0.5 * (TAU[None, :] / wt[:, None]) ** 2)
    y = base * (1 + 0.8 * gauss(-half, w) + 0.9 * gauss(half, w) - 0.95 * trough)
    f, counts = run(y, response="A1", der=derived(n, a=a))
    np.testing.assert_allclose(f["contact_len"], 2 * a * 1e3, atol=0.04 * DTAU * MM)
    assert (f["n_extrema"] == 3).all()
    np.testing.assert_allclose(f["h0_n"], 1.0, rtol=1e-6)
    np.testing.assert_allclose(f["h1_n"], f["h1"] / base, rtol=1e-12)
    expected_auc = base * np.sqrt(2 * np.pi) * (0.8 * w + 0.9 * w - 0.95 * wt) * MM
    np.testing.assert_allclose(f["auc"], expected_auc, rtol=2e-3)
    assert "no_contact_peaks" not in counts


def test_contact_length_from_steepest_slopes_of_a_flat_patch():
    """U1-like: a flat patch (|τ| < a/R) with smooth shoulders; the slope peaks at the edges."""
    a = np.array([0.065, 0.08])
    half = a / R_LINER
    k = 0.5 / DTAU
    # smooth step down at -half and up at +half (logistic); steepest exactly at ±half
    y = -0.02 * (1 / (1 + np.exp(-k * (TAU[None] + half[:, None]))) - 1 / (1 + np.exp(-k * (TAU[None] - half[:, None]))))
    f, _ = run(y, der=derived(2, a=a))
    np.testing.assert_allclose(f["contact_len_slope"], 2 * a * 1e3, atol=0.1 * DTAU * MM)


def test_unknown_contact_length_uses_the_fallback_window_and_blanks_sub_areas():
    rng = np.random.default_rng(9)
    y, c, _ = three_extrema(4, rng)
    der = derived(4, a=np.array([A_HALF, np.nan, A_HALF, np.nan]))
    f, counts = run(y, der=der)
    assert counts["no_contact_length"] == 2
    area = [col for col in f.columns if col[:2] in ("A_", "B_", "C_")]
    assert f.loc[[1, 3], area].isna().all().all() and f.loc[[0, 2], area].notna().all().all()
    np.testing.assert_allclose(f.loc[[1, 3], "t2"] / MM, c[[1, 3], 1], atol=0.02 * DTAU)


def test_normalised_twins_only_for_accelerations():
    rng = np.random.default_rng(1)
    y, _, _ = three_extrema(5, rng)
    fa, _ = run(y, response="A2")
    fu, _ = run(y, response="U2")
    fe, _ = run(y, response="LE2")  # same window as an acceleration
    assert not any(col.endswith("_n") for col in fu.columns + fe.columns)
    omega2r = SPIN**2 * R_LINER
    for col in ["h0", "h2", "max", "ptp", "B_mean", "C_min", "auc"]:
        np.testing.assert_allclose(fa[f"{col}_n"], fa[col] / omega2r, rtol=1e-12)
        np.testing.assert_array_equal(fa[col], fe[col])


# ------------------------------------------------------------------ properties
LOCATION = ["t1", "t2", "t3", "d12", "d23", "S", "S1", "S2", "max_at", "min_at"]
AMPLITUDE = ["h0", "h1", "h2", "h3", "max", "min", "ptp", "A_max", "B_min", "C_mean", "auc"]


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shift=st.floats(-0.05, 0.05), seed=st.integers(0, 2**32 - 1))
def test_translation_shifts_locations_by_the_same_arc(shift, seed):
    rng = np.random.default_rng(seed)
    c = np.column_stack([rng.uniform(-0.4, -0.3, 3), rng.uniform(-0.03, 0.03, 3), rng.uniform(0.3, 0.4, 3)])
    amp = np.array([2.0, -1.5, 2.5])
    w = 6 * DTAU

    def curve(offset):
        return 1.0 + sum(amp[i] * gauss(c[:, i] + offset, w) for i in range(3))

    f0, _ = run(curve(0.0))
    f1, _ = run(curve(shift))
    moved = f1[["t1", "t2", "t3", "S1", "max_at", "min_at"]].to_numpy() - f0[["t1", "t2", "t3", "S1", "max_at", "min_at"]].to_numpy()
    sign = np.array([1, 1, 1, -1, 1, 1])
    # two interpolation errors of ≤ 0.02 samples each
    np.testing.assert_allclose(moved * sign, shift * MM, atol=0.04 * DTAU * MM)
    np.testing.assert_allclose(f1[["d12", "d23", "S"]], f0[["d12", "d23", "S"]], atol=0.04 * DTAU * MM)
    np.testing.assert_allclose(f1[["h1", "h2", "h3"]], f0[["h1", "h2", "h3"]], atol=5e-3)


@settings(max_examples=30, deadline=None)
@given(scale=st.floats(1e-3, 1e3), seed=st.integers(0, 2**32 - 1), noisy=st.booleans())
def test_scaling_scales_amplitudes_and_keeps_locations(scale, seed, noisy):
    rng = np.random.default_rng(seed)
    y, _, _ = three_extrema(8, rng)
    if noisy:
        y = y + 0.02 * rng.standard_normal(y.shape)
    f0, _ = run(y)
    f1, _ = run(scale * y)
    np.testing.assert_array_equal(f1["n_extrema"], f0["n_extrema"])
    np.testing.assert_allclose(f1[AMPLITUDE], scale * f0[AMPLITUDE], rtol=1e-9, atol=1e-9 * scale)
    np.testing.assert_allclose(f1[LOCATION], f0[LOCATION], rtol=1e-9, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_others=st.integers(1, 12), row=st.integers(0, 12))
def test_features_do_not_depend_on_the_other_conditions(seed, n_others, row):
    rng = np.random.default_rng(seed)
    y, _, _ = three_extrema(n_others + 1, rng)
    y = y + 0.01 * rng.standard_normal(y.shape)
    a = rng.uniform(0.04, 0.11, n_others + 1)
    spin = 64.0
    # defects in the other rows: flat, NaN, inf, unknown contact length
    kinds = rng.integers(0, 5, n_others + 1)
    i = row % (n_others + 1)
    for j in range(n_others + 1):
        if j == i:
            continue
        if kinds[j] == 1:
            y[j] = 2.0
        elif kinds[j] == 2:
            y[j, rng.integers(0, N_SAMPLES)] = np.nan
        elif kinds[j] == 3:
            y[j, rng.integers(0, N_SAMPLES)] = np.inf
        elif kinds[j] == 4:
            a[j] = np.nan
    der = derived(n_others + 1, a=a, spin=spin)
    batch, _ = run(y, response="A3", der=der)
    alone, _ = run(y[i : i + 1], response="A3", der=der.iloc[i : i + 1].reset_index(drop=True))
    np.testing.assert_allclose(batch.loc[i].to_numpy(), alone.loc[0].to_numpy(), rtol=1e-12, atol=1e-12, equal_nan=True)


# ------------------------------------------------------------------ the bank
def synthetic_signals(n: int = 6, seed: int = 0) -> Signals:
    rng = np.random.default_rng(seed)
    positions = ("crown", "sidewall_r")
    responses = ("A1", "U2")
    values = np.empty((n, 2, 2, N_SAMPLES))
    for p in range(2):
        for r in range(2):
            values[:, p, r], _, _ = three_extrema(n, rng)
    values[0, 1, 1] = 0.0  # one flat channel-condition
    conditions = pd.DataFrame({c: np.full(n, RATED_CONDITIONS[c]) for c in CONDITION_COLUMNS})
    conditions["slip_ratio"] = np.linspace(0, 0.1, n)
    forces = pd.DataFrame({f: rng.normal(size=n) for f in FORCES})
    return Signals(values, TAU, conditions, forces, derived(n), positions=positions, responses=responses)


def test_extract_builds_a_bank_with_one_warning():
    sig = synthetic_signals()
    with pytest.warns(FeatureWarning) as record:
        bank = extract(sig)
    assert len([w for w in record if issubclass(w.category, FeatureWarning)]) == 1
    assert isinstance(bank, FeatureBank)
    assert len(bank) == 6 and bank.values.shape == (6, 2 * 62 + 2 * 43) and bank.values.dtype == np.float64
    assert bank.channels == [("crown", "A1"), ("crown", "U2"), ("sidewall_r", "A1"), ("sidewall_r", "U2")]
    cols = bank.columns_of("sidewall_r", "U2")
    assert [bank.names[i] for i in cols] == feature_names("sidewall_r", "U2")
    names, values, _ = extract_channel(
        sig.sel("sidewall_r", "U2"), position="sidewall_r", response="U2", angle=sig.angle, derived=sig.derived, warn=False
    )
    np.testing.assert_array_equal(bank.values[:, cols], values)
    np.testing.assert_array_equal(bank.select(["crown.A1.h2", "sidewall_r.U2.t1"]), bank.frame()[["crown.A1.h2", "sidewall_r.U2.t1"]].to_numpy())
    assert bank.warning_counts["sidewall_r.U2:flat"] == 1
    assert bank.nan_counts["sidewall_r.U2.t1"] == 1 and bank.nan_counts["crown.A1.t1"] == 0
    assert list(bank.frame().columns) == list(bank.names)
    with pytest.raises(ValueError):
        bank.values[0, 0] = 1.0  # read-only: shared by every trial
    with pytest.raises(ConfigError, match="no feature 'crown.A1.h9'"):
        bank.select(["crown.A1.h9"])
    with pytest.raises(ConfigError, match="no channel crown.A3"):
        bank.columns_of("crown", "A3")
    sub = bank.subset([1, 2])
    np.testing.assert_array_equal(sub.values, bank.values[[1, 2]])


def test_extract_channels_and_noise_mapping():
    sig = synthetic_signals()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeatureWarning)
        bank = extract(sig, channels=[("sidewall_r", "A1")], noise_sd={"A1": 1e6})
        assert bank.channels == [("sidewall_r", "A1")] and bank.n_features == 62
        assert bank.warning_counts["sidewall_r.A1:flat"] == 6  # a huge noise level hides everything
        override = extract(sig, channels=[("sidewall_r", "A1")], noise_sd={"A1": 1e6, "sidewall_r.A1": 0.0})
        assert override.nan_counts["sidewall_r.A1.t1"] == 0
    with pytest.raises(ConfigError, match="crown.LE2 is not in the signals"):
        extract(sig, channels=[("crown", "LE2")])
    with pytest.raises(ConfigError, match="noise_sd keys"):
        extract(sig, noise_sd={"rim_l.A1": 1.0})


# -------------------------------------------------------- the embedded tire model
@pytest.fixture(scope="module")
def tire_signals():
    from placement.tire import TireModel  # a missing or broken project module fails the test

    model = TireModel
    rows = [dict(RATED_CONDITIONS)]
    rows += [dict(RATED_CONDITIONS, slip_ratio=s) for s in (0.025, 0.05, 0.1)]
    rows += [dict(RATED_CONDITIONS, slip_angle_deg=d) for d in (2.0, 4.0, 8.0)]
    return model().simulate(pd.DataFrame(rows), n_samples=512)


def test_tire_crown_u2_peaks_on_entry_and_exit(tire_signals):
    f, _ = run(tire_signals.sel("crown", "U2"), response="U2", der=tire_signals.derived)
    # paper §5.1.1: a positive peak on the entry side, a negative one after the exit
    assert (f["max_at"] < 0).all() and (f["min_at"] > 0).all()
    free = tire_signals.conditions["slip_ratio"].to_numpy() == 0  # no wind-up offset of the baseline
    assert (f.loc[free, "n_extrema"] >= 2).all() and (f["n_extrema"] >= 1).all()
    assert (f.loc[free, "max"] > f.loc[free, "h0"]).all() and (f.loc[free, "min"] < f.loc[free, "h0"]).all()


def test_tire_sidewall_a1_has_three_extrema(tire_signals):
    for side in ("sidewall_l", "sidewall_r"):
        f, _ = run(tire_signals.sel(side, "A1"), response="A1", der=tire_signals.derived)
        assert (f["n_extrema"] >= 3).all(), side


def test_tire_crown_a1_contact_length_is_the_peak_to_peak_distance(tire_signals):
    """The estimate is the distance between the curve's outer A1 maxima, whatever the model puts there."""
    from scipy.signal import find_peaks

    y = tire_signals.sel("crown", "A1")
    f, _ = run(y, response="A1", der=tire_signals.derived)
    mm = 1e3 * tire_signals.derived["liner_radius_m"].to_numpy()
    for i in range(len(y)):
        peaks, props = find_peaks(y[i], prominence=0.25 * np.ptp(y[i]))
        t = tire_signals.angle[peaks] * mm[i]
        t = t[np.abs(t) < 2.5e3 * tire_signals.derived["contact_half_length_m"].iloc[i]]
        np.testing.assert_allclose(f.loc[i, "contact_len"], t.max() - t.min(), atol=tire_signals.angle[1] * mm[i] - tire_signals.angle[0] * mm[i])


def test_tire_crown_a1_contact_length_within_ten_percent(tire_signals):
    # Measured intelligent-tire practice (Cheli et al. 2011): the A1 peak-to-peak
    # distance estimates the contact length within ~10 %.
    f, _ = run(tire_signals.sel("crown", "A1"), response="A1", der=tire_signals.derived)
    two_a = 2e3 * tire_signals.derived["contact_half_length_m"].to_numpy()
    np.testing.assert_allclose(f["contact_len"], two_a, rtol=0.10)


def test_tire_all_channels_finite_or_counted(tire_signals):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeatureWarning)
        bank = extract(tire_signals)
    assert bank.n_features == 7 * (3 * 62 + 6 * 43)
    # every NaN is accounted for by a counted reason of its channel
    for (p, r) in bank.channels:
        cols = bank.columns_of(p, r)
        has_nan = np.isnan(bank.values[:, cols]).any()
        counted = any(k.startswith(f"{p}.{r}:") for k in bank.warning_counts)
        assert counted or not has_nan, (p, r)
    # the paper's characteristic values exist at the rated point where the paper shows them
    rated = bank.frame().iloc[0]
    for name in ["crown.U2.h0", "crown.U2.h1", "crown.U2.h2", "crown.U2.S", "sidewall_r.A1.h3", "sidewall_r.A3.h3"]:
        assert np.isfinite(rated[name]), name
