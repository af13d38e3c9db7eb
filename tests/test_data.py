"""Tests of the Signals container, dataset files and the long-CSV import."""

from __future__ import annotations

import gzip
import json
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placement.data import Signals, concat, default_file_mode, load_dataset, load_datasets, read_long_csv, tire_groups
from placement.errors import DataError
from placement.importing import RatedValueWarning
from placement.names import CONDITION_COLUMNS, DERIVED_COLUMNS, NOMINAL_ROLLING_RADIUS_M, POSITIONS, RATED_CONDITIONS, RESPONSES


#: Typical magnitude of each response kind: m/s², log strain, m.
SCALE = {"A": 100.0, "LE": 1e-3, "U": 1e-3}


def make_signals(n: int = 3, n_samples: int = 16, *, seed: int = 0, dtype=np.float64, positions=POSITIONS, responses=RESPONSES) -> Signals:
    rng = np.random.default_rng(seed)
    # noise around each response's physical scale, so that the import's unit checks pass
    scale = np.array([SCALE[r[:-1]] for r in responses])[None, None, :, None]
    values = rng.normal(size=(n, len(positions), len(responses), n_samples)) * scale
    values[:, :, [i for i, r in enumerate(responses) if r == "A1"]] += 1260.0  # Ω²R at 70 km/h, R = 0.3 m
    values = values.astype(dtype)
    angle = -np.pi + 2 * np.pi * np.arange(n_samples) / n_samples
    conditions = pd.DataFrame({c: np.full(n, RATED_CONDITIONS[c]) for c in CONDITION_COLUMNS})
    conditions["slip_ratio"] = np.linspace(0, 0.1, n)
    fx = 2e4 * conditions["slip_ratio"].to_numpy() + rng.normal(size=n)  # driving slip, driving force
    forces = pd.DataFrame({"Fx": fx, "Fy": rng.normal(size=n) * 1e3, "Fz": np.full(n, 4821.0)})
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


def test_concat_stacks_tires_in_order_with_their_labels() -> None:
    a, b = make_signals(n=3, seed=1), make_signals(n=2, seed=2, dtype=np.float32)
    both = concat([("tire_a", a), ("tire_b", b)])
    assert len(both) == 5 and list(both.tires) == ["tire_a"] * 3 + ["tire_b"] * 2
    np.testing.assert_array_equal(both.values[3:], b.values.astype(np.float64))
    assert list(both.forces["Fx"]) == list(a.forces["Fx"]) + list(b.forces["Fx"])
    assert set(both.meta["tires"]) == {"tire_a", "tire_b"}
    np.testing.assert_array_equal(tire_groups(both), both.tires)
    assert tire_groups(a) is None
    with pytest.raises(DataError, match=r"^tire_b has a 32-angle grid, tire_a 16;"):
        concat([("tire_a", a), ("tire_b", make_signals(n=2, n_samples=32))])
    fewer = make_signals(n=2, responses=RESPONSES[:3])
    with pytest.raises(DataError, match=r"^tire_b lacks responses .* that tire_a has;"):
        concat([("tire_a", a), ("tire_b", fewer)])
    with pytest.raises(DataError, match="no datasets"):
        concat([])


def test_load_datasets_labels_by_file_stem(tmp_path: Path) -> None:
    paths = [make_signals(n=2, seed=i).save(tmp_path / f"t{i}.npz") for i in range(3)]
    both = load_datasets(paths)
    assert list(both.tires) == ["t0", "t0", "t1", "t1", "t2", "t2"]
    shifted = make_signals(n=2)
    import dataclasses

    moved = dataclasses.replace(shifted, angle=shifted.angle + 0.01).save(tmp_path / "t9.npz")
    with pytest.raises(DataError, match=r"^t9.npz has other angles than t0.npz"):
        load_datasets([paths[0], moved])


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
    # tiny grids miss the contact patch on purpose: this test is about the structure
    back = read_long_csv(*write_long(tmp_path_factory.mktemp("csv"), s), checks=False)
    assert_same(s, back, exact=False)


def test_long_csv_fills_missing_condition_columns_and_derives_spin(tmp_path: Path) -> None:
    s = make_signals(n=2, n_samples=4, positions=("crown",), responses=("A1",))
    sig, _ = write_long(tmp_path, s)
    cond = tmp_path / "c.csv"
    pd.DataFrame({"condition": [0, 1], "slip_ratio": [0.0, 0.1], "Fx": [0.0, 900.0], "Fy": [0.0, 0.0]}).to_csv(cond, index=False)
    with pytest.warns(RatedValueWarning, match="no column for slip_angle_deg, load_N, pressure_MPa, speed_kmh, friction"):
        back = read_long_csv(sig, cond)
    assert back.conditions["load_N"].tolist() == [4821.0, 4821.0]
    assert back.forces["Fz"].tolist() == [4821.0, 4821.0]
    v = 70 / 3.6
    np.testing.assert_allclose(back.derived["spin_rad_s"], [v / NOMINAL_ROLLING_RADIUS_M, v * 1.1 / NOMINAL_ROLLING_RADIUS_M])
    assert back.derived[["contact_half_length_m", "deflection_m", "rolling_radius_m"]].isna().all().all()  # oracles: never guessed


def test_import_and_features_share_one_geometry_rule() -> None:
    """read_long_csv and the features take spin and liner radius from the one scipy-free rule."""
    import placement.data as data
    import placement.features as features
    from placement.measurable import measurable_geometry

    assert data.measurable_geometry is measurable_geometry
    assert features.measurable_geometry is measurable_geometry

def test_long_csv_import_loads_no_scipy(tmp_path: Path) -> None:
    """A one-shot `placement import` must not pay for scipy's import (longer than parsing a large export)."""
    import subprocess
    import sys

    sig, cond = write_long(tmp_path, make_signals(n=3, n_samples=12))
    code = (
        "import sys, warnings; warnings.simplefilter('ignore'); from placement.data import read_long_csv; "
        f"read_long_csv({str(sig)!r}, {str(cond)!r}); print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))"
    )
    root = str(Path(__file__).resolve().parents[1])
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda sig, cond: (sig.drop(sig.index[5]), cond), r"condition 0, crown U2 has 3 of the 4 angles of the grid \(missing -90\.0°\); every condition needs"),
        (lambda sig, cond: (sig[~((sig.condition == 1) & (sig.response == "U2"))], cond), "condition 1 has no rows for crown U2; every condition needs every channel"),
        (lambda sig, cond: (sig[~((sig.position == "crown") & (sig.response == "U2"))], cond), "no condition has rows for crown U2; every condition needs every channel of the file \\(2 positions × 2 responses"),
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
    ids=["gap", "channel", "product", "dup", "nan", "position", "response", "column", "force", "inf", "orphan", "silent", "dupcond"],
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


def test_long_csv_reads_gzip_directly(tmp_path: Path) -> None:
    s = make_signals(n=3, n_samples=12)
    sig, cond = write_long(tmp_path, s)
    packed = tmp_path / "signals.csv.gz"
    packed.write_bytes(gzip.compress(sig.read_bytes()))
    assert_same(s, read_long_csv(packed, cond), exact=False)
    packed.write_bytes(gzip.compress(sig.read_bytes())[:-40])  # truncated download
    with pytest.raises(DataError, match=r"signals\.csv\.gz: unreadable CSV"):
        read_long_csv(packed, cond)


def test_long_csv_any_row_order(tmp_path: Path) -> None:
    """Rows shuffled (angle-major, channels interleaved): the same signals, and no gap reported."""
    s = make_signals(n=4, n_samples=16, positions=("crown", "sidewall_r"), responses=("A1", "LE3", "U2"))
    sig, cond = write_long(tmp_path, s)
    frame = pd.read_csv(sig)
    frame.sample(frac=1.0, random_state=1).to_csv(sig, index=False, float_format="%.17g")
    assert_same(s, read_long_csv(sig, cond), exact=False)


def test_long_csv_spans_chunks(tmp_path: Path, monkeypatch) -> None:
    """A file longer than one parsed chunk, with a duplicate in a later chunk and a channel first seen there."""
    import placement.data as data

    monkeypatch.setattr(data, "_CHUNK_ROWS", 50)
    s = make_signals(n=5, n_samples=16, positions=("crown", "sidewall_r"), responses=("A1", "U2"))
    sig, cond = write_long(tmp_path, s)
    frame = pd.read_csv(sig)
    frame.sample(frac=1.0, random_state=2).to_csv(sig, index=False, float_format="%.17g")
    assert_same(s, read_long_csv(sig, cond), exact=False)
    pd.concat([frame, frame.iloc[[3]]]).to_csv(sig, index=False, float_format="%.17g")
    with pytest.raises(DataError, match="duplicate row for condition 0, crown A1 at -112.5°"):
        read_long_csv(sig, cond)


@pytest.mark.parametrize("which", ["signals", "conditions"])
def test_long_csv_header_only_file(tmp_path: Path, which: str) -> None:
    s = make_signals(n=2, n_samples=8, positions=("crown",), responses=("A1",))
    paths = dict(zip(("signals", "conditions"), write_long(tmp_path, s)))
    header = paths[which].read_text().splitlines()[0]
    paths[which].write_text(header + "\n")
    with pytest.raises(DataError, match=rf"{which}\.csv: a header but no data rows") as info:
        read_long_csv(paths["signals"], paths["conditions"])
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("which", ["signals", "conditions"])
def test_long_csv_empty_file(tmp_path: Path, which: str) -> None:
    s = make_signals(n=2, n_samples=8, positions=("crown",), responses=("A1",))
    paths = dict(zip(("signals", "conditions"), write_long(tmp_path, s)))
    paths[which].write_bytes(b"")
    with pytest.raises(DataError, match=rf"{which}\.csv: empty file"):
        read_long_csv(paths["signals"], paths["conditions"])


# ------------------------------------------------------------ damaged and foreign datasets
def _saved(tmp_path: Path) -> Path:
    return make_signals(n=3, n_samples=8).save(tmp_path / "ds.npz")


def _rewrite(path: Path, **changes: np.ndarray | None) -> Path:
    """The archive at ``path`` with some arrays replaced (or dropped with None), saved without pickles."""
    with np.load(path) as archive:
        arrays = {k: archive[k] for k in archive.files}
    for key, value in changes.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = value
    out = path.with_name("changed.npz")
    np.savez(out, **arrays)
    return out


def test_load_rejects_empty_file(tmp_path: Path) -> None:
    (tmp_path / "e.npz").write_bytes(b"")
    with pytest.raises(DataError, match=r"e\.npz: unreadable dataset \(empty file\)"):
        load_dataset(tmp_path / "e.npz")


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.9, 0.999])
def test_load_rejects_truncated_file(tmp_path: Path, keep: float) -> None:
    path = _saved(tmp_path)
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(DataError, match=r"ds\.npz: unreadable dataset") as info:
        load_dataset(path)
    assert "\n" not in str(info.value)


def test_load_rejects_corrupt_member(tmp_path: Path) -> None:
    path = _saved(tmp_path)
    data = bytearray(path.read_bytes())
    start = data.find(b"values.npy") + 200  # inside the member's data, past its local header
    data[start : start + 64] = bytes(64)
    path.write_bytes(bytes(data))
    with pytest.raises(DataError, match=r"ds\.npz: "):
        load_dataset(path)


def test_load_rejects_random_bytes_without_pickle_advice(tmp_path: Path) -> None:
    path = tmp_path / "r.npz"
    path.write_bytes(np.random.default_rng(0).bytes(4096))
    with pytest.raises(DataError, match=r"r\.npz: unreadable dataset \(not a NumPy \.npz archive\)") as info:
        load_dataset(path)
    assert "allow_pickle" not in str(info.value)


def test_load_rejects_pickled_member(tmp_path: Path) -> None:
    path = _saved(tmp_path)
    out = _rewrite(path, positions=np.array([{"a": 1}], dtype=object))
    with pytest.raises(DataError, match="holds pickled Python objects, which placement never loads") as info:
        load_dataset(out)
    assert "allow_pickle" not in str(info.value)


def test_load_rejects_bare_npy(tmp_path: Path) -> None:
    path = tmp_path / "a.npz"
    with open(path, "wb") as fh:
        np.save(fh, np.arange(4.0))
    with pytest.raises(DataError, match="a single NumPy array, not a .npz archive"):
        load_dataset(path)


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"forces": None}, r"missing arrays \['forces'\]"),
        ({"header": None}, "no 'placement.signals' header"),
        ({"header": np.asarray("{not json")}, "no 'placement.signals' header"),
        ({"header": np.asarray(json.dumps(["placement.signals"]))}, "no 'placement.signals' header"),
        ({"header": np.arange(3)}, "the header is not a text string"),
        ({"values": np.ones((3, 7, 9, 8), dtype=complex)}, r"array 'values' has dtype complex128, expected real float32 or float64"),
        ({"values": np.ones((3, 7, 9, 8), dtype=np.int64)}, r"array 'values' has dtype int64"),
        ({"values": np.ones((3, 63, 8))}, r"array 'values' has shape \(3, 63, 8\), expected 4 axes"),
        ({"angle": np.ones(8, dtype=complex)}, r"array 'angle' has dtype complex128"),
        ({"forces": np.ones((3, 2))}, r"array 'forces' has shape \(3, 2\), expected 2 axes with 3 columns"),
        ({"forces": np.array([[0, 1, 4821], [0, np.inf, 4821], [0, 0, 4821.0]])}, "forces column Fy has a NaN or infinite value at condition row 1"),
        ({"forces": np.array([[0, 1, 4821], [0, 2, 4821], [np.nan, 0, 4821.0]])}, "forces column Fx has a NaN or infinite value at condition row 2"),
        ({"conditions": np.full((3, 6), np.nan)}, "conditions column slip_ratio has a NaN or infinite value at condition row 0"),
        ({"derived": np.full((3, 5), np.inf)}, "derived column contact_half_length_m has an infinite value"),
        ({"forces": np.ones((2, 3))}, r"ds?.*: Signals\.forces: 2 rows for 3 conditions"),
        ({"positions": np.array(["crown", "hub"] + ["rim_l"] * 5)}, r"unknown names \['hub'\]"),
        ({"positions": np.arange(7)}, r"array 'positions' has dtype int64, expected text"),
        ({"angle": np.array([0, np.nan, 1, 2, 3, 4, 5, 6.0])}, "the angle grid has a NaN or infinite value"),
    ],
    ids=[
        "no-forces", "no-header", "bad-json", "header-list", "header-numeric", "complex", "integer", "values-shape", "complex-angle",
        "forces-shape", "inf-force", "nan-force", "nan-conditions", "inf-derived", "forces-rows", "unknown-position", "numeric-positions", "nan-angle",
    ],
)
def test_load_rejects_wrong_arrays_in_one_line(tmp_path: Path, changes: dict, message: str) -> None:
    out = _rewrite(_saved(tmp_path), **changes)
    with pytest.raises(DataError, match=message) as info:
        load_dataset(out)
    assert str(out) in str(info.value) and "\n" not in str(info.value)


def test_load_keeps_nan_derived(tmp_path: Path) -> None:
    """Unknown contact lengths are NaN in an imported dataset and must load."""
    s = make_signals(n=3)
    derived = s.derived.assign(contact_half_length_m=np.nan)
    path = Signals(s.values, s.angle, s.conditions, s.forces, derived).save(tmp_path / "n.npz")
    assert load_dataset(path).derived["contact_half_length_m"].isna().all()


@settings(max_examples=60, deadline=None)
@given(data=st.binary(max_size=2048), zip_magic=st.booleans())
def test_random_bytes_as_dataset_give_only_data_error(tmp_path_factory, data: bytes, zip_magic: bool) -> None:
    path = tmp_path_factory.mktemp("npz") / "random.npz"
    path.write_bytes((b"PK\x03\x04" if zip_magic else b"") + data)
    with pytest.raises(DataError):
        load_dataset(path)


SIGNALS_HEADER = b"condition,position,response,angle_deg,value\n"
CONDITIONS_HEADER = b"condition,Fx,Fy\n"


@settings(max_examples=60, deadline=None)
@given(data=st.binary(max_size=2048), which=st.sampled_from(["signals", "conditions"]), header=st.booleans(), gz=st.booleans())
def test_random_bytes_as_csv_give_only_data_error(tmp_path_factory, data: bytes, which: str, header: bool, gz: bool) -> None:
    folder = tmp_path_factory.mktemp("csv")
    s = make_signals(n=2, n_samples=8, positions=("crown",), responses=("A1",))
    sig, cond = write_long(folder, s)
    target = sig if which == "signals" else cond
    body = ((SIGNALS_HEADER if which == "signals" else CONDITIONS_HEADER) if header else b"") + data
    if gz and which == "signals":
        target = target.with_name("signals.csv.gz")
        sig = target
    target.write_bytes(body)
    with pytest.raises(DataError):
        read_long_csv(sig, cond)


def test_bench_import_fe_shape_reads_back_as_its_rounded_values(tmp_path: Path) -> None:
    """The FE-shaped file of benchmarks/bench_import.py: FE column and row order, %.7g numbers, read back exactly."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_import.py"
    spec = importlib.util.spec_from_file_location("bench_import", path)
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    sig, cond = bench.generate(3, 16, tmp_path, "fe")
    lines = sig.read_text().splitlines()
    assert lines[0] == "condition,response,position,angle_deg,value"
    assert [line.split(",")[1:3] for line in lines[1:3]] == [["A1", "rim_l"]] * 2 and lines[17].split(",")[1:3] == ["A1", "sidewall_l"]
    back = read_long_csv(sig, cond, checks=False)
    model_sig, model_cond = bench.generate(3, 16, tmp_path, "model")
    exact = read_long_csv(model_sig, model_cond, checks=False)
    rounded = np.vectorize(lambda v: float(f"{v:.7g}"))(exact.values)
    np.testing.assert_array_equal(back.values, rounded)
    assert back.positions == exact.positions and back.responses == exact.responses
