"""Tests of the tire line and its disturbances (placement.tire.line) against the magnitudes of docs/physics.md.

Each test states the magnitude it checks and its tolerance; each can fail (a line at
the wrong order, a PSD of the wrong slope, no averaging, a leak of the wrong size ...).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math

import numpy as np
import pandas as pd
import pytest

from placement import robustness
from placement.data import Signals, load_dataset
from placement.errors import ConfigError
from placement.seeds import STREAMS, study_seeds
from placement.tire import Disturbances, PER_CONDITION_KEYS, TireLine, TireModel, line_draws, simulate_line
from placement.tire import line as line_module
from placement.tire import variants
from placement.tire.line import LINE_SPREAD, pitch_train, revolution_factor, road_profile, rotation_matrices

MODEL = TireModel()
NOMINAL = TireLine.nominal()
OFF = Disturbances.off()


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def conditions(n: int, seed: int = 1) -> dict[str, np.ndarray]:
    r = np.random.default_rng(seed)
    return {
        "slip_ratio": r.uniform(-0.1, 0.1, n),
        "slip_angle_deg": r.uniform(-6.0, 6.0, n),
        "load_N": r.uniform(3000.0, 7000.0, n),
        "pressure_MPa": r.uniform(0.2, 0.28, n),
        "speed_kmh": r.uniform(30.0, 110.0, n),
    }


def only(**on: object) -> Disturbances:
    return Disturbances.off(**on)


# ------------------------------------------------------------------ the move
def test_variants_live_in_tire_and_robustness_reexports_them():
    for name in ("Tolerance", "DEFAULT_SPREAD", "CONDITION_KEYS", "draw_variants", "variant_model", "variant_signals"):
        assert getattr(robustness, name) is getattr(variants, name)
    # tire is a bottom floor: none of its modules imports robustness
    for module in (variants, line_module):
        tree = ast.parse(inspect.getsource(module))
        imported = [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        assert not any("robustness" in m for m in imported), imported


def test_line_spread_is_default_spread_without_wear_and_inflation():
    assert set(LINE_SPREAD) == set(variants.DEFAULT_SPREAD) - {"outer_radius_m", "pressure_MPa"}
    assert all(LINE_SPREAD[k] == variants.DEFAULT_SPREAD[k] for k in LINE_SPREAD)


# ------------------------------------------------------------ nominal = model
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_zero_line_all_off_is_the_nominal_model_bit_for_bit(dtype):
    c = conditions(11)
    ref = MODEL.simulate(c, n_samples=256, dtype=dtype)
    got = simulate_line(c, NOMINAL, OFF, rng=rng(), n_samples=256, dtype=dtype)
    assert got.values.dtype == ref.values.dtype
    assert np.array_equal(got.values, ref.values)
    assert got.forces.equals(ref.forces) and got.derived.equals(ref.derived) and got.conditions.equals(ref.conditions)


def test_simulate_tires_equals_one_model_per_condition():
    c = conditions(5, seed=4)
    r = rng(9)
    dev = {k: r.uniform(-0.05, 0.05, 5) for k in PER_CONDITION_KEYS}
    dev["outer_radius_m"] = r.uniform(-0.02, 0.0, 5)
    batch = TireModel(chunk_size=2).simulate_tires(c, dev, n_samples=128, dtype=np.float64)
    for i in range(5):
        tire = dataclasses.replace(MODEL, **{k: getattr(MODEL, k) * (1 + dev[k][i]) for k in dev})
        one = tire.simulate({k: v[i : i + 1] for k, v in c.items()}, n_samples=128, dtype=np.float64)
        scale = np.abs(one.values[0]).max(axis=-1, keepdims=True) + 1e-30
        assert np.max(np.abs(batch.values[i] - one.values[0]) / scale) < 1e-7
        np.testing.assert_allclose(batch.forces.iloc[i], one.forces.iloc[0], rtol=1e-12)
        np.testing.assert_allclose(batch.derived.iloc[i], one.derived.iloc[0], rtol=1e-12)


def test_simulate_tires_rejects_a_key_it_cannot_vary():
    with pytest.raises(ConfigError, match="mf_pkx1"):
        MODEL.simulate_tires({"load_N": [4000.0]}, {"mf_pkx1": np.zeros(1)})


# ------------------------------------------------------------ draws and labels
def test_each_condition_gets_its_own_tire_and_seeds_reproduce():
    c = conditions(20)
    a = simulate_line(c, rng=rng(3), n_samples=128)
    b = simulate_line(c, rng=rng(3), n_samples=128)
    other = simulate_line(c, rng=rng(4), n_samples=128)
    assert len(set(a.tires)) == 20
    da = line_draws(a)
    for k in ("d_radial_stiffness_N_per_m", "wear", "temperature_C"):
        assert da[k].nunique() == 20
    assert np.array_equal(a.values, b.values) and list(a.tires) == list(b.tires)
    pd.testing.assert_frame_equal(da, line_draws(b))
    assert not np.allclose(a.values, other.values)
    assert set(a.tires).isdisjoint(other.tires)


def test_draw_is_reproducible_and_stays_in_its_ranges():
    line = TireLine()
    d = line.draw(500, rng(2))
    pd.testing.assert_frame_equal(d, line.draw(500, rng(2)))
    assert d["wear"].between(0, 1).all() and d["temperature_C"].between(10, 60).all()
    assert d["leak"].between(-0.05, 0).all() and d["tpms_error_kPa"].abs().max() <= 7.0
    assert d["tread_depth_mm"].between(1.6, 8.0).all()


def test_switching_a_disturbance_off_leaves_the_tire_draws_alone():
    c = conditions(6)
    a = line_draws(simulate_line(c, rng=rng(5), n_samples=64))
    b = line_draws(simulate_line(c, disturbances=only(road=True), rng=rng(5), n_samples=64))
    cols = [k for k in a.columns if k not in ("road_gd_n0_m3", "pitch_phase_rad")]
    pd.testing.assert_frame_equal(a[cols], b[cols])


def test_seed_streams_added_last_leave_the_others():
    assert STREAMS[-2:] == ("tire_line", "stress_line")
    children = np.random.SeedSequence(123).spawn(6)
    old = {name: int(ch.generate_state(1)[0]) for name, ch in zip(STREAMS[:6], children)}
    seeds = study_seeds(123)
    assert {k: seeds[k] for k in old} == old
    assert seeds["tire_line"] not in old.values()
    assert seeds["stress_line"] not in {**old, "tire_line": seeds["tire_line"]}.values()


def test_tire_labels_survive_save_load_and_subset(tmp_path):
    s = simulate_line(conditions(4), rng=rng(6), n_samples=64)
    path = s.save(tmp_path / "line.npz")
    back = load_dataset(path)
    assert list(back.tires) == list(s.tires)
    pd.testing.assert_frame_equal(line_draws(back), line_draws(s))
    sub = back.subset([2, 0])
    assert list(sub.tires) == [s.tires[2], s.tires[0]]
    assert line_draws(sub)["tire"].tolist() == [s.tires[2], s.tires[0]]
    np.testing.assert_array_equal(line_draws(sub)["wear"], line_draws(s)["wear"].to_numpy()[[2, 0]])


def test_a_dataset_without_tires_still_loads(tmp_path):
    s = MODEL.simulate({"load_N": [4000.0, 5000.0]}, n_samples=32)
    assert s.tires is None
    back = load_dataset(s.save(tmp_path / "plain.npz"))
    assert back.tires is None
    with np.load(tmp_path / "plain.npz") as archive:
        assert "tires" not in archive.files


def test_signals_reject_a_wrong_number_of_tire_labels():
    s = MODEL.simulate({"load_N": [4000.0, 5000.0]}, n_samples=32)
    with pytest.raises(Exception, match="tires"):
        dataclasses.replace(s, tires=np.array(["a"]))


def test_caller_conditions_untouched_and_pressure_told_is_the_tpms_reading():
    c = pd.DataFrame(conditions(30))
    before = c.copy()
    line = TireLine(spread={}, wear=(0, 0), temperature_C=(60.0, 60.0), leak=(-0.04, -0.04), tpms_error_kPa=7.0)
    s = simulate_line(c, line, OFF, rng=rng(7), n_samples=64)
    pd.testing.assert_frame_equal(c, before)
    d = line_draws(s)
    # gas law from a 25 °C cold set (+11.7 % at 60 °C) times the leak (−4 %)
    factor = 0.96 * (60 + 273.15) / (25 + 273.15)
    np.testing.assert_allclose(d["pressure_true_MPa"], c["pressure_MPa"] * factor, rtol=1e-12)
    told = s.conditions["pressure_MPa"].to_numpy()
    np.testing.assert_allclose(told, d["pressure_told_MPa"], rtol=1e-12)
    assert np.all(np.abs(told - d["pressure_true_MPa"]) <= 7e-3 + 1e-12)
    assert np.std(told - d["pressure_true_MPa"]) > 1e-3  # the TPMS error is drawn, not zero
    # the truth is the tire at its true pressure: contact length of the true pressure
    true_cond = {**{k: c[k].to_numpy() for k in c.columns}, "pressure_MPa": d["pressure_true_MPa"].to_numpy()}
    truth = MODEL.simulate_tires(true_cond, {k: d[f"d_{k}"].to_numpy() for k in PER_CONDITION_KEYS}, n_samples=64)
    assert np.array_equal(s.values, truth.values)
    np.testing.assert_allclose(s.derived["contact_half_length_m"], truth.derived["contact_half_length_m"], rtol=1e-12)
    np.testing.assert_allclose(s.derived["liner_radius_m"], MODEL.liner_radius_m)  # what the car knows


# ------------------------------------------------------------- wear, temperature
def test_wear_lowers_the_outer_radius_and_shortens_the_patch():
    new = TireLine(spread={}, wear=(0.0, 0.0), temperature_C=(25.0, 25.0), leak=(0.0, 0.0), tpms_error_kPa=0.0)
    worn = dataclasses.replace(new, wear=(1.0, 1.0))
    c = {"load_N": [4821.0], "pressure_MPa": [0.24]}
    dn, dw = new.draw(1, rng()), worn.draw(1, rng())
    drop = MODEL.outer_radius_m * (dn["d_outer_radius_m"][0] - dw["d_outer_radius_m"][0])
    assert drop == pytest.approx(6.4e-3, abs=1e-9)  # 8 → 1.6 mm of tread
    assert dw["d_radial_stiffness_N_per_m"][0] == pytest.approx(0.07)
    assert dw["d_slip_stiffness_N"][0] == pytest.approx(1 / 0.84 - 1)  # +19 %
    sn = simulate_line(c, new, OFF, rng=rng(), n_samples=64)
    sw = simulate_line(c, worn, OFF, rng=rng(), n_samples=64)
    ratio = sw.derived["contact_half_length_m"][0] / sn.derived["contact_half_length_m"][0]
    assert ratio == pytest.approx(math.sqrt((1 - 6.4e-3 / MODEL.outer_radius_m) / 1.07), rel=1e-9)  # −4.3 %
    assert 0.95 < ratio < 0.965
    assert sw.derived["deflection_m"][0] == pytest.approx(sn.derived["deflection_m"][0] / 1.07, rel=1e-12)
    assert sw.derived["rolling_radius_m"][0] < sn.derived["rolling_radius_m"][0] - 5e-3


def test_temperature_softens():
    cold = TireLine(spread={}, wear=(0.0, 0.0), temperature_C=(25.0, 25.0), leak=(0.0, 0.0), tpms_error_kPa=0.0, pressure_follows_temperature=False)
    hot = dataclasses.replace(cold, temperature_C=(60.0, 60.0))
    d = hot.draw(1, rng())
    assert d["d_slip_stiffness_N"][0] == pytest.approx(-0.01 * 0.5 * 35)  # −0.5 %/K
    assert d["d_radial_stiffness_N_per_m"][0] == pytest.approx(-0.01 * 0.15 * 35)
    c = {"slip_ratio": [0.02], "slip_angle_deg": [1.0], "load_N": [4821.0]}
    sc = simulate_line(c, cold, OFF, rng=rng(), n_samples=64)
    sh = simulate_line(c, hot, OFF, rng=rng(), n_samples=64)
    assert abs(sh.forces["Fx"][0]) < abs(sc.forces["Fx"][0]) and abs(sh.forces["Fy"][0]) < abs(sc.forces["Fy"][0])
    assert sh.derived["deflection_m"][0] > sc.derived["deflection_m"][0] * 1.05  # 1/(1 − 5.25 %)
    assert sh.derived["contact_half_length_m"][0] > sc.derived["contact_half_length_m"][0]


# ------------------------------------------------------------------- pitch
def _pitch_disturbance(**kw: object) -> tuple[np.ndarray, Signals]:
    c = {"speed_kmh": [70.0], "load_N": [4821.0]}
    on = simulate_line(c, NOMINAL, only(pitch=True, **kw), rng=rng(5), dtype=np.float64)
    off = simulate_line(c, NOMINAL, OFF, rng=rng(5), dtype=np.float64)
    return on.sel("crown", "A1")[0] - off.sel("crown", "A1")[0], on


@pytest.mark.parametrize("count", [64, 60])
def test_pitch_line_sits_at_pitch_count_times_wheel_frequency(count):
    d, s = _pitch_disturbance(pitch_count=count, pitch_lengths=(1.0,))
    spectrum = np.abs(np.fft.rfft(d)) ** 2
    wheel_hz = s.derived["spin_rad_s"][0] / (2 * np.pi)
    peak_hz = (1 + np.argmax(spectrum[1:])) * wheel_hz  # order k of the revolution is k × wheel frequency
    assert peak_hz == pytest.approx(count * wheel_hz, abs=0.5 * wheel_hz)


def test_pitch_sequence_keeps_its_energy_around_the_pitch_order():
    d, _ = _pitch_disturbance()
    p = 64
    spectrum = np.abs(np.fft.rfft(d)) ** 2
    orders = np.arange(len(spectrum))
    band = (orders >= p // 2) & (orders <= 3 * p // 2)
    centroid = (spectrum[band] * orders[band]).sum() / spectrum[band].sum()
    near = np.abs(orders - p) <= p // 8 + 2  # the line and its ± 8-order sidebands
    assert abs(centroid - p) < 0.08 * p
    assert spectrum[near].sum() > 0.8 * spectrum[band].sum()


def test_pitch_bursts_are_tens_of_m_s2_near_the_edges():
    d, s = _pitch_disturbance()
    theta = np.arctan(s.derived["contact_half_length_m"][0] / (MODEL.outer_radius_m - s.derived["deflection_m"][0]))
    peak = np.argmax(np.abs(d))
    assert 10.0 <= np.abs(d).max() <= 100.0  # PHYSICS.md: bursts of 10–100 m/s² on A1
    assert abs(abs(s.angle[peak]) - theta) < 3 * 2 * np.pi / 64  # within three pitches of an edge
    far = np.abs(s.angle) > theta + 0.5
    assert np.abs(d[far]).max() < 0.35 * np.abs(d).max()  # away from the edges only the transmitted part
    assert np.allclose(s.sel("crown", "U1")[0], MODEL.simulate({"speed_kmh": [70.0]}, dtype=np.float64).sel("crown", "U1")[0])


def test_pitch_train_scales_with_speed_squared():
    c = {"speed_kmh": [35.0, 70.0], "load_N": [4821.0, 4821.0]}
    on = simulate_line(c, NOMINAL, only(pitch=True), rng=rng(5), dtype=np.float64)
    off = simulate_line(c, NOMINAL, OFF, rng=rng(5), dtype=np.float64)
    amp = np.abs(on.sel("crown", "A1") - off.sel("crown", "A1")).max(axis=1)
    assert amp[1] / amp[0] == pytest.approx(4.0, rel=0.25)  # phases differ per tire: the peak sample moves


# -------------------------------------------------------------------- road
def _psd(heights: np.ndarray, path_m: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided displacement PSD (m³) of periodic profiles on the path, averaged over rows."""
    n_grid = heights.shape[1]
    x = np.fft.rfft(heights, axis=1)
    psd = 2.0 * np.mean(np.abs(x) ** 2, axis=0) / n_grid**2 * path_m
    return np.arange(len(psd)) / path_m, psd


def test_road_profile_psd_has_slope_minus_two_and_level_gd_n0():
    n, path, gd0 = 600, 2 * np.pi * 0.308, 32e-6  # the class A/B boundary
    h = road_profile(rng(11), np.full(n, gd0), np.full(n, path), 512)
    freq, psd = _psd(h, path)
    band = (freq >= 1.0) & (freq <= 50.0)  # 1–50 cycles/m
    slope, intercept = np.polyfit(np.log10(freq[band]), np.log10(psd[band]), 1)
    assert slope == pytest.approx(-2.0, abs=0.05)
    level = 10 ** (intercept + slope * np.log10(0.1))  # extrapolated to n0 = 0.1 cycles/m
    assert level == pytest.approx(gd0, rel=0.10)


def test_road_mean_of_revolutions_drawn_directly_matches_an_explicit_average():
    n, path, gd0 = 800, 2.0, 16e-6
    one = road_profile(rng(1), np.full(n, gd0), np.full(n, path), 128)
    direct = road_profile(rng(2), np.full(n, gd0), np.full(n, path), 128, n_revolutions=8)
    explicit = road_profile(rng(3), np.full(n, gd0), np.full(n, path), 128, n_revolutions=8, explicit=True)
    v1, vd, ve = (np.var(a) for a in (one, direct, explicit))
    assert vd / v1 == pytest.approx(1 / 8, rel=0.15)
    assert ve / vd == pytest.approx(1.0, rel=0.15)


def test_road_enters_u1_a1_and_strains_inside_the_patch_only():
    c = {"speed_kmh": [70.0], "load_N": [4821.0]}
    on = simulate_line(c, NOMINAL, only(road=True, n_revolutions=1), rng=rng(8), dtype=np.float64)
    off = simulate_line(c, NOMINAL, OFF, rng=rng(8), dtype=np.float64)
    a = on.derived["contact_half_length_m"][0] / MODEL.liner_radius_m
    inside, outside = np.abs(on.angle) < 0.8 * a, np.abs(on.angle) > a + 0.1 / MODEL.liner_radius_m + 0.05
    for resp in ("U1", "A1", "LE2"):
        d = on.sel("crown", resp)[0] - off.sel("crown", resp)[0]
        # outside the patch only the spectral derivative's ringing of the tapered field remains
        assert np.abs(d[inside]).max() > 0 and np.abs(d[outside]).max() <= 1e-3 * np.abs(d).max()
    du = np.abs(on.sel("crown", "U1")[0] - off.sel("crown", "U1")[0]).max()
    assert 1e-5 < du < 3e-3  # tenths of a mm (≈ 0.3 mm rms) under a 148 mm patch on a class A–B road
    np.testing.assert_allclose(
        on.sel("crown", "LE1")[0] - off.sel("crown", "LE1")[0], -(on.sel("crown", "LE2")[0] - off.sel("crown", "LE2")[0]), atol=1e-15
    )


# ------------------------------------------------------- revolution scatter
def test_revolution_averaging_reduces_the_scatter_variance_by_one_over_n():
    n = 400
    c = {"load_N": np.full(n, 4821.0), "speed_kmh": np.full(n, 70.0)}
    nominal = MODEL.simulate(c, dtype=np.float64).sel("crown", "U1").max(axis=1)
    var = {}
    for revs in (1, 8):
        s = simulate_line(c, NOMINAL, only(scatter=True, n_revolutions=revs), rng=rng(12), dtype=np.float64)
        ratio = s.sel("crown", "U1").max(axis=1) / nominal - 1.0
        var[revs] = np.var(ratio)
    assert np.sqrt(var[1]) == pytest.approx(0.02, rel=0.15)  # 2 % of the peak per revolution
    assert var[8] / var[1] == pytest.approx(1 / 8, rel=0.3)


def test_revolution_factor_is_the_explicit_mean_of_the_passages():
    r = rng(13)
    x = r.standard_normal((3, 64))
    eps, shift = r.normal(0, 0.02, (3, 5)), r.normal(0, 0.01, (3, 5))
    k = np.arange(33)
    explicit = np.mean(
        [np.fft.irfft(np.fft.rfft(x) * (1 + eps[:, i, None]) * np.exp(-1j * k * shift[:, i, None]), n=64) for i in range(5)], axis=0
    )
    fast = np.fft.irfft(np.fft.rfft(x) * revolution_factor(eps, shift, 64), n=64)
    np.testing.assert_allclose(fast, explicit, atol=1e-12)


# ------------------------------------------------------------ the sensor
def test_a_rotation_of_theta_leaks_sin_theta_of_the_other_axis():
    theta = np.radians(2.0)
    for axis, (i, j) in enumerate([(1, 2), (0, 2), (0, 1)]):
        angles = np.zeros(3)
        angles[axis] = theta
        rot = rotation_matrices(angles)
        e = np.zeros(3)
        e[i] = 1.0
        assert abs((rot @ e)[j]) == pytest.approx(math.sin(theta), rel=1e-12)
        assert (rot @ e)[i] == pytest.approx(math.cos(theta), rel=1e-12)
        np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-15)


def test_mounting_rotates_within_two_degrees_and_shifts_within_two_mm():
    c = {"load_N": [4821.0] * 40, "slip_angle_deg": [3.0] * 40}
    ref = MODEL.simulate(c, dtype=np.float64)
    rot = simulate_line(c, NOMINAL, only(mounting=True, mounting_position_m=0.0), rng=rng(14), dtype=np.float64)
    a_ref, a = ref.sel(["crown"], ["A1", "A2", "A3"])[:, 0], rot.sel(["crown"], ["A1", "A2", "A3"])[:, 0]
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), np.linalg.norm(a_ref, axis=1), rtol=1e-9)  # a rotation
    # A1 ≈ 1200 m/s² at the top of the revolution: the leak into A2 and A3 is at most sin 2° √2 of it
    top = np.argmin(np.abs(np.abs(ref.angle) - np.pi))
    leak = np.abs(a[:, 1:, top] - a_ref[:, 1:, top]) / a_ref[:, 0:1, top]
    assert leak.max() <= math.sin(math.radians(2.0)) * math.sqrt(2) + 1e-3
    assert leak.max() > 0.3 * math.sin(math.radians(2.0))  # 40 draws reach a good part of the bound
    shifted = simulate_line(c, NOMINAL, only(mounting=True, mounting_angle_deg=0.0), rng=rng(14), dtype=np.float64)
    # a shift of ±2 mm moves the crown U1 minimum (contact centre) by at most 2 mm (± one sample of 3.7 mm)
    u1, u1_ref = shifted.sel("crown", "U1"), ref.sel("crown", "U1")
    fine = lambda y: np.fft.irfft(np.fft.rfft(y, axis=1), n=8 * y.shape[1], axis=1) * 8  # noqa: E731
    step = 2 * np.pi * MODEL.liner_radius_m / (8 * u1.shape[1])
    moved = (np.argmax(np.abs(fine(u1)), axis=1) - np.argmax(np.abs(fine(u1_ref)), axis=1)) * step
    assert np.abs(moved).max() <= 2e-3 + step and np.abs(moved).max() > 0.5e-3


def test_gain_offset_and_thermal_drift_stay_within_their_bounds():
    c = {"load_N": [4821.0] * 30, "slip_ratio": [0.03] * 30, "slip_angle_deg": [2.0] * 30}
    ref = MODEL.simulate(c, dtype=np.float64).values
    gained = simulate_line(c, NOMINAL, only(gain=True), rng=rng(15), dtype=np.float64).values
    strong = np.abs(ref).max(axis=-1) > 0
    ratio = np.where(strong[..., None], gained / np.where(ref == 0, 1, ref), 1.0)
    per_channel = np.median(ratio, axis=-1)
    tol = np.array([0.02] * 3 + [0.01] * 3 + [0.02] * 3)
    assert np.all(np.abs(per_channel - 1) <= tol + 1e-9)
    assert np.all(np.abs(per_channel - 1).max(axis=(0, 1)) > 0.5 * tol)  # drawn, not zero
    off = simulate_line(c, NOMINAL, only(offset=True), rng=rng(15), dtype=np.float64).values - ref
    assert np.allclose(off, off[..., :1], atol=1e-9 * np.abs(ref).max())  # constant over the revolution
    bound = np.array([5.0] * 3 + [20e-6] * 3 + [0.05e-3] * 3)
    assert np.all(np.abs(off[..., 0]) <= bound + 1e-12) and np.all(np.abs(off[..., 0]).max(axis=(0, 1)) > 0.5 * bound)
    hot = TireLine(spread={}, wear=(0, 0), temperature_C=(45.0, 45.0), leak=(0, 0), tpms_error_kPa=0.0, pressure_follows_temperature=False)
    ref_hot = simulate_line(c, hot, OFF, rng=rng(15), dtype=np.float64).values
    drift = simulate_line(c, hot, only(thermal=True), rng=rng(15), dtype=np.float64).values - ref_hot
    np.testing.assert_allclose(drift[:, :, 3:6], 20 * 5e-6, rtol=1e-6)  # 5 µε/K × 20 K
    np.testing.assert_allclose(drift[:, :, 6:9], 20 * 1e-6, rtol=1e-6)  # 1 µm/K × 20 K
    assert np.all(drift[:, :, 0:3] == 0)


def test_all_disturbances_change_every_channel_by_a_bounded_amount():
    c = conditions(8)
    ref = simulate_line(c, rng=rng(16), disturbances=OFF, n_samples=256, dtype=np.float64)
    s = simulate_line(c, rng=rng(16), n_samples=256, dtype=np.float64)
    assert np.isfinite(s.values).all()
    assert np.array_equal(s.forces.to_numpy(), ref.forces.to_numpy())  # the truth is the tire's, not the sensor's
    peak = np.abs(ref.values).max(axis=-1)
    change = np.abs(s.values - ref.values).max(axis=-1)
    assert np.all(change > 0)
    crown = ref.positions.index("crown")
    assert np.median(change[:, crown, 0] / peak[:, crown, 0]) < 0.3  # disturbances, not a different signal


def test_pitch_train_wraps_around_the_revolution():
    # The same events half a revolution apart give the same train rolled by N/2 (no event lost at ±π).
    angle = -np.pi + 2 * np.pi * np.arange(256) / 256
    kw = dict(boundaries=np.array([0.0]), pitch_length_m=0.03, liner_radius_m=0.3, transmission=1.0, width_rad=0.02)
    theta = np.array([0.1])
    wrap = pitch_train(angle, theta, np.array([-np.pi + 0.105]), np.array([1.0]), **kw)  # entry at −π + 0.005
    mid = pitch_train(angle, theta, np.array([0.105]), np.array([1.0]), **kw)  # entry at 0.005
    np.testing.assert_allclose(wrap[0], np.roll(mid[0], 128), atol=1e-6)
    assert np.abs(mid).max() > 0.8 and abs(mid.sum()) < 1e-3  # unit-peak, zero-mean bursts


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    "make, key",
    [
        (lambda: TireLine(spread={"pressure_MPa": variants.Tolerance("uniform", -0.05, 0.0)}), "leak"),
        (lambda: TireLine(spread={"mf_pkx1": variants.Tolerance("uniform", -0.05, 0.0)}), "spread.mf_pkx1"),
        (lambda: TireLine(wear=(0.5, 1.5)), "wear"),
        (lambda: TireLine(temperature_C=(60.0, 10.0)), "temperature_C"),
        (lambda: Disturbances(pitch_count=0), "pitch_count"),
        (lambda: Disturbances(road_gd_n0_m3=(64e-6, 16e-6)), "road_gd_n0_m3"),
        (lambda: Disturbances(pitch_sequence="012"), "pitch_sequence"),
        (lambda: Disturbances(gain_tolerance=(0.02, 0.01)), "gain_tolerance"),
        (lambda: Disturbances(road="yes"), "road"),
        (lambda: simulate_line({"load_N": [4000.0]}, rng=0), "rng"),
    ],
)
def test_bad_parameters_raise_one_line_config_errors_naming_the_key(make, key):
    with pytest.raises(ConfigError, match=key) as info:
        make()
    assert "\n" not in str(info.value)
