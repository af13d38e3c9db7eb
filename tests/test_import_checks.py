"""Unit and convention checks of the long-CSV import, and the ``placement import`` command.

Every mistake starts from a clean export of the embedded tire model (which must
pass every check) and makes one change a user could make.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
import pytest

from placement import cli
from placement.data import Signals, load_dataset, read_long_csv
from placement.designs import extended_design, paper_design
from placement.errors import DataError
from placement.importing import (
    AngleShiftWarning,
    DataWarning,
    PressureUnitWarning,
    RatedValueWarning,
    ZeroChannelWarning,
)
from placement.tire import TireModel

Frames = tuple[pd.DataFrame, pd.DataFrame]


def long_frames(s: Signals) -> Frames:
    """The two tables of the long format, as :meth:`Signals.to_long_csv` writes them."""
    sig = s.to_long().drop(columns="unit")
    sig["position"] = sig["position"].astype(str)
    sig["response"] = sig["response"].astype(str)
    cond = pd.concat([s.conditions, s.forces, s.derived], axis=1)
    cond.insert(0, "condition", np.arange(len(s)))
    return sig, cond


@pytest.fixture(scope="module")
def tire() -> Signals:
    return TireModel().simulate(extended_design(12, seed=3), n_samples=72, dtype=np.float64)


@pytest.fixture(scope="module")
def frames(tire: Signals) -> Frames:
    return long_frames(tire)


def write(tmp_path: Path, sig: pd.DataFrame, cond: pd.DataFrame) -> tuple[Path, Path]:
    paths = tmp_path / "signals.csv", tmp_path / "conditions.csv"
    sig.to_csv(paths[0], index=False, float_format="%.17g")
    cond.to_csv(paths[1], index=False, float_format="%.17g")
    return paths


def scale(sig: pd.DataFrame, prefix: str, factor: float) -> pd.DataFrame:
    out = sig.copy()
    rows = out["response"].str.startswith(prefix)
    out.loc[rows, "value"] *= factor
    return out


@pytest.mark.parametrize("design", [extended_design(12, seed=3), paper_design(10, include_zero=True)], ids=["extended", "paper"])
def test_embedded_model_export_passes_every_check(tmp_path: Path, design: pd.DataFrame) -> None:
    s = TireModel().simulate(design, n_samples=72, dtype=np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        back = read_long_csv(*write(tmp_path, *long_frames(s)))
    np.testing.assert_array_equal(back.values, s.values)
    np.testing.assert_allclose(back.angle, s.angle, atol=1e-12)


def _with_cond(column: str, fn: Callable[[pd.Series], pd.Series]) -> Callable[[pd.DataFrame, pd.DataFrame], Frames]:
    return lambda sig, cond: (sig, cond.assign(**{column: fn(cond[column])}))


def _zero_condition(sig: pd.DataFrame, cond: pd.DataFrame) -> Frames:
    return sig.assign(value=sig["value"].where(sig["condition"] != 3, 0.0)), cond


MISTAKES: dict[str, tuple[Callable[[pd.DataFrame, pd.DataFrame], Frames], str]] = {
    "misspelt column": (lambda sig, cond: (sig, cond.rename(columns={"load_N": "Load_N"})), r"conditions\.csv: unknown column 'Load_N'; did you mean load_N\?"),
    "typo column": (lambda sig, cond: (sig, cond.rename(columns={"friction": "fricton"})), r"unknown column 'fricton'; did you mean friction\?"),
    "load in kN": (_with_cond("load_N", lambda c: c / 1000), r"conditions\.csv: load_N looks like kN \(median [0-9.]+\); give the load in N"),
    "pressure in kPa": (_with_cond("pressure_MPa", lambda c: c * 1000), r"pressure_MPa looks like kPa"),
    "slip in per cent": (_with_cond("slip_ratio", lambda c: c * 100), r"slip_ratio looks like per cent"),
    "negative load": (_with_cond("load_N", lambda c: c.where(c.index != 2, -4821.0)), r"column 'load_N' is -4821 at data row 3; the load must be positive"),
    "zero friction": (_with_cond("friction", lambda c: c.where(c.index != 0, 0.0)), r"column 'friction' is 0 at data row 1; the friction coefficient must be positive"),
    "zero pressure": (_with_cond("pressure_MPa", lambda c: c.where(c.index != 4, 0.0)), r"column 'pressure_MPa' is 0 at data row 5"),
    "negative speed": (_with_cond("speed_kmh", lambda c: -c), r"column 'speed_kmh' is -[0-9.]+ at data row 1; the speed must be >= 0"),
    "negative Fz": (_with_cond("Fz", lambda c: -c), r"column 'Fz' is -[0-9.]+ at data row 1; Fz is the vertical load, positive"),
    "slip angle beyond 90": (_with_cond("slip_angle_deg", lambda c: c.where(c.index != 1, 120.0)), r"column 'slip_angle_deg' is 120 at data row 2"),
    "Fx sign": (_with_cond("Fx", lambda c: -c), r"Fx has the opposite sign of slip_ratio on \d+ of \d+ conditions with clear slip; positive slip ratio is driving"),
    "Fy sign": (_with_cond("Fy", lambda c: -c), r"Fy has the opposite sign of slip_angle_deg on \d+ of \d+ .*toward the L side"),
    "angles beyond 360": (lambda sig, cond: (sig.assign(angle_deg=sig["angle_deg"] + 400), cond), r"signals\.csv: angle_deg \d+ is outside \[-180, 360\]"),
    "angles in radians": (lambda sig, cond: (sig.assign(angle_deg=np.radians(sig["angle_deg"])), cond), r"angle_deg spans only 6\.2\d*; radians\? give the wheel angle in degrees"),
    "grid misses patch": (lambda sig, cond: (sig[sig["angle_deg"].abs() > 10], cond), r"no angle_deg within ±10 of 0: the grid misses the contact patch"),
    "0 and 360": (
        lambda sig, cond: (pd.concat([sig, sig[sig["angle_deg"] == 0].assign(angle_deg=360.0)]), cond),
        r"angle_deg has both 0 and 360, the same wheel angle; drop one",
    ),
    "acceleration in g": (lambda sig, cond: (scale(sig, "A", 1 / 9.81), cond), r"A1 far from the contact .* is 0\.\d+ × Ω²R .*accelerations look like g: give m/s² \(multiply by 9\.81\)"),
    "outward radial axis": (lambda sig, cond: (scale(sig, "A1", -1), cond), r"is -\d\.\d+ × Ω²R .*flip the sign of A1"),
    "strain in micro-strain": (lambda sig, cond: (scale(sig, "LE", 1e6), cond), r"LE\d reaches [0-9.e+]+, above 1 in magnitude; per cent or micro-strain\?"),
    "strain in per cent": (lambda sig, cond: (scale(sig, "LE", 100), cond), r"above 1 in magnitude; per cent or micro-strain\?"),
    "displacement in mm": (lambda sig, cond: (scale(sig, "U", 1000), cond), r"U\d reaches [0-9.e+]+, above 0\.1 in magnitude; mm\? give metres"),
    "all-zero condition": (_zero_condition, r"every signal of condition 3 is zero"),
}


@pytest.mark.parametrize("name", list(MISTAKES))
def test_mistake_is_one_line_error_naming_the_file(tmp_path: Path, frames: Frames, name: str) -> None:
    mutate, message = MISTAKES[name]
    paths = write(tmp_path, *mutate(*(f.copy() for f in frames)))
    with pytest.raises(DataError, match=message) as info:
        read_long_csv(*paths)
    assert "\n" not in str(info.value)
    assert str(paths[0]) in str(info.value) or str(paths[1]) in str(info.value)


@pytest.mark.parametrize("name", ["load in kN", "acceleration in g", "Fx sign", "angles in radians"])
def test_checks_can_be_switched_off(tmp_path: Path, frames: Frames, name: str) -> None:
    mutate, _ = MISTAKES[name]
    s = read_long_csv(*write(tmp_path, *mutate(*(f.copy() for f in frames))), checks=False)
    assert len(s) == 12


def test_missing_condition_column_takes_rated_value_with_a_note(tmp_path: Path, frames: Frames) -> None:
    sig, cond = frames
    with pytest.warns(RatedValueWarning, match=r"conditions\.csv: no column for load_N, friction; every condition takes the rated value \(load_N = 4821, friction = 0\.8\)"):
        s = read_long_csv(*write(tmp_path, sig, cond.drop(columns=["load_N", "friction", "Fz"])))
    assert set(s.conditions["load_N"]) == {4821.0} and set(s.conditions["friction"]) == {0.8}


def test_clean_shift_by_360_is_normalised_with_a_note(tmp_path: Path, tire: Signals, frames: Frames) -> None:
    sig, cond = frames
    shifted = sig.assign(angle_deg=np.where(sig["angle_deg"] < 0, sig["angle_deg"] + 360, sig["angle_deg"]))
    with pytest.warns(AngleShiftWarning, match=r"angle_deg runs to 355; the angles above 180 were shifted by -360"):
        s = read_long_csv(*write(tmp_path, shifted, cond))
    np.testing.assert_allclose(s.angle_deg, np.concatenate([tire.angle_deg[1:], [180.0]]), atol=1e-9)
    # -180 became +180: the same samples, one place later on the (−180, 180] grid
    np.testing.assert_array_equal(s.values[..., :-1], tire.values[..., 1:])
    np.testing.assert_array_equal(s.values[..., -1], tire.values[..., 0])


def test_zero_channel_is_a_note(tmp_path: Path, frames: Frames) -> None:
    sig, cond = frames
    zero = (sig["position"] == "crown") & (sig["response"] == "U3")
    with pytest.warns(ZeroChannelWarning, match=r"crown U3 is zero in every condition \(not exported\?\)"):
        read_long_csv(*write(tmp_path, sig.assign(value=sig["value"].where(~zero, 0.0)), cond))


def test_pressure_in_bar_is_a_note(tmp_path: Path, frames: Frames) -> None:
    sig, cond = frames
    with pytest.warns(PressureUnitWarning, match=r"pressure_MPa median 2\.\d+ looks like bar"):
        read_long_csv(*write(tmp_path, sig, cond.assign(pressure_MPa=cond["pressure_MPa"] * 10)))


# ------------------------------------------------------------------- placement import
def test_import_command_writes_a_dataset(tmp_path: Path, tire: Signals, frames: Frames, capsys) -> None:
    sig, cond = write(tmp_path, *frames)
    status = cli.main(["import", str(sig), str(cond), "-o", str(tmp_path / "out" / "my_tire"), "--no-progress"])
    assert status == 0
    back = load_dataset(tmp_path / "out" / "my_tire.npz")
    np.testing.assert_array_equal(back.values, tire.values)
    assert "wrote" in capsys.readouterr().out


def test_import_command_prints_notes(tmp_path: Path, frames: Frames, capsys) -> None:
    sig, cond = write(tmp_path, frames[0], frames[1].drop(columns="friction"))
    assert cli.main(["import", str(sig), str(cond), "-o", str(tmp_path / "x.npz"), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "placement import: note:" in err and "friction = 0.8" in err


def test_import_command_bad_input_exits_2_and_writes_nothing(tmp_path: Path, frames: Frames, capsys) -> None:
    mutate, _ = MISTAKES["load in kN"]
    sig, cond = write(tmp_path, *mutate(*(f.copy() for f in frames)))
    out = tmp_path / "out"
    out.mkdir()
    assert cli.main(["import", str(sig), str(cond), "-o", str(out / "my_tire.npz")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("placement import: error: ") and "load_N looks like kN" in err and "\n" not in err
    assert list(out.iterdir()) == []


def test_import_command_unwritable_output_exits_2(tmp_path: Path, frames: Frames, capsys) -> None:
    sig, cond = write(tmp_path, *frames)
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert cli.main(["import", str(sig), str(cond), "-o", str(blocker / "my_tire.npz"), "--no-progress"]) == 2
    assert "cannot write the dataset" in capsys.readouterr().err


def test_placement_script_dispatches_import(tmp_path: Path, frames: Frames) -> None:
    sig, cond = write(tmp_path, *frames)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1]) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    run = "import sys; from placement.run import console; sys.argv[0] = 'placement'; console()"
    done = subprocess.run(
        [sys.executable, "-c", run, "import", str(sig), str(cond), "-o", str(tmp_path / "a.npz"), "--no-progress"],
        capture_output=True, text=True, env=env, timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "a.npz").is_file()
    bad = subprocess.run([sys.executable, "-m", "placement.cli", "import", str(tmp_path / "nope.csv"), str(cond), "-o", str(tmp_path / "b.npz")],
                         capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 2 and bad.stderr.strip() == f"placement import: error: {tmp_path / 'nope.csv'}: no such file"
    assert not (tmp_path / "b.npz").exists()


# ------------------------------------------- messages that point the right way (issue 22)
def import_fails(tmp_path: Path, sig: Path, cond: Path, capsys) -> str:
    """Run ``placement import`` as a user does; it must exit 2 with one line on stderr and write nothing."""
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    capsys.readouterr()
    assert cli.main(["import", str(sig), str(cond), "-o", str(out / "my_tire.npz"), "--no-progress"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err.startswith("placement import: error: ") and "\n" not in err, err
    assert len(err) < 400, err
    assert list(out.iterdir()) == [] and captured.out == ""
    return err


def test_import_names_the_condition_whose_angles_differ_and_the_real_grid(tmp_path: Path, tire: Signals, frames: Frames, capsys) -> None:
    sig, cond = frames
    shifted = sig.assign(angle_deg=np.where(sig["condition"] == 5, sig["angle_deg"] + 1e-9, sig["angle_deg"]))
    err = import_fails(tmp_path, *write(tmp_path, shifted, cond), capsys)
    n = tire.n_samples
    assert "signals.csv: condition 5's angles differ from condition 0's by up to 1e-9° at angle index " in err
    assert f"of the {n}-angle grid" in err and f"{2 * n}-angle" not in err
    assert "same rounding" in err


def test_import_names_one_channel_off_the_grid(tmp_path: Path, frames: Frames, capsys) -> None:
    sig, cond = frames
    one = (sig["condition"] == 7) & (sig["position"] == "crown") & (sig["response"] == "LE2")
    err = import_fails(tmp_path, *write(tmp_path, sig.assign(angle_deg=sig["angle_deg"].where(~one, sig["angle_deg"] + 0.25)), cond), capsys)
    assert "condition 7's crown LE2 angles differ from the other channels' (condition 0's grid) by up to 0.25°" in err


def test_import_names_the_missing_angle_of_a_channel(tmp_path: Path, tire: Signals, frames: Frames, capsys) -> None:
    sig, cond = frames
    gap = (sig["condition"] == 4) & (sig["position"] == "shoulder_r") & (sig["response"] == "U1") & (sig["angle_deg"] == 0)
    err = import_fails(tmp_path, *write(tmp_path, sig[~gap], cond), capsys)
    n = tire.n_samples
    assert f"condition 4, shoulder_r U1 has {n - 1} of the {n} angles of the grid (missing 0.0°)" in err


def test_import_names_a_missing_channel(tmp_path: Path, frames: Frames, capsys) -> None:
    sig, cond = frames
    err = import_fails(tmp_path, *write(tmp_path, sig[~((sig["condition"] == 9) & (sig["response"] == "A3"))], cond), capsys)
    assert "condition 9 has no rows for rim_l A3; every condition needs every channel of the file (7 positions × 9 responses" in err


@pytest.mark.parametrize("which", ["signals", "conditions"])
@pytest.mark.parametrize("sep, name", [(";", "semicolon"), ("\t", "tab")])
def test_import_says_the_file_has_another_separator(tmp_path: Path, frames: Frames, capsys, which: str, sep: str, name: str) -> None:
    sig_path, cond_path = write(tmp_path, *frames)
    path = sig_path if which == "signals" else cond_path
    pd.read_csv(path).to_csv(path, index=False, sep=sep, decimal=",")  # a spreadsheet in a comma-decimal locale
    err = import_fails(tmp_path, sig_path, cond_path, capsys)
    assert f"{path}: looks {name}-separated" in err
    assert "export it with commas between columns and decimal points in numbers" in err
    assert "characters)" in err or which == "signals"  # the long header is cut short


def test_import_says_a_comma_separated_file_has_decimal_commas(tmp_path: Path, frames: Frames, capsys) -> None:
    sig_path, cond_path = write(tmp_path, *frames)
    text = sig_path.read_text().splitlines()
    rows = [text[0]] + [",".join(line.split(",")[:4] + [line.split(",")[4].replace(".", ",")]) for line in text[1:]]
    sig_path.write_text("\n".join(rows) + "\n")
    err = import_fails(tmp_path, sig_path, cond_path, capsys)
    assert f"{sig_path}: data row " in err and "fields for 5 columns: decimal commas?" in err and "decimal points" in err


def test_import_says_a_quoted_decimal_comma_is_one(tmp_path: Path, frames: Frames, capsys) -> None:
    sig, cond = frames
    sig_path, cond_path = write(tmp_path, sig, cond)
    sig.to_csv(sig_path, index=False, decimal=",", float_format="%.6f")  # pandas quotes "1187,300000"
    err = import_fails(tmp_path, sig_path, cond_path, capsys)
    assert "column 'angle_deg' is '-180,000000' at data row 1, a decimal comma; export it with commas" in err


def test_import_cuts_a_long_unknown_column_name_short(tmp_path: Path, frames: Frames, capsys) -> None:
    sig, cond = frames
    long_name = "slip ratio as exported by the post-processor, dimensionless " * 8
    err = import_fails(tmp_path, *write(tmp_path, sig, cond.rename(columns={"slip_ratio": long_name})), capsys)
    assert "conditions.csv: unknown column 'slip ratio as exported by the post-proce'… (480 characters); " in err, err
