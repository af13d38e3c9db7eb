"""Your own tire, end to end: the runs a study needs, made, exported, imported and studied.

The embedded model plays the user's FE solver: the tables ``placement design``
writes are "run" by it, exported in the documented long format, imported with
``read_long_csv`` and studied with ``sensitivity: {source: dataset}`` and
``data: {source: dataset}``.  The study must reproduce the model-source study
exactly: the same indices, the same sensitivity map, the same trial scores.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from placement.cli import main as cli_main
from placement.config import load_config, parse_config
from placement.data import load_dataset, read_long_csv
from placement.errors import ConfigError, DataError, PlacementWarning
from placement.names import CONDITION_COLUMNS
from placement.pipeline import run_study
from placement.run import main as run_main
from placement.runs import RUN_FILES, mdrm_runs_table, training_runs_table, write_run_tables
from placement.sensitivity import design, match_design_runs
from placement.tire import TireModel

N_SAMPLES = 256

STUDY = {
    "name": "roundtrip",
    "seed": 3,
    # The embedded model stands in for the user's FE solver, which runs the one nominal tire
    # it is given: the model study must simulate that tire too for the two to agree exactly.
    "data": {"source": "model", "design": {"name": "extended", "n": 40}, "n_samples": N_SAMPLES, "tires": "nominal"},
    "sensitivity": {
        "inputs": {
            "slip_ratio": {"distribution": "uniform", "low": 0.0, "high": 0.1},
            "slip_angle_deg": {"distribution": "uniform", "low": 0.0, "high": 8.0},
            "load_N": {"distribution": "uniform", "low": 3000.0, "high": 6000.0},
        },
        "n_nodes": 3,
        "driving_inputs": {"Fx": ["slip_ratio", "load_N"], "Fy": ["slip_angle_deg", "load_N"]},
    },
    "space": {"positions": ["sidewall_l", "crown", "sidewall_r"], "types": ["accelerometer", "strain_gauge"], "max_count": 1},
    "evaluation": {"n_bootstrap": 200},
    "search": {"n_trials": 8, "n_sparse": 2, "storage": "memory"},
    "baselines": {"one": {"crown": ["A1"]}},
    "report": {"figures": False},
}


def _fe_export(conditions_csv: Path, folder: Path, stem: str) -> Path:
    """Run the listed conditions on the "FE model", export them in the long format, import, save."""
    table = pd.read_csv(conditions_csv)
    signals = TireModel().simulate(table.loc[:, list(CONDITION_COLUMNS)], n_samples=N_SAMPLES)
    sig_csv, cond_csv = folder / f"{stem}_signals.csv", folder / f"{stem}_conditions.csv"
    signals.to_long_csv(sig_csv, cond_csv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        imported = read_long_csv(sig_csv, cond_csv, progress=False)
    return imported.save(folder / f"{stem}.npz")


def _run(raw: dict, out: Path):
    config = parse_config({**raw, "report": {**raw["report"], "out": str(out)}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        return run_study(config, progress=False)


@pytest.fixture(scope="module")
def roundtrip(tmp_path_factory):
    root = tmp_path_factory.mktemp("roundtrip")
    config = parse_config({**STUDY, "report": {"out": str(root / "model"), "figures": False}})
    runs = root / "runs"
    write_run_tables(config, runs)
    mdrm = _fe_export(runs / "mdrm_runs.csv", root, "mdrm")
    train = _fe_export(runs / "training_runs.csv", root, "train")
    model = _run(STUDY, root / "model")
    user = {
        **STUDY,
        "data": {"source": "dataset", "path": str(train), "n_samples": N_SAMPLES},
        "sensitivity": {**STUDY["sensitivity"], "source": "dataset", "path": str(mdrm)},
    }
    own = _run(user, root / "own")
    return root, model, own


def test_run_tables_list_the_design_nodes_and_the_training_design():
    config = parse_config(STUDY)
    mdrm = mdrm_runs_table(config)
    assert len(mdrm) == 1 + 3 * (3 - 1)  # 1 + Σ (m_i − 1)
    assert list(mdrm.columns[:3]) == ["run", "line", "node"] and mdrm.loc[0, "line"] == "centre"
    d = design(config.distributions(), n_nodes=3)
    np.testing.assert_array_equal(mdrm.loc[:, list(CONDITION_COLUMNS)].to_numpy(), d.conditions.loc[:, list(CONDITION_COLUMNS)].to_numpy())
    assert (mdrm["line"] == "load_N").sum() == 2
    train = training_runs_table(config)
    assert len(train) == 40 and list(train["condition"]) == list(range(40))


def test_written_tables_round_trip_exactly(tmp_path):
    config = parse_config(STUDY)
    paths = write_run_tables(config, tmp_path)
    assert [p.name for p in paths] == list(RUN_FILES)
    back = pd.read_csv(tmp_path / "mdrm_runs.csv")
    pd.testing.assert_frame_equal(back, mdrm_runs_table(config), check_dtype=False)
    template = pd.read_csv(tmp_path / "long_format_template.csv")
    assert list(template.columns) == ["condition", "position", "response", "angle_deg", "value"]


def test_own_runs_reproduce_the_model_study_exactly(roundtrip):
    root, model, own = roundtrip
    a = pd.read_csv(root / "model" / "sensitivity.csv")
    b = pd.read_csv(root / "own" / "sensitivity.csv")
    pd.testing.assert_frame_equal(a, b)
    cols = ["config_key", "cost", "mre", "mre_Fx", "mre_Fy", "mre_validation", "mre_validation_lo", "mre_validation_hi"]
    pd.testing.assert_frame_equal(model.trials[cols], own.trials[cols])
    assert len(model.trials) == 8


def test_summary_says_whose_indices(roundtrip):
    root, _, _ = roundtrip
    own = (root / "own" / "summary.md").read_text()
    assert "MDRM runs from your dataset mdrm.npz" in own
    assert "come from the embedded tire model, not your tire" not in own
    model = (root / "model" / "summary.md").read_text()
    assert "MDRM runs of the embedded tire model" in model


def test_dataset_study_must_say_whose_indices(roundtrip):
    root, _, _ = roundtrip
    raw = {**STUDY, "data": {"source": "dataset", "path": str(root / "train.npz"), "n_samples": N_SAMPLES}}
    with pytest.raises(ConfigError, match="sensitivity.source"):
        parse_config(raw)
    # explicit embedded-model indices are allowed, and the summary says so plainly
    explicit = {**raw, "sensitivity": {**STUDY["sensitivity"], "source": "model"}}
    result = _run(explicit, root / "explicit")
    text = (result.out_dir / "summary.md").read_text()
    assert "come from the embedded tire model, not your tire" in text


def test_missing_or_off_node_run_is_named(roundtrip):
    root, _, _ = roundtrip
    runs = load_dataset(root / "mdrm.npz")
    d = design(parse_config(STUDY).distributions(), n_nodes=3)
    # any order is fine
    shuffled = runs.subset(np.arange(len(runs))[::-1])
    assert np.array_equal(match_design_runs(shuffled, d).conditions.to_numpy(), runs.conditions.to_numpy())
    # a run missing
    with pytest.raises(DataError, match=r"MDRM run 3 .* is missing: the nearest row .* \(tolerance"):
        match_design_runs(runs.subset([0, 1, 2, 4, 5, 6]), d, source="mine.npz")
    # a run off its node (load 40 N away; tolerance 0.1 % of the 2,321 N node spread)
    conds = runs.conditions.copy()
    conds.loc[5, "load_N"] += 40.0
    import dataclasses

    off = dataclasses.replace(runs, conditions=conds)
    with pytest.raises(DataError, match=r"mine.npz: MDRM run 5 .*load_N=.* off by 40 \(tolerance 2.32\)"):
        match_design_runs(off, d, source="mine.npz")
    # rounded to six significant digits still matches
    rounded = dataclasses.replace(runs, conditions=runs.conditions.map(lambda v: float(f"{v:.6g}")))
    match_design_runs(rounded, d)


def test_design_command_writes_the_tables(tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text(yaml.safe_dump({**STUDY, "report": {"out": str(tmp_path / "res"), "figures": False}}))
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli_main(["design", str(study), "-o", str(tmp_path / "made")]) == 0
    assert "7 MDRM runs" in out.getvalue() and "40 training runs" in out.getvalue()
    assert sorted(p.name for p in (tmp_path / "made").iterdir()) == sorted(RUN_FILES)
    # the same through the study runner, into the results folder
    with contextlib.redirect_stdout(io.StringIO()):
        assert run_main([str(study), "--design-only"]) == 0
    assert (tmp_path / "res" / "runs" / "mdrm_runs.csv").is_file()
    assert load_config(study).name == "roundtrip"


def test_oracle_windows_need_the_true_contact_length(tmp_path):
    signals = TireModel().simulate(pd.DataFrame([{c: v for c, v in zip(CONDITION_COLUMNS, (0.02, 1.0, 4000.0, 0.24, 60.0, 0.8))}] * 6), n_samples=128)
    import dataclasses

    derived = signals.derived.copy()
    derived["contact_half_length_m"] = np.nan
    path = dataclasses.replace(signals, derived=derived).save(tmp_path / "no_lengths.npz")
    raw = {
        "name": "oracle_on_export",
        "data": {"source": "dataset", "path": str(path)},
        "sensitivity": {"source": "model", "selection": "none"},
        "features": {"windows": "oracle"},
        "space": {"positions": ["crown"], "types": ["accelerometer"]},
        "baselines": {"one": {"crown": ["A1"]}},
    }
    with pytest.raises(ConfigError, match=r"^features.windows: oracle needs the true contact length"):
        parse_config(raw)
    parse_config({**raw, "features": {"windows": "estimated"}})


def test_import_notes_what_missing_optional_columns_change(tmp_path):
    signals = TireModel().simulate(pd.DataFrame([{c: v for c, v in zip(CONDITION_COLUMNS, (0.02, 1.0, 4000.0, 0.24, 60.0, 0.8))}] * 3), n_samples=128)
    sig_csv, cond_csv = tmp_path / "s.csv", tmp_path / "c.csv"
    signals.to_long_csv(sig_csv, cond_csv)
    table = pd.read_csv(cond_csv).drop(columns=["contact_half_length_m", "deflection_m", "rolling_radius_m", "spin_rad_s"])
    table.to_csv(cond_csv, index=False)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert cli_main(["import", str(sig_csv), str(cond_csv), "-o", str(tmp_path / "d.npz"), "--no-progress"]) == 0
    text = err.getvalue()
    assert "no spin_rad_s: the wheel spin is taken from speed_kmh and slip_ratio" in text
    assert "no contact_half_length_m: not needed" in text
