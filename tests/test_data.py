"""Tests of the Signals container, dataset files and the long-CSV import."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placement.data import Signals, default_file_mode, load_dataset, read_long_csv
from placement.errors import DataError
from placement.names import CONDITION_COLUMNS, DERIVED_COLUMNS, NOMINAL_ROLLING_RADIUS_M, POSITIONS, RATED_CONDITIONS, RESPONSES


def make_signals(n: int = 3, n_samples: int = 16, *, seed: int = 0, dtype=np.float64, positions=POSITIONS, responses=RESPONSES) -> Signals:
    rng = np.random.default_rng(seed)
    values = rng.normal(size=(n, len(positions), len(responses), n_samples)).astype(dtype)
    angle = -np.pi + 2 * np.pi * np.arange(n_samples) / n_samples
    conditions = pd.DataFrame({c: np.full(n, RATED_CONDITIONS[c]) for c in CONDITION_COLUMNS})
    conditions["slip_ratio"] = np.linspace(0, 0.1, n)
    forces = pd.DataFrame({"Fx": rng.normal(size=n) * 1e3, "Fy": rng.normal(size=n) * 1e3, "Fz": np.full(n, 4821.0)})
    derived = pd.DataFrame({c: rng.uniform(0.05, 0.3, size=n) for c in DERIVED_COLUMNS})
    return Signals(values, angle, conditions, forces, derived, positions=positions, responses=responses, meta={"source": "test"})


def assert_same(a: Signals, b: Signals, *, exact: bool = True) -> None:
    assert a.positions == b.positions and a.responses == b.responses
    if exact:
        assert a.values.dtype == b.values.dtype
        np.testing.assert_array_equal(a.values, b.values)
    else:
        np.testing.assert_allclose(a.values, b.values, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(a.angle, b.angle, rtol=0, atol=1e-12)
    for part in ("conditions", "forces"):
        pd.testing.assert_frame_equal(getattr(a, part), getattr(b, part), check_exact=exact)


def test_shape_and_selection() -> None:
    s = make_signals(n=4, n_samples=8)
    assert len(s) == 4 and s.n_samples == 8
    assert s.channels[0] == ("rim_l", "A1") and len(s.channels) == 63
    crown_a1 = s.sel("crown", "A1")
    assert crown_a1.shape == (4, 8)
    np.testing.assert_array_equal(crown_a1, s.values[:, POSITIONS.index("crown"), 0])
    assert s.sel(["crown", "rim_r"], ["U2"]).shape == (4, 2, 1, 8)
    assert s.sel("crown").shape == (4, 9, 8)
    np.testing.assert_array_equal(s.channel("sidewall_r", "A3"), s.values[:, 5, 2])


def test_selection_rejects_unknown_names() -> None:
    s = make_signals()
    with pytest.raises(DataError, match="unknown position 'hub'"):
        s.sel("hub", "A1")
    with pytest.raises(DataError, match="unknown response 'A4'"):
        s.sel("crown", "A4")


def test_subset_keeps_rows_in_order() -> None:
    s = make_signals(n=5)
    sub = s.subset([3, 1])
    np.testing.assert_array_equal(sub.values, s.values[[3, 1]])
    assert list(sub.forces["Fx"]) == [s.forces["Fx"][3], s.forces["Fx"][1]]
    mask = np.array([True, False, True, False, False])
    assert len(s.subset(mask)) == 2


def test_long_view_matches_values() -> None:
    s = make_signals(n=2, n_samples=4)
    long = s.to_long()
    assert len(long) == 2 * 63 * 4
    row = long[(long.condition == 1) & (long.position == "shoulder_r") & (long.response == "LE2")]
    np.testing.assert_array_equal(row["value"].to_numpy(), s.sel("shoulder_r", "LE2")[1])
    np.testing.assert_allclose(row["angle_deg"].to_numpy(), np.degrees(s.angle))
    assert set(long.loc[long.response == "U3", "unit"]) == {"m"}


def test_arc_length_uses_liner_radius() -> None:
    s = make_signals(n=2, n_samples=8)
    arc = s.arc_mm()
    np.testing.assert_allclose(arc[1], 1e3 * s.derived["liner_radius_m"][1] * s.angle)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_save_load_round_trip_is_exact(tmp_path: Path, dtype) -> None:
    s = make_signals(dtype=dtype)
    path = s.save(tmp_path / "ds.npz")
    back = load_dataset(path)
    assert_same(s, back, exact=True)
    pd.testing.assert_frame_equal(s.derived, back.derived, check_exact=True)
    assert back.meta == {"source": "test"}
    # no temporary files left behind, and the file gets the umask's mode, not mkstemp's 0600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds.npz"]
    assert path.stat().st_mode & 0o777 == default_file_mode()


def test_save_subset_of_channels(tmp_path: Path) -> None:
    s = make_signals(positions=("crown", "sidewall_r"), responses=("A1", "U2"))
    back = load_dataset(s.save(tmp_path / "part"))
    assert back.positions == ("crown", "sidewall_r") and back.responses == ("A1", "U2")


def test_load_rejects_missing_and_foreign_files(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="no such dataset file"):
        load_dataset(tmp_path / "nope.npz")
    np.savez(tmp_path / "other.npz", x=np.arange(3))
    with pytest.raises(DataError, match="unreadable dataset|not a placement dataset"):
        load_dataset(tmp_path / "other.npz")
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(DataError, match="unreadable dataset"):
        load_dataset(tmp_path / "text.npz")


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_load_rejects_non_finite_signals_naming_the_channel_and_row(tmp_path: Path, bad: float) -> None:
    s = make_signals(n=4, positions=("crown", "sidewall_r"), responses=("A1", "U2"))
    values = s.values.copy()
    values[2, 1, 0, 5] = bad  # condition row 2, sidewall_r A1
    path = Signals(values, s.angle, s.conditions, s.forces, s.derived, positions=s.positions, responses=s.responses).save(tmp_path / "bad")
    with pytest.raises(DataError, match=r"bad\.npz: signal sidewall_r A1 has a NaN or infinite value at condition row 2 \(1 in all\)") as info:
        load_dataset(path)
    assert "\n" not in str(info.value)


def test_constructor_validates_shapes() -> None:
    s = make_signals()
    with pytest.raises(DataError, match="4 axes"):
        Signals(s.values[0], s.angle, s.conditions, s.forces, s.derived)
    with pytest.raises(DataError, match="forces: 2 rows for 3 conditions"):
        Signals(s.values, s.angle, s.conditions, s.forces.iloc[:2], s.derived)
    with pytest.raises(DataError, match="increasing angles"):
        Signals(s.values, s.angle[::-1], s.conditions, s.forces, s.derived)
    with pytest.raises(DataError, match="missing columns"):
        Signals(s.values, s.angle, s.conditions.drop(columns="friction"), s.forces, s.derived)


# ---------------------------------------------------------------- long CSV import
def write_long(tmp_path: Path, s: Signals) -> tuple[Path, Path]:
    sig, cond = tmp_path / "signals.csv", tmp_path / "conditions.csv"
    s.to_long_csv(sig, cond)
    return sig, cond


def test_long_csv_round_trip(tmp_path: Path) -> None:
    s = make_signals(n=3, n_samples=12)
    back = read_long_csv(*write_long(tmp_path, s))
    assert_same(s, back, exact=False)
    np.testing.assert_allclose(back.derived.to_numpy(), s.derived.to_numpy())


@settings(max_examples=15, deadline=None)
@given(
    n=st.integers(1, 4),
    n_samples=st.integers(2, 10),
    positions=st.lists(st.sampled_from(POSITIONS), min_size=1, max_size=3, unique=True),
    responses=st.lists(st.sampled_from(RESPONSES), min_size=1, max_size=3, unique=True),
)
def test_long_csv_round_trip_any_channel_subset(tmp_path_factory, n, n_samples, positions, responses) -> None:
    positions = tuple(p for p in POSITIONS if p in positions)
    responses = tuple(r for r in RESPONSES if r in responses)
    s = make_signals(n=n, n_samples=n_samples, positions=positions, responses=responses)
    back = read_long_csv(*write_long(tmp_path_factory.mktemp("csv"), s))
    assert_same(s, back, exact=False)


def test_long_csv_fills_missing_condition_columns_and_derives_spin(tmp_path: Path) -> None:
    s = make_signals(n=2, n_samples=4, positions=("crown",), responses=("A1",))
    sig, _ = write_long(tmp_path, s)
    cond = tmp_path / "c.csv"
    pd.DataFrame({"condition": [0, 1], "slip_ratio": [0.0, 0.1], "Fx": [0.0, 900.0], "Fy": [0.0, 0.0]}).to_csv(cond, index=False)
    back = read_long_csv(sig, cond)
    assert back.conditions["load_N"].tolist() == [4821.0, 4821.0]
    assert back.forces["Fz"].tolist() == [4821.0, 4821.0]
    v = 70 / 3.6
    np.testing.assert_allclose(back.derived["spin_rad_s"], [v / NOMINAL_ROLLING_RADIUS_M, v * 1.1 / NOMINAL_ROLLING_RADIUS_M])
    assert back.derived[["contact_half_length_m", "deflection_m", "rolling_radius_m"]].isna().all().all()  # oracles: never guessed


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda sig, cond: (sig.drop(sig.index[5]), cond), "missing channel or angles for condition"),
        (lambda sig, cond: (sig[~((sig.condition == 1) & (sig.response == "U2"))], cond), "missing channel or angles for condition 1"),
        (lambda sig, cond: (pd.concat([sig, sig.iloc[[7]]]), cond), "duplicate row for condition"),
        (lambda sig, cond: (sig.assign(value=sig.value.where(sig.index != 3)), cond), "column 'value' has a missing or non-numeric value at data row 4"),
        (lambda sig, cond: (sig.assign(position=sig.position.where(sig.index != 0, "hub")), cond), r"unknown position names \['hub'\]"),
        (lambda sig, cond: (sig.assign(response=sig.response.where(sig.index != 0, "A9")), cond), r"unknown response names \['A9'\]"),
        (lambda sig, cond: (sig.drop(columns="angle_deg"), cond), r"missing columns \['angle_deg'\]"),
        (lambda sig, cond: (sig, cond.drop(columns="Fy")), r"missing columns \['Fy'\]"),
        (lambda sig, cond: (sig, cond.assign(Fx=[0.0, np.inf, 1.0])), "column 'Fx' has a missing or non-numeric value at data row 2"),
        (lambda sig, cond: (sig, cond.iloc[:2]), "condition 2 is not in"),
        (lambda sig, cond: (sig[sig.condition != 2], cond), "condition 2 has no rows in"),
        (lambda sig, cond: (sig, pd.concat([cond, cond.iloc[[0]]])), "duplicate condition 0"),
    ],
    ids=["gap", "channel", "dup", "nan", "position", "response", "column", "force", "inf", "orphan", "silent", "dupcond"],
)
def test_long_csv_rejects_bad_input_in_one_line(tmp_path: Path, mutate, message) -> None:
    s = make_signals(n=3, n_samples=4, positions=("crown", "sidewall_r"), responses=("A1", "U2"))
    sig_path, cond_path = write_long(tmp_path, s)
    sig, cond = mutate(pd.read_csv(sig_path), pd.read_csv(cond_path))
    sig.to_csv(sig_path, index=False)
    cond.to_csv(cond_path, index=False)
    with pytest.raises(DataError, match=message) as info:
        read_long_csv(sig_path, cond_path)
    assert "\n" not in str(info.value)
    assert str(sig_path) in str(info.value) or str(cond_path) in str(info.value)


def test_long_csv_missing_file(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="no such file"):
        read_long_csv(tmp_path / "a.csv", tmp_path / "b.csv")
