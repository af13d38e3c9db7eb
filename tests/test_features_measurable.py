"""Features see only what a car measures: the ``windows`` modes of placement.features.

In ``"estimated"`` and ``"rated"`` modes nothing may read the simulator's true contact
length, deflection or rolling radius: a dataset whose derived columns are true,
constant or absent must give identical features and identical evaluator metrics.
``"oracle"`` must change with them.  Synthetic curves check the estimate, the
plausibility rule and the fallback against analytic edge positions.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placement.data import Signals
from placement.designs import make_design
from placement.errors import ConfigError, FeatureWarning, PlacementWarning
from placement.evaluate import Evaluator, EvaluatorSettings, feature_indices
from placement.features import (
    LENGTH_CUES,
    MAX_CENTRE_OFFSET,
    PLAUSIBLE_HALF_LENGTH,
    WINDOW_MODES,
    extract,
    extract_channel,
    measurable_geometry,
)
from placement.names import (
    NOMINAL_LINER_RADIUS_M,
    NOMINAL_ROLLING_RADIUS_M,
    RATED_CONDITIONS,
    RATED_CONTACT_HALF_LENGTH_M,
)
from placement.sensitivity import tire_inputs
from placement.sensors import SensorSet
from placement.tire import TireModel

ORACLE_COLUMNS = ("contact_half_length_m", "deflection_m", "rolling_radius_m")
N_SAMPLES = 512
TAU = np.linspace(-np.pi, np.pi, N_SAMPLES, endpoint=False)
STEP_MM = (TAU[1] - TAU[0]) * NOMINAL_LINER_RADIUS_M * 1e3  # 3.72 mm of arc per sample
RATED_MM = 1e3 * RATED_CONTACT_HALF_LENGTH_M

SETS = {
    "acceleration": SensorSet.from_responses({"sidewall_r": ["A1", "A3"]}),
    "strain": SensorSet.from_responses({"sidewall_l": ["LE2"]}),
    "displacement": SensorSet.from_responses({"crown": ["U1", "U2"], "sidewall_l": ["U3"]}),
    "mixed": SensorSet.from_responses({"crown": ["A1", "LE2"], "shoulder_r": ["U1"]}),
}


# ----------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def variants() -> dict[str, Signals]:
    """One simulation; copies differing only in the oracle derived columns."""
    true = TireModel().simulate(make_design("extended", n=60, seed=3), n_samples=N_SAMPLES)
    n = len(true)
    constant = true.derived.copy()
    absent = true.derived.copy()
    for c in ORACLE_COLUMNS:
        constant[c] = float(np.median(true.derived[c]))
        absent[c] = np.nan
    out = {"true": true}
    for name, derived in (("constant", constant), ("absent", absent)):
        out[name] = Signals(true.values, true.angle, true.conditions, true.forces, derived, true.positions, true.responses)
    assert len(out["absent"]) == n
    return out


@pytest.fixture(scope="module")
def design_runs() -> Signals:
    from placement.sensitivity import design, simulate_design

    return simulate_design(design(tire_inputs("load_N"), n_nodes=3), TireModel(), n_samples=N_SAMPLES)


def _evaluator(signals: Signals, windows: str, indices: pd.DataFrame | None = None) -> Evaluator:
    settings = EvaluatorSettings(
        windows=windows,
        selection="none" if indices is None else "mdrm",
        driving_inputs={"Fx": ("slip_ratio", "load_N"), "Fy": ("slip_angle_deg", "load_N")},
        n_repeats=2,
        seed=5,
    )
    return Evaluator(signals, settings=settings, indices=indices)


def _same_metrics(a: dict[str, float], b: dict[str, float]) -> bool:
    return a.keys() == b.keys() and all((math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k] for k in a)


# ------------------------------------------------- measurable modes ignore oracles
@pytest.mark.parametrize("windows", ["estimated", "rated"])
def test_bank_is_identical_whatever_the_oracle_columns_hold(variants, windows):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeatureWarning)
        banks = {k: extract(v, windows=windows) for k, v in variants.items()}
    ref = banks["true"]
    assert np.isfinite(ref.values).any()
    for name in ("constant", "absent"):
        assert banks[name].names == ref.names
        np.testing.assert_array_equal(banks[name].values, ref.values)  # NaN positions equal too
        assert banks[name].warning_counts == ref.warning_counts


@pytest.mark.parametrize("windows", ["estimated", "rated"])
@pytest.mark.parametrize("kind", list(SETS))
def test_evaluator_metrics_are_identical_whatever_the_oracle_columns_hold(variants, windows, kind):
    results = {k: _evaluator(v, windows).evaluate(SETS[kind]) for k, v in variants.items()}
    ref = results["true"]
    assert np.isfinite(ref.metrics["mre"])
    for name in ("constant", "absent"):
        assert _same_metrics(results[name].metrics, ref.metrics), (name, results[name].metrics, ref.metrics)
        assert results[name].features == ref.features
        assert results[name].warnings == ref.warnings


def test_mdrm_selection_is_identical_whatever_the_oracle_columns_hold(variants, design_runs):
    inputs = tire_inputs("load_N")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        indices = feature_indices(None, inputs, n_nodes=3, signals=design_runs, windows="estimated")
        results = {k: _evaluator(v, "estimated", indices).evaluate(SETS["mixed"]) for k, v in variants.items()}
    for name in ("constant", "absent"):
        assert _same_metrics(results[name].metrics, results["true"].metrics)
        assert results[name].features == results["true"].features


def test_oracle_mode_does_read_the_true_length(variants):
    """The control: without it, the identity tests above could pass vacuously."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeatureWarning)
        true = extract(variants["true"], channels=[("crown", "LE2")], windows="oracle")
        constant = extract(variants["constant"], channels=[("crown", "LE2")], windows="oracle")
    both = np.isfinite(true.values) & np.isfinite(constant.values)
    assert (true.values[both] != constant.values[both]).sum() > 100
    m_true = _evaluator(variants["true"], "oracle").evaluate(SETS["strain"]).metrics
    m_const = _evaluator(variants["constant"], "oracle").evaluate(SETS["strain"]).metrics
    assert not _same_metrics(m_true, m_const)


def test_oracle_length_is_never_a_feature_and_measured_ones_say_their_source(variants):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeatureWarning)
        bank = {w: extract(variants["true"], channels=[("crown", "LE2"), ("crown", "U2")], windows=w) for w in WINDOW_MODES}
    assert np.isnan(bank["oracle"].select(["crown.LE2.window_half_len"])).all()
    np.testing.assert_array_equal(bank["rated"].select(["crown.LE2.window_half_len", "crown.U2.window_half_len"]), RATED_MM)
    # crown LE2 shows the patch: its estimate follows the true half-length (peak cue, ~6 % long)
    est = bank["estimated"].select(["crown.LE2.window_half_len"])[:, 0]
    true_mm = 1e3 * variants["true"].derived["contact_half_length_m"].to_numpy()
    assert np.corrcoef(est, true_mm)[0, 1] > 0.98
    assert np.median(est / true_mm) == pytest.approx(1.0, abs=0.1)
    # U2 carries no cue: rated windows by design, not counted as a fallback
    assert "U2" not in LENGTH_CUES
    np.testing.assert_array_equal(bank["estimated"].select(["crown.U2.window_half_len"]), RATED_MM)
    assert not any(k.endswith("rated_window") for k in bank["estimated"].warning_counts)


# ------------------------------------------------------------ spin from wheel speed
def test_spin_from_speed_with_the_nominal_rolling_radius_and_evaluator_without_derived(variants):
    sig = variants["true"]
    nothing = sig.derived.assign(**{c: np.nan for c in sig.derived.columns})
    geo = measurable_geometry(nothing, sig.conditions)
    c = sig.conditions
    expected = c["speed_kmh"].to_numpy() / 3.6 * (1.0 + c["slip_ratio"].to_numpy()) / NOMINAL_ROLLING_RADIUS_M
    np.testing.assert_allclose(geo["spin_rad_s"], expected, rtol=1e-12)
    np.testing.assert_array_equal(geo["liner_radius_m"], NOMINAL_LINER_RADIUS_M)
    # within 2 % of the model's true spin (its rolling radius varies with load by about that much)
    np.testing.assert_allclose(geo["spin_rad_s"], sig.derived["spin_rad_s"], rtol=0.02)
    bare = Signals(sig.values, sig.angle, sig.conditions, sig.forces, nothing, sig.positions, sig.responses)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # NaN spin used to warn, then crash on the noise level
        result = _evaluator(bare, "estimated").evaluate(SETS["acceleration"])
    assert np.isfinite(result.metrics["mre"])


def test_unknown_windows_is_a_one_line_config_error(design_runs):
    for call in (
        lambda: EvaluatorSettings(windows="true"),
        lambda: extract(design_runs, windows="fe"),
        lambda: extract_channel(np.zeros((2, 16)), position="crown", response="A1", angle=np.arange(16.0), derived=pd.DataFrame({"spin_rad_s": [1.0, 1.0], "liner_radius_m": [0.3, 0.3]}), windows="exact"),
        lambda: feature_indices(None, tire_inputs(), signals=design_runs, windows="x"),
    ):
        with pytest.raises(ConfigError) as info:
            call()
        message = str(info.value)
        assert "\n" not in message and "estimated" in message and "windows" in message


# -------------------------------------------------------- synthetic, analytic edges
def _geometry(n: int) -> pd.DataFrame:
    return pd.DataFrame({"spin_rad_s": np.full(n, 60.0), "liner_radius_m": np.full(n, NOMINAL_LINER_RADIUS_M)})


def _plateau(half_mm: np.ndarray, centre_mm: np.ndarray | float = 0.0, width_mm: float = 4.0, depth: float = 0.02) -> np.ndarray:
    """U1-like flat patch: depth inside ``|s − centre| < half``, tanh edges steepest exactly at the edges."""
    s = TAU[None, :] * NOMINAL_LINER_RADIUS_M * 1e3
    c = np.broadcast_to(np.asarray(centre_mm, dtype=float), np.shape(half_mm))[:, None]
    h = np.asarray(half_mm, dtype=float)[:, None]
    return 0.5 * depth * (np.tanh((s - c + h) / width_mm) - np.tanh((s - c - h) / width_mm))


def _run(y: np.ndarray, windows: str = "estimated", response: str = "U1", noise_sd: float | None = 0.0) -> tuple[pd.DataFrame, dict]:
    names, values, counts = extract_channel(
        y, position="crown", response=response, angle=TAU, derived=_geometry(len(y)), noise_sd=noise_sd, warn=False, windows=windows
    )
    return pd.DataFrame(values, columns=[n.split(".", 2)[2] for n in names]), counts


def test_estimated_window_is_the_curves_own_patch_to_half_a_sample():
    half = np.array([45.0, 60.0, 74.0, 90.0, 105.0])
    f, counts = _run(_plateau(half))
    # the steepest points of the tanh edges are the edges: within half a grid step
    np.testing.assert_allclose(f["window_half_len"], half, atol=0.5 * STEP_MM + 1e-9)
    assert "rated_window" not in counts
    # sub-area B is the patch: the plateau (0.02 m) inside, half of it at the edges,
    # where tanh is within ±0.5 sample / 4 mm of its midpoint
    np.testing.assert_allclose(f["B_max"], 0.02, rtol=1e-9)
    lo, hi = (0.01 * (1 + np.tanh(d * 0.5 * STEP_MM / 4.0)) for d in (-1.0, 1.0))
    assert ((f["B_min"] >= lo - 1e-12) & (f["B_min"] <= hi + 1e-12)).all()


def test_rated_windows_cut_sub_areas_at_the_rated_half_length():
    ramp = np.tile(TAU, (3, 1)) * np.array([[1.0], [2.0], [-1.0]])
    f, counts = _run(ramp, windows="rated")
    # an increasing ramp is largest in A at A's exit edge, −a; a decreasing one at A's entry edge
    np.testing.assert_allclose(f["A_max_at"].iloc[:2], -RATED_MM, rtol=1e-12)
    np.testing.assert_allclose(f["C_min_at"].iloc[:2], RATED_MM, rtol=1e-12)
    np.testing.assert_array_equal(f["window_half_len"], RATED_MM)
    assert "rated_window" not in counts and "no_contact_length" not in counts


@pytest.mark.parametrize(
    "label, half_mm, centre_frac",
    [
        ("too long", 1.2 * PLAUSIBLE_HALF_LENGTH[1] * RATED_MM, 0.0),
        ("too short", 0.8 * PLAUSIBLE_HALF_LENGTH[0] * RATED_MM, 0.0),
        ("off centre", RATED_MM, 1.5 * MAX_CENTRE_OFFSET),
    ],
)
def test_implausible_estimate_falls_back_to_rated_and_is_counted(label, half_mm, centre_frac):
    good = _plateau(np.array([60.0]))
    bad = _plateau(np.array([half_mm]), centre_mm=centre_frac * half_mm)
    f, counts = _run(np.vstack([good, bad, good]))
    assert counts["rated_window"] == 1, label
    assert f["window_half_len"].iloc[1] == RATED_MM
    assert f["window_half_len"].iloc[0] == pytest.approx(60.0, abs=0.5 * STEP_MM)
    # the fallen-back row is exactly the rated extraction of that curve
    rated, _ = _run(bad, windows="rated")
    pd.testing.assert_series_equal(f.iloc[1], rated.iloc[0], check_names=False)


def test_flat_or_noise_only_curve_falls_back():
    rng = np.random.default_rng(0)
    y = np.vstack([np.zeros(N_SAMPLES), 1e-5 * rng.standard_normal(N_SAMPLES)])
    f, counts = _run(y, noise_sd=1e-5)
    assert counts["rated_window"] == 2
    np.testing.assert_array_equal(f["window_half_len"], RATED_MM)


@settings(max_examples=25, deadline=None)
@given(
    halves=st.lists(st.floats(20.0, 130.0), min_size=2, max_size=6),
    row=st.integers(0, 5),
    seed=st.integers(0, 2**16),
)
def test_estimated_features_of_a_row_do_not_depend_on_the_other_rows(halves, row, seed):
    """Each curve finds its own length: results (found or fallen back) are the single-curve ones."""
    row = row % len(halves)
    rng = np.random.default_rng(seed)
    y = _plateau(np.array(halves)) + 2e-5 * rng.standard_normal((len(halves), N_SAMPLES))
    together, _ = _run(y, noise_sd=2e-5)
    alone, _ = _run(y[row : row + 1], noise_sd=2e-5)
    pd.testing.assert_series_equal(together.iloc[row], alone.iloc[0], check_names=False)


def test_a_liner_point_a2_with_strong_edge_peaks_gives_its_patch():
    """The coming liner-point A2 (±1–2 km/s² at entry and exit): the peak cue finds them."""
    half = np.array([55.0, 74.0, 95.0])
    s = TAU[None, :] * NOMINAL_LINER_RADIUS_M * 1e3
    h = half[:, None]
    y = 1500.0 * (np.exp(-0.5 * ((s + h) / 5.0) ** 2) - np.exp(-0.5 * ((s - h) / 5.0) ** 2))
    y += 60.0 * np.exp(-0.5 * (s / (0.4 * h)) ** 2)  # a weak feature in the patch must not matter
    f, counts = _run(y, response="A2", noise_sd=5.0)
    np.testing.assert_allclose(f["window_half_len"], half, atol=0.5 * STEP_MM)
    assert "rated_window" not in counts


def test_rated_condition_constants():
    assert 2e3 * RATED_CONTACT_HALF_LENGTH_M == pytest.approx(148.0)  # the paper's Table 1
    assert RATED_CONDITIONS["load_N"] == 4821.0
    assert NOMINAL_ROLLING_RADIUS_M == pytest.approx(0.3165 - 4821.0 / 191.34e3 / 3.0, rel=1e-12)
