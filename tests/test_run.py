"""End to end: ``python -m placement.run studies/tiny.yaml`` on the real model, evaluator and reports."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from placement import pipeline
from placement.run import main

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "studies" / "tiny.yaml"


def dominated(points: np.ndarray) -> np.ndarray:
    """Brute force: row i is dominated when some row is <= everywhere and < somewhere."""
    le = (points[None, :, :] <= points[:, None, :]).all(axis=2)
    lt = (points[None, :, :] < points[:, None, :]).any(axis=2)
    return (le & lt).any(axis=1)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> tuple[Path, int, str]:
    out = tmp_path_factory.mktemp("tiny") / "out"
    import contextlib
    import io

    err = io.StringIO()
    stdout = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(stdout):
        status = main([str(TINY), "--out", str(out), "--no-progress"])
    return out, status, stdout.getvalue() + err.getvalue()


def test_every_output_file_is_written(tiny_run) -> None:
    out, status, text = tiny_run
    assert status == 0, text
    for pattern in pipeline.REPORT_FILES:
        hits = list(out.glob(pattern))
        assert hits, f"{pattern} missing in {sorted(p.name for p in out.rglob('*'))}"
        for h in hits:
            assert h.stat().st_size > 0
    for png in out.glob("figures/*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "study.journal").is_file()
    assert not list(out.glob(".report-*")), "temporary report folder left behind"
    # the terminal shows the front and the dashboard command
    assert "Pareto front of tiny" in text and f"optuna-dashboard {out.resolve()}/study.journal" in text


def test_trials_csv_has_every_trial_with_readable_columns(tiny_run) -> None:
    out, _, _ = tiny_run
    trials = pd.read_csv(out / "trials.csv")
    assert list(trials["number"]) == list(range(12))
    for col in ("number", "state", "cost", "mre", "mre_Fx", "mre_Fy", "nrmse_Fx", "nrmse_Fy", "feasible", "duplicate_of", "config_key", "description", "n_features_Fx", "n_features_Fy"):
        assert col in trials.columns
    done = trials[trials.state == "COMPLETE"]
    assert np.allclose(done["mre"], (done["mre_Fx"] + done["mre_Fy"]) / 2, rtol=1e-5)
    # the sensor space is 3 positions × {accelerometer, displacement}
    for key in trials["config_key"]:
        for part in key.split("|"):
            position, sensor = part.split(":")[:2]
            assert position in {"sidewall_l", "crown", "sidewall_r"} and sensor in {"accelerometer", "displacement"}


def test_pareto_csv_is_exactly_the_non_dominated_feasible_subset(tiny_run) -> None:
    out, _, _ = tiny_run
    trials = pd.read_csv(out / "trials.csv")
    pareto = pd.read_csv(out / "pareto.csv")
    ok = trials[(trials.state == "COMPLETE") & trials.feasible.astype(bool)].sort_values("number").drop_duplicates("config_key")
    mask = ~dominated(ok[["cost", "mre"]].to_numpy())
    expected = ok[mask].sort_values(["cost", "mre"])
    assert list(pareto["config_key"]) == list(expected["config_key"])
    assert np.allclose(pareto[["cost", "mre"]].to_numpy(), expected[["cost", "mre"]].to_numpy())
    assert pareto["config_key"].is_unique and pareto["cost"].is_monotonic_increasing
    assert all(";" in d or "×" in d for d in pareto["description"])


def test_baselines_csv_has_the_papers_three_models(tiny_run) -> None:
    out, _, _ = tiny_run
    base = pd.read_csv(out / "baselines.csv").set_index("name")
    assert list(base.index) == ["paper_model_1", "paper_model_2", "paper_model_3"]
    assert base.loc["paper_model_3", "description"] == (
        "sidewall_l: displacement [U3] ×1; crown: displacement [U2] ×1; sidewall_r: accelerometer [A1, A3] ×1"
    )
    assert list(base["paper_model"]) == ["Model 1", "Model 2", "Model 3"]
    assert base.loc["paper_model_3", "paper_mre_Fx_pct"] == pytest.approx(1.42)
    trials = pd.read_csv(out / "trials.csv")
    # evaluated as the first three trials, with the same numbers as in trials.csv
    assert list(base["number"]) == [0, 1, 2]
    assert np.allclose(base["mre"].to_numpy(), trials.loc[:2, "mre"].to_numpy())
    assert base["dominated_by_front"].dtype == bool
    pareto = pd.read_csv(out / "pareto.csv")
    for name, b in base.iterrows():
        if b["dominated_by_front"]:
            hit = pareto[pareto.config_key == b["dominated_by_key"]].iloc[0]
            # the verdict is on validated errors (the study holds a validation block)
            assert b["dominance_basis"] == "validated"
            assert hit["cost"] <= b["cost"] and hit["mre_validation"] <= b["mre_validation"]


def test_summary_and_sensitivity(tiny_run) -> None:
    out, _, _ = tiny_run
    md = (out / "summary.md").read_text()
    for heading in ("## Best configuration per budget", "## Where the baselines stand", "## What the next euro buys", "## Runtime", "## Diagnostics"):
        assert heading in md
    assert f"optuna-dashboard {out.resolve()}/study.journal" in md
    sens = pd.read_csv(out / "sensitivity.csv")
    assert {"position", "sub_area", "response", "input", "S"} <= set(sens.columns)
    assert set(sens["input"]) == {"slip_ratio", "slip_angle_deg"}
    as_run = yaml.safe_load((out / "study.yaml").read_text())
    assert as_run["name"] == "tiny" and as_run["search"]["n_trials"] == 12


def test_resume_adds_trials_without_losing_or_repeating_any(tiny_run, tmp_path: Path, capsys) -> None:
    src, _, _ = tiny_run
    out = tmp_path / "out"
    shutil.copytree(src, out)
    before = pd.read_csv(out / "trials.csv")
    assert main([str(TINY), "--out", str(out), "--n-trials", "16", "--no-progress", "--quiet"]) == 0
    after = pd.read_csv(out / "trials.csv")
    assert list(after["number"]) == list(range(16))
    cols = ["number", "state", "cost", "mre", "config_key", "duplicate_of"]
    pd.testing.assert_frame_equal(after.loc[:11, cols], before[cols])
    # no configuration evaluated twice: every repeat points at the first trial of its key
    firsts = after[after["duplicate_of"].isna()]
    assert firsts["config_key"].is_unique
    for _, r in after[after["duplicate_of"].notna()].iterrows():
        first = after.loc[int(r["duplicate_of"])]
        assert first["config_key"] == r["config_key"] and np.isnan(first["duplicate_of"])
    # baselines were not enqueued again
    assert (after["enqueued_as"].fillna("").str.startswith("paper_model")).sum() == 3
    # rerunning with the same count adds nothing
    assert main([str(TINY), "--out", str(out), "--n-trials", "16", "--no-progress", "--quiet"]) == 0
    assert len(pd.read_csv(out / "trials.csv")) == 16


def test_resumed_repeat_of_a_baseline_is_not_marked_as_that_baseline(tmp_path: Path) -> None:
    """A sampler repeat of a baseline in a resumed study is a duplicate, not the baseline."""
    import optuna

    out = tmp_path / "out"
    assert main([str(TINY), "--out", str(out), "--n-trials", "3", "--no-progress", "--quiet"]) == 0
    journal = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / "study.journal")))
    study = optuna.load_study(study_name="tiny", storage=journal)
    first = study.trials[0]
    assert first.user_attrs["enqueued_as"] == "paper_model_1"
    # The same parameters again, as a sampler repeat would propose them (queued after the
    # sparse layouts still waiting), then resume until it has run.
    study.enqueue_trial(dict(first.params), skip_if_exists=False)
    number = study.trials[-1].number
    del study
    assert main([str(TINY), "--out", str(out), "--n-trials", str(number + 1), "--no-progress", "--quiet"]) == 0
    trials = pd.read_csv(out / "trials.csv")
    repeat = trials.loc[number]
    assert repeat["config_key"] == trials.loc[0, "config_key"] and repeat["duplicate_of"] == 0
    assert pd.isna(repeat["enqueued_as"])
    marked = trials["enqueued_as"].dropna()
    assert marked.is_unique and list(marked[marked.str.startswith("paper_model")]) == ["paper_model_1", "paper_model_2", "paper_model_3"]


def test_fresh_starts_over(tiny_run, tmp_path: Path) -> None:
    src, _, _ = tiny_run
    out = tmp_path / "out"
    shutil.copytree(src, out)
    assert main([str(TINY), "--out", str(out), "--n-trials", "5", "--fresh", "--no-progress", "--quiet"]) == 0
    assert len(pd.read_csv(out / "trials.csv")) == 5


def test_a_failed_report_leaves_nothing_half_written(tmp_path: Path, monkeypatch, capsys) -> None:
    import placement.report.summary as summary

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(summary, "write_summary", boom)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="disk full"):
        main([str(TINY), "--out", str(out), "--n-trials", "3", "--no-progress", "--quiet", "--storage", "memory"])
    assert sorted(p.name for p in out.iterdir()) == [".placement"]  # the folder's marker; no tables, no temporary folder


def test_interrupt_exits_130_with_a_resume_note(tmp_path: Path, monkeypatch, capsys) -> None:
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "run_study", interrupted)
    assert main([str(TINY), "--out", str(tmp_path / "o")]) == 130
    assert "run the same command again to resume" in capsys.readouterr().err


def test_console_script_and_module_entry_point(tmp_path: Path) -> None:
    # a user error through a real subprocess: exit status 2, one line, nothing written
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nsearch: {trails: 3}\n")
    proc = subprocess.run(
        [sys.executable, "-m", "placement.run", str(bad), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == "placement: error: search: unknown key 'trails'; did you mean 'n_trials'?"
    assert not (tmp_path / "o").exists()
    from placement.run import console

    with pytest.raises(SystemExit) as info:
        sys_argv = sys.argv
        try:
            sys.argv = ["placement", str(bad)]
            console()
        finally:
            sys.argv = sys_argv
    assert info.value.code == 2


def test_bad_storage_url_is_one_line_and_leaves_no_folder(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    status = main([str(TINY), "--out", str(out), "--storage", "nosuchdb://host/x", "--no-progress", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.strip().startswith("placement: error: --storage") and "nosuchdb://host/x" in err and "cannot open" in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()
