"""Tests of the embedded tire model against PHYSICS.md's calibration table and symmetries.

Reference values: the paper's Table 1 (contact patch) and Table 2 (stiffness),
PHYSICS.md's tolerances; kinematic identities (Ω²R baseline, straight motion on
the flat patch); the brush model's analytic properties; mirror symmetry.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placement.data import Signals
from placement.errors import ConfigError, DataError
from placement.names import CONDITION_COLUMNS, DERIVED_COLUMNS, FORCES, POSITIONS, RATED_CONDITIONS, RESPONSES
from placement.tire import TireModel

MODEL = TireModel()
RATED = RATED_CONDITIONS
LATERAL = {"A3", "U3"}  # responses that change sign under the mirror y → −y
MIRROR = {p: p.replace("_l", "_X").replace("_r", "_l").replace("_X", "_r") for p in POSITIONS}


def simulate(n_samples: int = 512, **columns: object) -> Signals:
    return MODEL.simulate(columns, n_samples=n_samples, dtype=np.float64)


def spin(speed_kmh: float = RATED["speed_kmh"], slip_ratio: float = 0.0) -> float:
    d = MODEL.contact({"speed_kmh": speed_kmh, "slip_ratio": slip_ratio})
    return float(d["spin_rad_s"].iloc[0])


# ----------------------------------------------------------------- interface
def test_simulate_returns_full_signals_interface():
    s = MODEL.simulate({"slip_ratio": [0.0, 0.05, -0.05], "slip_angle_deg": [0.0, 2.0, -3.0]})
    assert isinstance(s, Signals)
    assert s.values.shape == (3, len(POSITIONS), len(RESPONSES), 512)
    assert s.values.dtype == np.float32
    assert s.positions == POSITIONS and s.responses == RESPONSES
    assert list(s.forces.columns) == list(FORCES) and list(s.derived.columns) == list(DERIVED_COLUMNS)
    assert list(s.conditions.columns) == list(CONDITION_COLUMNS)
    assert np.isfinite(s.values).all()
    np.testing.assert_allclose(s.angle, -np.pi + 2 * np.pi * np.arange(512) / 512)
    assert s.meta["model"] == "TireModel"
    assert json.loads(json.dumps(s.meta))["parameters"]["contact_length_m"] == pytest.approx(0.148)
    np.testing.assert_allclose(s.derived["liner_radius_m"], 0.3035)
    # Every channel carries signal: no all-zero channel at a cornering, driving condition.
    spread = np.ptp(s.values[1], axis=-1)
    assert (spread > 0).all(), [(p, r) for p, r in s.channels if np.ptp(s.sel(p, r)[1]) == 0]


def test_mapping_with_scalars_and_frame_with_missing_columns():
    a = MODEL.simulate({"load_N": 5000.0}, n_samples=64)
    assert len(a) == 1 and a.conditions.loc[0, "pressure_MPa"] == RATED["pressure_MPa"]
    frame = pd.DataFrame({"slip_ratio": [0.0, 0.02], "speed_kmh": [40.0, 90.0]})
    b = MODEL.simulate(frame, n_samples=64)
    assert b.conditions["load_N"].tolist() == [RATED["load_N"]] * 2
    assert b.conditions["speed_kmh"].tolist() == [40.0, 90.0]
    assert list(frame.columns) == ["slip_ratio", "speed_kmh"]  # caller's frame untouched


def test_batch_equals_single_rows_across_chunks():
    conditions = {"slip_ratio": np.linspace(-0.1, 0.15, 7), "slip_angle_deg": np.linspace(6, -6, 7), "load_N": np.linspace(3000, 7000, 7)}
    small_chunks = TireModel(chunk_size=3)
    batch = small_chunks.simulate(conditions, n_samples=128, dtype=np.float64)
    for i in (0, 3, 6):
        one = MODEL.simulate({k: v[i] for k, v in conditions.items()}, n_samples=128, dtype=np.float64)
        np.testing.assert_allclose(batch.values[i], one.values[0], rtol=1e-9, atol=1e-12)


def test_coarse_grid_samples_the_fine_solution():
    # n_samples below 512 computes on a 512-point grid and samples it.
    coarse = simulate(n_samples=128, slip_ratio=0.04, slip_angle_deg=3.0)
    fine = simulate(n_samples=512, slip_ratio=0.04, slip_angle_deg=3.0)
    np.testing.assert_allclose(coarse.values, fine.values[..., ::4], rtol=1e-9, atol=1e-12)


def test_forces_and_contact_match_simulate():
    cond = {"slip_ratio": [0.03, -0.2], "slip_angle_deg": [1.0, 7.0], "load_N": [3000.0, 6500.0], "friction": [0.8, 1.1]}
    s = MODEL.simulate(cond, n_samples=32)
    pd.testing.assert_frame_equal(MODEL.forces(cond), s.forces)
    pd.testing.assert_frame_equal(MODEL.contact(cond)[list(DERIVED_COLUMNS)], s.derived)


# ----------------------------------------------------------- bad conditions
@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("load_N", -10.0, "conditions.load_N: row 3 is -10, must be in (0, 15000]"),
        ("load_N", np.nan, "conditions.load_N: row 3 is nan"),
        ("speed_kmh", np.inf, "conditions.speed_kmh: row 3 is inf"),
        ("friction", 0.0, "conditions.friction: row 3 is 0, must be in (0, 2]"),
        ("friction", -0.5, "conditions.friction: row 3 is -0.5"),
        ("slip_ratio", -1.0, "conditions.slip_ratio: row 3 is -1"),
        ("pressure_MPa", 2.4, "conditions.pressure_MPa: row 3 is 2.4"),
    ],
)
def test_bad_condition_names_column_and_row(column, value, message):
    values = np.full(5, RATED[column])
    values[3] = value
    with pytest.raises(DataError) as info:
        MODEL.simulate({column: values}, n_samples=32)
    assert str(info.value).startswith(message)
    with pytest.raises(DataError):
        MODEL.forces({column: values})


def test_unknown_column_and_ragged_columns_raise():
    with pytest.raises(DataError, match=r"unknown column 'load'.*load_N"):
        MODEL.simulate({"load": [4000.0]})
    with pytest.raises(DataError, match="slip_angle_deg: 3 rows, other columns have 2|slip_ratio: 2 rows"):
        MODEL.simulate({"slip_ratio": [0.0, 0.1], "slip_angle_deg": [0.0, 1.0, 2.0]})
    with pytest.raises(DataError, match="conditions.load_N: row 1 is 'heavy', not a number"):
        MODEL.simulate(pd.DataFrame({"load_N": ["4000", "heavy"]}))


def test_bad_call_options_raise_config_error():
    with pytest.raises(ConfigError, match="n_samples"):
        MODEL.simulate({}, n_samples=8)
    with pytest.raises(ConfigError, match="dtype"):
        MODEL.simulate({}, dtype=np.int32)
    with pytest.raises(ConfigError, match="TireModel.contact_length_m"):
        TireModel(contact_length_m=-0.1)
    # the belt's neutral line, 4 mm outside the crown liner, must fit in the tire
    with pytest.raises(ConfigError, match="TireModel.liner_radius_m: the belt's neutral line"):
        TireModel(liner_radius_m=0.314)


# ------------------------------------------------------- calibration targets
def test_contact_length_at_rated_load_and_pressure():
    d = MODEL.contact(RATED)
    assert 2e3 * d["contact_half_length_m"].iloc[0] == pytest.approx(148.0, rel=0.02)


def test_contact_length_grows_with_load_and_falls_with_pressure():
    d = MODEL.contact({"load_N": [3000.0, 4821.0, 7000.0, 4821.0], "pressure_MPa": [0.24, 0.24, 0.24, 0.30]})
    a = d["contact_half_length_m"].to_numpy()
    assert a[0] < a[1] < a[2] and a[3] < a[1]


def test_contact_width_at_rated():
    d = MODEL.contact(RATED)
    assert 2e3 * d["contact_half_width_m"].iloc[0] == pytest.approx(163.8, rel=0.02)


def test_mean_contact_pressure_is_near_inflation_pressure():
    # PHYSICS.md's sanity check; an elliptic footprint of 2a × 2b has area πab.
    d = MODEL.contact(RATED)
    area = np.pi * d["contact_half_length_m"].iloc[0] * d["contact_half_width_m"].iloc[0]
    assert RATED["load_N"] / area / 1e6 == pytest.approx(RATED["pressure_MPa"], rel=0.25)


def test_radial_stiffness_from_the_crown_deflection_signal():
    # Fz/δ near the rated load, with δ read from the signals: U1 of the crown at
    # the contact centre is the liner's inward deflection.
    s = simulate(load_N=[0.95 * RATED["load_N"], 1.05 * RATED["load_N"]])
    centre = s.n_samples // 2
    u1 = s.sel("crown", "U1")[:, centre]
    k = (s.forces["Fz"].iloc[1] - s.forces["Fz"].iloc[0]) / (u1[1] - u1[0])
    assert k / 1e3 == pytest.approx(191.34, rel=0.05)
    assert MODEL.static_stiffness()["radial"] / 1e3 == pytest.approx(191.34, rel=0.05)


def test_longitudinal_and_lateral_stiffness_match_table_2():
    k = MODEL.static_stiffness()
    assert k["longitudinal"] / 1e3 == pytest.approx(122.22, rel=0.10)
    assert k["lateral"] / 1e3 == pytest.approx(78.31, rel=0.10)
    # They are measured, not stored: a stiffer carcass raises them.
    stiffer = TireModel(belt_tangential_foundation_N_per_m2=2 * MODEL.belt_tangential_foundation_N_per_m2)
    assert stiffer.static_stiffness()["longitudinal"] > 1.2 * k["longitudinal"]


def test_stiffness_grows_with_pressure():
    low = MODEL.static_stiffness(pressure_MPa=0.2)
    high = MODEL.static_stiffness(pressure_MPa=0.3)
    assert high["radial"] > low["radial"] and high["longitudinal"] > low["longitudinal"]


def test_crown_radial_acceleration_baseline_at_70_kmh():
    # R is the radius of the liner point itself (0.3035 m, the nominal liner radius
    # the features normalise by), 4 mm inside the belt's neutral line.
    s = simulate()
    omega = spin()
    baseline = s.sel("crown", "A1")[0, 0]  # top of the wheel, far from the patch
    assert baseline == pytest.approx(omega**2 * 0.3035, rel=0.02)
    assert baseline == pytest.approx(1200.0, rel=0.02)


@settings(max_examples=15, deadline=None)
@given(speed=st.floats(10.0, 200.0), kappa=st.floats(-0.3, 0.3))
def test_crown_baseline_is_omega_squared_r_at_any_spin(speed, kappa):
    s = simulate(n_samples=64, speed_kmh=speed, slip_ratio=kappa)
    omega = float(s.derived["spin_rad_s"].iloc[0])
    assert omega == pytest.approx(speed / 3.6 * (1 + kappa) / s.derived["rolling_radius_m"].iloc[0])
    assert s.sel("crown", "A1")[0, 0] == pytest.approx(omega**2 * 0.3035, rel=0.02)


def test_radial_acceleration_vanishes_on_the_flat_patch():
    # The inextensible belt crosses the flat in a straight line at constant speed.
    s = simulate(n_samples=1024)
    a1 = s.sel("crown", "A1")[0]
    arc = s.arc_mm(0)
    on_flat = np.abs(arc) < 0.6 * 1e3 * s.derived["contact_half_length_m"].iloc[0]
    assert np.abs(a1[on_flat]).max() < 0.02 * a1[0]
    # ... and peaks at entry and exit, above the baseline.
    assert a1[arc < 0].max() > 1.3 * a1[0] and a1[arc > 0].max() > 1.3 * a1[0]


def test_crown_deflection_and_free_rolling_symmetry():
    s = simulate(n_samples=256)
    mirror = np.roll(s.values[0, ..., ::-1], 1, axis=-1)  # value at −τ
    even = np.array([r not in {"A2", "U2"} for r in RESPONSES])
    np.testing.assert_allclose(s.values[0][:, even], mirror[:, even], atol=1e-9 * np.abs(s.values).max())
    np.testing.assert_allclose(s.values[0][:, ~even], -mirror[:, ~even], atol=1e-9 * np.abs(s.values).max())
    assert s.sel("crown", "U1")[0, 128] == pytest.approx(s.derived["deflection_m"].iloc[0], rel=1e-3)


# ------------------------------------------------------------------- forces
def test_free_rolling_gives_no_longitudinal_or_lateral_force():
    f = MODEL.forces({"load_N": [1000.0, 4821.0, 12000.0], "friction": [0.3, 0.8, 1.5]})
    np.testing.assert_array_equal(f["Fx"], 0.0)
    np.testing.assert_array_equal(f["Fy"], 0.0)
    np.testing.assert_array_equal(f["Fz"], [1000.0, 4821.0, 12000.0])


def test_small_slip_forces_follow_the_slip_stiffness():
    # C_κ = ∂Fx/∂κ and C_α = ∂Fy/∂α at zero slip (PHYSICS.md's 109 kN, 51 kN/rad);
    # at 1e-6 the brush model's −ψ² term is a 1e-5 relative correction.
    f = MODEL.forces({"slip_ratio": [1e-6, 0.0], "slip_angle_deg": [0.0, np.degrees(1e-6)]})
    assert f["Fx"].iloc[0] / 1e-6 == pytest.approx(109e3, rel=1e-4)
    assert f["Fy"].iloc[1] / 1e-6 == pytest.approx(51e3, rel=1e-4)


@settings(max_examples=40, deadline=None)
@given(
    alpha=st.floats(0.01, 25.0),
    kappa=st.floats(-0.5, 0.5),
    load=st.floats(500.0, 14000.0),
    mu=st.floats(0.2, 1.8),
)
def test_lateral_force_is_odd_in_slip_angle(alpha, kappa, load, mu):
    f = MODEL.forces({"slip_angle_deg": [alpha, -alpha], "slip_ratio": kappa, "load_N": load, "friction": mu})
    assert f["Fy"].iloc[0] > 0  # toward the left side
    assert f["Fy"].iloc[1] == pytest.approx(-f["Fy"].iloc[0], rel=1e-12)
    assert f["Fx"].iloc[1] == pytest.approx(f["Fx"].iloc[0], rel=1e-12, abs=1e-9)
    assert np.hypot(f["Fx"], f["Fy"]).max() <= mu * load * (1 + 1e-12)


@settings(max_examples=40, deadline=None)
@given(kappa=st.floats(1e-4, 0.9), load=st.floats(500.0, 14000.0), mu=st.floats(0.2, 1.8))
def test_longitudinal_force_has_the_sign_of_slip_and_is_odd_to_first_order(kappa, load, mu):
    f = MODEL.forces({"slip_ratio": [kappa, -kappa], "load_N": load, "friction": mu})
    drive, brake = f["Fx"]
    assert drive > 0 > brake
    # σx = κ/(1+κ): braking is the stronger side; the asymmetry is O(κ) relative.
    assert abs(brake) >= drive * (1 - 1e-12)
    assert (abs(brake) - drive) <= 2.5 * kappa * drive + 1e-9 * load


@settings(max_examples=25, deadline=None)
@given(load=st.floats(500.0, 14000.0), mu=st.floats(0.2, 1.8), pressure=st.floats(0.15, 0.4))
def test_forces_are_monotone_up_to_the_friction_limit(load, mu, pressure):
    kappa = np.linspace(0.0, 1.0, 201)
    alpha = np.linspace(0.0, 30.0, 201)
    fx = MODEL.forces({"slip_ratio": kappa, "load_N": load, "friction": mu, "pressure_MPa": pressure})["Fx"].to_numpy()
    fy = MODEL.forces({"slip_angle_deg": alpha, "load_N": load, "friction": mu, "pressure_MPa": pressure})["Fy"].to_numpy()
    for force in (fx, fy):
        assert (np.diff(force) >= -1e-9 * load).all()
        assert force.max() <= mu * load * (1 + 1e-12)
    # Where the whole patch slides (ψ ≥ 1) the force is exactly μFz.
    psi = MODEL.contact({"slip_angle_deg": alpha, "load_N": load, "friction": mu, "pressure_MPa": pressure})["combined_slip"].to_numpy()
    np.testing.assert_allclose(fy[psi >= 1.0], mu * load, rtol=1e-12)


def test_rated_tire_reaches_the_friction_limit():
    # θy = C_α/(3μFz): at the rated point the patch slides fully beyond
    # atan(3·0.8·4821/51000) ≈ 12.8°, and Fx saturates beyond σx = 3μFz/C_κ.
    f = MODEL.forces({"slip_angle_deg": [12.0, 13.0, 20.0], "slip_ratio": 0.0})
    assert f["Fy"].iloc[0] < 0.8 * RATED["load_N"]
    np.testing.assert_allclose(f["Fy"].iloc[1:], 0.8 * RATED["load_N"], rtol=1e-12)
    f = MODEL.forces({"slip_ratio": [0.10, 0.2]})
    assert f["Fx"].iloc[0] < 0.8 * RATED["load_N"]
    assert f["Fx"].iloc[1] == pytest.approx(0.8 * RATED["load_N"], rel=1e-12)


# ------------------------------------------------------------------ symmetry
@settings(max_examples=12, deadline=None)
@given(
    alpha=st.floats(0.0, 15.0),
    kappa=st.floats(-0.3, 0.3),
    load=st.floats(1500.0, 9000.0),
    speed=st.floats(20.0, 150.0),
)
def test_mirroring_the_slip_angle_mirrors_left_and_right(alpha, kappa, load, speed):
    s = simulate(n_samples=64, slip_angle_deg=[alpha, -alpha], slip_ratio=kappa, load_N=load, speed_kmh=speed)
    assert s.forces["Fy"].iloc[0] == pytest.approx(-s.forces["Fy"].iloc[1], abs=1e-9)
    # Tolerance: relative to the largest response of the same kind (a channel that is
    # nearly zero, like crown A3 in straight running, has no scale of its own).  The
    # liner-point accelerations mirror to round-off almost everywhere; at heavy load,
    # low speed and combined slip the shoulder A2 (third τ-derivatives of the belt)
    # was measured mirrored to 1.5e-6 of its own peak (2e-5 m/s², six orders below the
    # sensor noise); the cause is not isolated, so the bound is 1e-5 of the kind's scale.
    kind_scale = {k: np.abs(s.sel(None, [r for r in RESPONSES if r.rstrip("123") == k])).max() for k in ("A", "LE", "U")}
    for p in POSITIONS:
        for r in RESPONSES:
            sign = -1.0 if r in LATERAL else 1.0
            a = s.sel(p, r)[0]
            b = s.sel(MIRROR[p], r)[1]
            np.testing.assert_allclose(a, sign * b, atol=1e-5 * kind_scale[r.rstrip("123")], err_msg=f"{p} {r}")


def test_straight_running_is_laterally_symmetric():
    s = simulate(slip_ratio=[0.0, 0.08, -0.08])
    for p in ("rim_l", "sidewall_l", "shoulder_l"):
        np.testing.assert_allclose(s.sel(p, "U1"), s.sel(MIRROR[p], "U1"), atol=1e-12)
        np.testing.assert_allclose(s.sel(p, "U3"), -s.sel(MIRROR[p], "U3"), atol=1e-12)
    np.testing.assert_allclose(s.sel("crown", "U3"), 0.0, atol=1e-12)


# ------------------------------------------------------ Figures 9–12 and the paper
def _extrema(position: str, response: str, sweep: str, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = simulate(n_samples=1024, **{sweep: values})
    x = s.sel(position, response)
    return x.max(axis=1), x.min(axis=1)


def test_fig9_crown_u2_positive_peak_grows_with_slip_ratio():
    high, low = _extrema("crown", "U2", "slip_ratio", np.linspace(0.0, 0.10, 6))
    assert (np.diff(high) > 0).all()
    assert (np.diff(low) > 0).all()  # the negative peak's magnitude shrinks (paper Fig. 9a)
    assert high[0] > 0 > low[0] and high[0] == pytest.approx(-low[0], rel=1e-6)


def test_fig10_sidewall_a1_extrema_change_monotonically_with_slip_ratio():
    high, low = _extrema("sidewall_r", "A1", "slip_ratio", np.linspace(0.0, 0.10, 6))
    assert (np.diff(high) > 0).all() and (np.diff(low) > 0).all()


def test_fig11_right_sidewall_a3_grows_with_slip_angle():
    high, low = _extrema("sidewall_r", "A3", "slip_angle_deg", np.linspace(0.0, 8.0, 6))
    assert (np.diff(high) > 0).all()


def test_fig12_left_sidewall_u3_peak_grows_with_slip_angle():
    high, low = _extrema("sidewall_l", "U3", "slip_angle_deg", np.linspace(0.0, 8.0, 6))
    assert (np.diff(high) > 0).all()


def test_sensitive_channels_respond_as_the_paper_found():
    # Crown U2 responds to slip ratio at entry and exit; sidewall U3 and A3 to slip
    # angle, differently on the two sides.
    s = simulate(slip_ratio=[0.0, 0.05])
    entry = slice(s.n_samples // 2 - 60, s.n_samples // 2 - 20)
    du2 = np.abs(np.diff(s.sel("crown", "U2")[:, entry], axis=0)).mean()
    assert du2 > 1e-3  # over a millimetre
    s = simulate(slip_angle_deg=[0.0, 2.0, 4.0])
    # Fy > 0 shifts the belt toward the left: it adds to the left sidewall's outward
    # bulge (+y) and cancels the right one's (−y).
    left, right = s.sel("sidewall_l", "U3"), s.sel("sidewall_r", "U3")
    assert (np.diff(left.max(axis=1)) > 0).all()
    assert (np.diff(-right.min(axis=1)) < 0).all()
    assert -right.min(axis=1)[0] == pytest.approx(left.max(axis=1)[0])
    a3_left = np.abs(s.sel("sidewall_l", "A3").min(axis=1) - s.sel("sidewall_l", "A3").min(axis=1)[0])[-1]
    a3_right = np.abs(s.sel("sidewall_r", "A3").min(axis=1) - s.sel("sidewall_r", "A3").min(axis=1)[0])[-1]
    assert abs(a3_left - a3_right) > 0.1 * max(a3_left, a3_right)


# --------------------------------------------- belt tail and contact-edge peaks
@pytest.mark.parametrize(("decay", "mu2"), [(20.0, 150.0), (14.0, -169.0), (10.0, 1e-10), (10.0, -1e-10)])
def test_tail_basis_spans_the_decaying_solutions_of_the_tensioned_beam(decay, mu2):
    # EI w'''' − T w'' + k w = 0 has the decaying solutions e^{−s ξ} with
    # s = λ ± μ (μ² > 0: two real rates) or s = λ ± ik (μ² = −k² < 0: a damped wave);
    # μ² → 0 from either side tends to e^{−λξ}(1, ξ) (critical damping).
    from placement.tire.belt import tail_basis

    xi = np.linspace(0.0, 0.5, 501)[None, :]
    ec, es = tail_basis(xi, decay, mu2)
    if mu2 > 1e-6:
        s1, s2 = decay + np.sqrt(mu2), decay - np.sqrt(mu2)
        ref_c = 0.5 * (np.exp(-s1 * xi) + np.exp(-s2 * xi))
        ref_s = (np.exp(-s2 * xi) - np.exp(-s1 * xi)) / (s1 - s2)
    elif mu2 < -1e-6:
        k = np.sqrt(-mu2)
        ref_c, ref_s = np.exp(-decay * xi) * np.cos(k * xi), np.exp(-decay * xi) * np.sin(k * xi) / k
    else:
        ref_c, ref_s = np.exp(-decay * xi), xi * np.exp(-decay * xi)
    # float32 transcendentals inside: ~1e-7 relative
    np.testing.assert_allclose(ec, ref_c, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(es, ref_s, rtol=1e-6, atol=1e-7 * xi.max())
    # C(0) = 1, S(0) = 0, S'(0) = 1: a tail w_e·EC + (w'_e + λ w_e)·ES has value w_e and slope w'_e.
    w_e, slope_e = 0.016, -0.25
    w = w_e * ec + (slope_e + decay * w_e) * es
    assert w[0, 0] == pytest.approx(w_e, rel=1e-6)
    assert (w[0, 1] - w[0, 0]) / xi[0, 1] == pytest.approx(slope_e, rel=0.05)


def test_crown_a1_peaks_sit_at_the_contact_edges():
    # Intelligent-tire measurements put the radial-acceleration peaks just outside
    # the contact edges; their distance estimates 2a within ~10 % (Cheli et al. 2011).
    loads, pressures = [2500.0, 4821.0, 7000.0, 4821.0, 4821.0], [0.24, 0.24, 0.24, 0.20, 0.28]
    s = simulate(n_samples=2048, load_N=loads, pressure_MPa=pressures)
    a = 1e3 * s.derived["contact_half_length_m"].to_numpy()
    arc = s.arc_mm(0)
    a1 = s.sel("crown", "A1")
    entry = np.where(arc < 0, a1, -np.inf).argmax(axis=1)
    exit_ = np.where(arc > 0, a1, -np.inf).argmax(axis=1)
    assert (-arc[entry] > a).all() and (arc[exit_] > a).all()  # outside the flat
    np.testing.assert_allclose((arc[exit_] - arc[entry]) / (2 * a), 1.0, atol=0.10)
    # a sharp peak, well above the baseline, as in measured signals (≈ 2–3 Ω²R)
    assert (a1.max(axis=1) > 1.8 * a1[:, 0]).all()


def test_assumed_tail_is_still_available():
    # The earlier, assumed damped wave (decay 7 cm, wavelength 48 cm) put the peaks
    # ≈ 40 mm outside the edges; the switch keeps it reproducible.
    old = TireModel(belt_tail_from_ring=False).simulate({}, n_samples=1024, dtype=np.float64)
    new = simulate(n_samples=1024)
    arc = new.arc_mm(0)
    a = 1e3 * new.derived["contact_half_length_m"].iloc[0]
    peak = {k: arc[np.where(arc > 0, s.sel("crown", "A1")[0], -np.inf).argmax()] / a for k, s in (("old", old), ("new", new))}
    assert peak["old"] > 1.4 and peak["new"] < 1.1
    with pytest.raises(ConfigError, match="belt_tail_from_ring"):
        TireModel(belt_tail_from_ring=1)


def test_sidewall_a1_dips_at_the_contact_centre():
    # A sidewall point follows a blend of the rim circle and the flat belt: its path
    # is straighter mid-patch and more curved at the edges (responses module note on
    # the paper's Fig. 10, which plots the same shape with the opposite axis sign).
    s = simulate(n_samples=1024)
    arc = s.arc_mm(0)
    # They follow the shoulder strip, whose patch is shoulder_length_factor × a long.
    edge = 1e3 * s.derived["contact_half_length_m"].iloc[0] * MODEL.shoulder_length_factor
    for p in ("sidewall_l", "sidewall_r", "rim_l", "rim_r"):
        a1 = s.sel(p, "A1")[0]
        base, centre = a1[0], a1[512]
        assert centre < 0.9 * base
        assert a1.max() > 1.05 * base
        assert edge < arc[512 + int(np.argmax(a1[512:]))] < 1.1 * edge  # just past the exit edge


@pytest.mark.parametrize("n_grid", [512, 515])
def test_material_map_is_odd_and_closes_the_perimeter(n_grid):
    from placement.tire import belt

    model = TireModel()
    d = model.contact({"load_N": [2000.0, 4821.0, 9000.0]})
    delta = d["deflection_m"].to_numpy()
    theta_c = np.arctan(d["contact_half_length_m"].to_numpy() / (model.outer_radius_m - delta))
    decay, mu2 = model._tail(np.full(3, 0.24), np.full(3, model.liner_radius_m))
    theta, r, swell = belt.material_map(delta, theta_c, model.liner_radius_m, decay, mu2, n_grid)
    k = np.arange(1, n_grid)
    np.testing.assert_allclose(theta[:, n_grid - k], -theta[:, k], atol=1e-12)
    np.testing.assert_allclose(r[:, n_grid - k], r[:, k], atol=1e-15)
    assert (np.diff(theta, axis=1) > 0).all() and (swell > 0).all()
    # Inextensible: equal arc between neighbouring material points, summing to 2πR.
    x, z = r * np.sin(theta), r * np.cos(theta)
    chord = np.hypot(np.diff(x, axis=1, append=x[:, :1]), np.diff(z, axis=1, append=z[:, :1]))
    assert chord.sum(axis=1) == pytest.approx(2 * np.pi * model.liner_radius_m, rel=2e-5)


def test_threads_do_not_change_results():
    cond = {"slip_ratio": np.linspace(-0.1, 0.1, 11), "slip_angle_deg": np.linspace(-5, 5, 11)}
    one = TireModel(chunk_size=4).simulate(cond, n_samples=64)
    two = TireModel(chunk_size=4, threads=2).simulate(cond, n_samples=64)
    np.testing.assert_array_equal(one.values, two.values)
    for bad in (0, 1.5, True):
        with pytest.raises(ConfigError, match="threads"):
            TireModel(threads=bad)


# ------------------------------------------------- the liner point's own kinematics
def _hub_frame_path(s: Signals, position: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hub-frame (x forward, z up) position of the position's material point and its
    first and second τ-derivatives, rebuilt from U alone (shape (n, 2, N), m per rad^k).

    U1 = r0 − X·e_r(τ) and U2 = −X·e_t(τ) on the undeformed axes e_r = (−sin τ, −cos τ)
    (outward) and e_t = (−cos τ, sin τ) (travel), r0 the undeformed liner radius; the
    displacement D = X − r0 e_r is differentiated spectrally (no smoothing), and
    (r0 e_r)'' = −r0 e_r.
    """
    from placement.tire import POSITION_GEOMETRY

    r0 = {p.name: p.radius_m for p in POSITION_GEOMETRY}[position]
    tau = s.angle
    n = tau.size
    e_r = np.stack([-np.sin(tau), -np.cos(tau)])
    e_t = np.stack([-np.cos(tau), np.sin(tau)])
    d = -s.sel(position, "U1")[:, None] * e_r - s.sel(position, "U2")[:, None] * e_t
    k = np.fft.rfftfreq(n, 1.0 / n)
    first = 1j * k
    first[-1] = 0.0  # the Nyquist harmonic of a real signal has no odd derivative
    spec = np.fft.rfft(d, axis=-1)
    x = r0 * e_r + d
    dx = r0 * e_t + np.fft.irfft(spec * first, n=n, axis=-1)
    d2x = -r0 * e_r + np.fft.irfft(spec * -(k**2), n=n, axis=-1)
    return x, dx, d2x


@settings(max_examples=8, deadline=None)
@given(
    kappa=st.floats(-0.2, 0.2),
    alpha=st.floats(-10.0, 10.0),
    load=st.floats(2000.0, 8000.0),
    speed=st.floats(20.0, 150.0),
    pressure=st.floats(0.18, 0.32),
)
def test_accelerations_are_omega_squared_times_the_second_derivative_of_the_same_point(kappa, alpha, load, speed, pressure):
    # A is Ω² X'' of the very point whose displacement U reports, projected on that
    # point's own path axes (1: inward normal, 2: against the travel, 3: +y).  Were A
    # the belt's neutral line and U the liner 4 mm inside it, crown A2 would differ
    # by ~10³ m/s² at entry and exit.  2048 samples: the smoothed fields are then
    # band-limited (kernel 3e-6 at Nyquist), so spectral differentiation of X is exact.
    cond = {"slip_ratio": [kappa, 0.05], "slip_angle_deg": [alpha, 4.0], "load_N": load, "speed_kmh": speed, "pressure_MPa": pressure}
    s = simulate(n_samples=2048, **cond)
    omega2 = s.derived["spin_rad_s"].to_numpy()[:, None] ** 2
    scale = omega2 * s.derived["liner_radius_m"].to_numpy()[:, None]  # Ω²R ≈ baseline A1
    for p in POSITIONS:
        _, dx, d2x = _hub_frame_path(s, p)
        t = dx / np.linalg.norm(dx, axis=1, keepdims=True)
        inward = np.stack([t[:, 1], -t[:, 0]], axis=1)  # t turned toward the hub
        expected = {
            "A1": omega2 * (d2x * inward).sum(axis=1),
            "A2": -omega2 * (d2x * t).sum(axis=1),
            "A3": omega2 * np.fft.irfft(np.fft.rfft(s.sel(p, "U3"), axis=-1) * -(np.fft.rfftfreq(2048, 1 / 2048) ** 2), n=2048, axis=-1),
        }
        for r, ref in expected.items():
            np.testing.assert_allclose(s.sel(p, r) / scale, ref / scale, atol=1e-6, err_msg=f"{p} {r}")


def test_liner_strain_on_the_belt_is_the_liner_fibre_own_stretch():
    # LE2 on the belt positions is ln(|X'|/r0) of the same material point whose
    # U and A are reported (the liner fibre 4–5 mm inside the belt's neutral line).
    from placement.tire import POSITION_GEOMETRY

    s = simulate(n_samples=2048, slip_ratio=[0.0, 0.06], slip_angle_deg=[0.0, -5.0])
    for p in POSITION_GEOMETRY:
        if p.blend < 1.0:
            continue
        _, dx, _ = _hub_frame_path(s, p.name)
        stretch = np.log(np.linalg.norm(dx, axis=1) / p.radius_m)
        np.testing.assert_allclose(s.sel(p.name, "LE2"), stretch, atol=1e-9, err_msg=p.name)


@pytest.mark.parametrize("speed", [60.0, 70.0])
def test_crown_circumferential_acceleration_peaks_at_entry_and_exit(speed):
    # The liner point, z = 4 mm inside the belt's neutral line, moves at Ω(R_n − zκR_n)
    # along its path: slower where the belt curves (outside the patch, most at the
    # edges), faster on the flat.  Entering the flat it speeds up (A2, positive against
    # the travel, negative), leaving it slows down (positive): ±1,000–2,000 m/s² at
    # 60–70 km/h as in-tire tri-axial accelerometers record (PHYSICS.md table).
    s = simulate(n_samples=1024, speed_kmh=speed)
    a2 = s.sel("crown", "A2")[0]
    arc = s.arc_mm(0)
    a = 1e3 * s.derived["contact_half_length_m"].iloc[0]
    entry, exit_ = int(np.argmin(np.where(arc < 0, a2, np.inf))), int(np.argmax(np.where(arc > 0, a2, -np.inf)))
    assert -a2[entry] > 500.0 and a2[exit_] > 500.0
    assert max(-a2[entry], a2[exit_]) < 3000.0
    assert a2[exit_] == pytest.approx(-a2[entry], rel=1e-6)  # free rolling: odd in τ
    # the peaks sit at the patch edges, where the curvature changes fastest
    assert 0.85 * a < -arc[entry] < 1.1 * a and 0.85 * a < arc[exit_] < 1.1 * a
    # ... and far from the patch the liner point moves on a circle: A2 ≈ 0
    assert np.abs(a2[np.abs(arc) > 4 * a]).max() < 0.02 * -a2[entry]
