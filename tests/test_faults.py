"""Faults and misuse, round 3 (issue 22), through the command line where a user meets them.

A killed or terminated launcher takes its workers with it; a storage that cannot
be read, reached or written is one line before any data is simulated; a results
folder holds one study; the final table survives a terminal that cannot show €.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import optuna
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import tiny_spec, write_study

from placement.errors import ConfigError
from placement.storage import StorageSpec, check_storage, load_check, resolve

ROOT = Path(__file__).resolve().parents[1]


def env(**extra: str) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), **extra}


def run_cli(*args: str, cwd: Path, timeout: float = 300, **extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "placement.run", *args], cwd=cwd, env=env(**extra), capture_output=True, text=True, timeout=timeout)


def one_line(proc: subprocess.CompletedProcess[str], status: int = 2) -> str:
    assert proc.returncode == status, proc.stderr[-3000:]
    lines = [line for line in proc.stderr.strip().splitlines() if line.startswith("placement: error:")]
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr[-3000:]
    return lines[0]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def children(pid: int) -> set[int]:
    """Live child processes of ``pid`` (Linux /proc)."""
    out: set[int] = set()
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/children") as f:
                out.update(int(c) for c in f.read().split())
    except OSError:
        pass
    return out


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/status") as f:
            return "zombie" not in f.read().lower()
    except OSError:
        return False


def worker_pids(parent: int, *, at_least: int, timeout: float = 120) -> set[int]:
    """The children of ``parent`` once there are ``at_least`` (the workers: figures are off, the features' pool is gone)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = children(parent)
        if len(found) >= at_least:
            return found
        time.sleep(0.2)
    raise AssertionError(f"no {at_least} workers of {parent} in {timeout} s")


# ---------------------------------------------------------------- 3. parent death


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads worker PIDs from /proc")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_die_with_their_parent(tmp_path: Path, sig: signal.Signals) -> None:
    study = write_study(tmp_path, tiny_spec(search={"n_trials": 12, "n_sparse": 3}))
    proc = subprocess.Popen(
        [sys.executable, "-m", "placement.run", str(study), "--out", str(tmp_path / "r"), "--workers", "2", "--no-progress"],
        cwd=tmp_path,
        env=env(PLACEMENT_TEST_TRIAL_DELAY_S="1"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # The features' pool is gone once the journal exists; then the children are the two workers.
        journal = tmp_path / "r" / "study.journal"
        deadline = time.monotonic() + 120
        while not (journal.exists() and len(children(proc.pid)) >= 2) and time.monotonic() < deadline:
            time.sleep(0.2)
        workers = worker_pids(proc.pid, at_least=2)
        proc.send_signal(sig)
        _out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    deadline = time.monotonic() + 15
    while any(alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [w for w in workers if alive(w)], f"workers outlived their parent: {workers}"
    assert "Traceback" not in err, err[-3000:]
    if sig == signal.SIGTERM:
        assert proc.returncode == 143, err[-2000:]
        assert "terminated (SIGTERM)" in err and "run the same command again" in err
    else:
        # The killed workers' trials are failed and retried by the rerun; the headline counts finished trials only.
        again = run_cli(str(study), "--out", str(tmp_path / "r"), "--workers", "2", "--no-progress", cwd=tmp_path)
        assert again.returncode == 0, again.stderr[-2000:]
        assert "12 trials," in again.stdout, again.stdout
        assert len(pd.read_csv(tmp_path / "r" / "trials.csv")) >= 12


def test_sigterm_stops_like_ctrl_c_and_the_same_command_resumes(tmp_path: Path) -> None:
    study = write_study(tmp_path, tiny_spec(search={"n_trials": 8, "n_sparse": 3}))
    argv = [sys.executable, "-m", "placement.run", str(study), "--out", str(tmp_path / "r"), "--no-progress"]
    proc = subprocess.Popen(argv, cwd=tmp_path, env=env(PLACEMENT_TEST_TRIAL_DELAY_S="0.5"), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    journal = tmp_path / "r" / "study.journal"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists():
            storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
            if optuna.get_all_study_names(storage):
                done = optuna.load_study(study_name="tiny", storage=storage).get_trials(states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL))
                if len(done) >= 3:
                    break
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err[-2000:]
    assert err.strip().splitlines()[-1].startswith("placement: terminated (SIGTERM)") and "Traceback" not in err
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
    kept = {t.number: t.params for t in optuna.load_study(study_name="tiny", storage=storage).get_trials() if t.state.is_finished() and t.user_attrs}
    assert 0 < len(kept) < 8
    again = run_cli(str(study), "--out", str(tmp_path / "r"), "--no-progress", "--quiet", cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    trials = pd.read_csv(tmp_path / "r" / "trials.csv")
    counted = trials[trials["state"].isin(["COMPLETE", "FAIL"])]
    assert len(set(counted["number"])) == len(counted)
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
    after = {t.number: t.params for t in optuna.load_study(study_name="tiny", storage=storage).get_trials()}
    assert all(after[n] == p for n, p in kept.items()), "a trial finished before SIGTERM changed on resume"


# ----------------------------------------------------------- 2. corrupt storage


def test_a_journal_of_random_bytes_is_one_line_and_fresh_moves_it_aside(tmp_path: Path) -> None:
    out = tmp_path / "r"
    out.mkdir()
    junk = os.urandom(4096)
    (out / "study.journal").write_bytes(junk)
    study = write_study(tmp_path, tiny_spec(search={"n_trials": 4, "n_sparse": 1}))
    proc = run_cli(str(study), "--out", str(out), "--no-progress", cwd=tmp_path)
    line = one_line(proc)
    assert str(out / "study.journal") in line and "--fresh" in line
    assert sorted(p.name for p in out.iterdir()) == ["study.journal"] and (out / "study.journal").read_bytes() == junk
    proc = run_cli(str(study), "--out", str(out), "--no-progress", "--fresh", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    aside = [p for p in out.iterdir() if p.name.startswith("study.journal.corrupt-")]
    assert len(aside) == 1 and aside[0].read_bytes() == junk
    assert str(aside[0]) in proc.stderr
    assert (out / "trials.csv").exists()


def test_a_sqlite_file_that_is_not_a_database_is_one_line(tmp_path: Path) -> None:
    db = tmp_path / "study.db"
    db.write_text("not a database\n")
    study = write_study(tmp_path, tiny_spec())
    line = one_line(run_cli(str(study), "--out", str(tmp_path / "r"), "--storage", f"sqlite:///{db}", "--no-progress", cwd=tmp_path, timeout=60))
    assert str(db) in line and "not a SQLite database" in line
    assert not (tmp_path / "r").exists()


def _journal_spec(path: Path) -> StorageSpec:
    return StorageSpec("journal", str(path), str(path), path)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=2000))
def test_the_storage_loader_loads_or_raises_one_line_for_any_bytes(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "study.journal"
    path.write_bytes(data)
    try:
        load_check(_journal_spec(path))
    except ConfigError as exc:
        assert "\n" not in str(exc) and str(path) in str(exc)


_json = st.recursive(st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=10), lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=10), c, max_size=4), max_leaves=10)
_record = st.fixed_dictionaries({"op_code": st.integers(-2, 20)}, optional={"worker_id": st.text(max_size=8), "study_id": st.integers(-1, 3), "trial_id": st.integers(-1, 3), "study_name": st.text(max_size=5), "directions": st.lists(st.integers(0, 3), max_size=2), "datetime_start": st.text(max_size=5), "user_attr": st.dictionaries(st.text(max_size=4), _json, max_size=2), "state": st.integers(-1, 6), "value": _json})


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(lines=st.lists(st.one_of(_record, _json), max_size=8))
def test_the_storage_loader_loads_or_raises_one_line_for_any_json_lines(tmp_path: Path, lines: list) -> None:
    path = tmp_path / "study.journal"
    path.write_text("".join(json.dumps(x) + "\n" for x in lines))
    spec = _journal_spec(path)
    try:
        load_check(spec)
    except ConfigError as exc:
        assert "\n" not in str(exc) and str(path) in str(exc)
    else:
        optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(path)))  # what loads, optuna loads


def test_a_torn_journal_tail_is_kept_and_said(tmp_path: Path) -> None:
    path = tmp_path / "study.journal"
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(path)))
    optuna.create_study(storage=storage, study_name="s").optimize(lambda t: t.suggest_float("x", 0, 1), n_trials=2)
    whole = path.read_bytes()
    path.write_bytes(whole + b'{"op_code": 4, "worker_id": "x", "study_')
    notes = check_storage(_journal_spec(path))
    assert len(notes) == 1 and "dropped" in notes[0]
    assert path.read_bytes() == whole
    torn = [p for p in tmp_path.iterdir() if p.name.startswith("study.journal.torn-")]
    assert len(torn) == 1 and torn[0].read_bytes() == b'{"op_code": 4, "worker_id": "x", "study_' and str(torn[0]) in notes[0]


# --------------------------------------------------- 5. storage checks before work


@pytest.mark.parametrize("kind", ["folder", "under_a_file"])
def test_a_storage_placement_cannot_write_is_refused_before_the_simulation(tmp_path: Path, kind: str) -> None:
    (tmp_path / "dir").mkdir()
    (tmp_path / "file").write_text("x")
    target = tmp_path / "dir" if kind == "folder" else tmp_path / "file" / "study.db"
    study = write_study(tmp_path, tiny_spec())
    proc = run_cli(str(study), "--out", str(tmp_path / "r"), "--storage", f"sqlite:///{target}", "--no-progress", cwd=tmp_path, timeout=60)
    line = one_line(proc)
    assert "--storage" in line and ("is a folder" in line or "is a file" in line)
    assert "data:" not in proc.stderr  # before the simulation
    assert not (tmp_path / "r").exists()


def test_a_read_only_database_is_refused_before_the_simulation() -> None:
    """As an unprivileged user (root ignores permissions): the check is ``os.access``."""
    import shutil
    import tempfile

    tmp_path = Path(tempfile.mkdtemp(prefix="placement-ro-", dir="/tmp"))
    try:
        _read_only_database(tmp_path)
    finally:
        shutil.rmtree(tmp_path, ignore_errors=True)


def _read_only_database(tmp_path: Path) -> None:
    tmp_path.chmod(0o777)
    db = tmp_path / "study.db"
    optuna.create_study(storage=f"sqlite:///{db}", study_name="other")
    db.chmod(0o444)
    # The check the CLI runs first (the order is tested above); as an unprivileged user.
    code = (
        "import os, sys, sqlite3, json\n"
        "from pathlib import Path\n"
        "from placement.storage import StorageSpec, check_storage\n"
        "from placement.errors import ConfigError\n"
        "try:\n    os.setgid(65534); os.setuid(65534)\n"
        "except PermissionError:\n    sys.exit(77)\n"
        f"db = Path({str(db)!r})\n"
        "try:\n    check_storage(StorageSpec('sqlite', f'sqlite:///{db}', f'sqlite:///{db}', db))\n"
        "except ConfigError as exc:\n    print(exc); sys.exit(2)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd="/", env=env(), capture_output=True, text=True, timeout=120)
    if proc.returncode == 77:
        pytest.skip("cannot drop privileges here (not root)")
    assert proc.returncode == 2, proc.stderr
    assert "read-only" in proc.stdout and str(db) in proc.stdout


def test_a_stored_study_of_other_settings_is_refused_before_the_simulation(tmp_path: Path) -> None:
    study = write_study(tmp_path, tiny_spec(search={"n_trials": 3, "n_sparse": 1}))
    assert run_cli(str(study), "--out", str(tmp_path / "r"), "--no-progress", "--quiet", cwd=tmp_path).returncode == 0
    before = snapshot(tmp_path / "r")
    proc = run_cli(str(study), "--out", str(tmp_path / "r"), "--no-progress", "--seed", "5", cwd=tmp_path, timeout=60)
    line = one_line(proc)
    assert "different settings" in line and "--fresh" in line
    assert "data:" not in proc.stderr
    assert snapshot(tmp_path / "r") == before


def test_a_rerun_while_the_study_runs_names_the_live_pids(tmp_path: Path) -> None:
    out = tmp_path / "r"
    spec = resolve(None, results_dir=out)
    from placement.storage import SessionLock

    with SessionLock(spec):
        with pytest.raises(ConfigError, match=rf"pid {os.getpid()}.*still running"):
            check_storage(spec)


# --------------------------------------------------------- 4. one study a folder


def test_a_second_study_name_in_one_folder_is_refused_and_the_first_untouched(tmp_path: Path) -> None:
    first = write_study(tmp_path, tiny_spec(search={"n_trials": 3, "n_sparse": 1}), "first.yaml")
    second = write_study(tmp_path, tiny_spec(name="other", search={"n_trials": 3, "n_sparse": 1}), "second.yaml")
    out = tmp_path / "r"
    assert run_cli(str(first), "--out", str(out), "--no-progress", "--quiet", cwd=tmp_path).returncode == 0
    before = snapshot(out)
    line = one_line(run_cli(str(second), "--out", str(out), "--no-progress", cwd=tmp_path, timeout=60))
    assert "'tiny'" in line and "--out" in line and "--fresh" in line
    assert snapshot(out) == before


# ------------------------------------------------------------------- 9. small ones


def test_an_ascii_terminal_and_the_headline_count(tmp_path: Path) -> None:
    out = tmp_path / "with space"
    study = write_study(tmp_path, tiny_spec(search={"n_trials": 5, "n_sparse": 1}))
    proc = run_cli(str(study), "--out", str(out), "--no-progress", cwd=tmp_path, PYTHONIOENCODING="ascii")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    assert " 5 trials" in proc.stdout
    dashboard = next(line for line in proc.stdout.splitlines() if line.startswith("dashboard:"))
    assert f"'{out / 'study.journal'}'" in dashboard


# ------------------------------------------------------ 6. a lost only sensor


def test_a_set_that_cannot_estimate_after_a_loss_is_infeasible_under_any_bound(tmp_path: Path) -> None:
    search = {"n_trials": 6, "n_sparse": 3, "max_mre_one_lost": 1000}
    study = write_study(tmp_path, tiny_spec(search=search))
    proc = run_cli(str(study), "--out", str(tmp_path / "r"), "--no-progress", "--quiet", cwd=tmp_path)
    assert proc.returncode in (0, 3), proc.stderr[-2000:]
    trials = pd.read_csv(tmp_path / "r" / "trials.csv")
    single = trials[trials["n_sensors"] == 1]
    assert len(single) > 0
    assert not single["feasible"].any()
    assert (single["mre_one_lost_pool"].isna() | (single["mre_one_lost_pool"] >= 100)).all()


# ------------------------------------------------ 1. folds that score every target


def test_folds_that_pass_are_kept_exactly() -> None:
    from placement.designs import splits
    from placement.folds import checked_splits

    y = np.random.default_rng(0).normal(size=(40, 2)) * 1000
    raw = splits(40, kind="kfold", n_folds=5, seed=3)
    out, stratified = checked_splits(y, raw, targets=("Fx", "Fy"), kind="kfold", n_folds=5, n_repeats=1, test_fraction=0.2, seed=3, threshold=0.05)
    assert not stratified and out is raw


def test_a_fold_without_a_scored_condition_is_stratified_deterministically() -> None:
    from placement.designs import splits
    from placement.folds import checked_splits, scored_counts

    y = np.zeros((30, 1))
    y[[0, 1, 2, 3, 4, 5], 0] = [900, 1000, 800, 1100, 950, 1050]  # six conditions carry the force
    seed = next(s for s in range(200) if scored_counts(y, splits(30, kind="kfold", n_folds=5, seed=s), 0.05).min() == 0)
    raw = splits(30, kind="kfold", n_folds=5, seed=seed)
    kw = dict(targets=("Fx",), kind="kfold", n_folds=5, n_repeats=2, test_fraction=0.2, seed=seed, threshold=0.05)
    out, stratified = checked_splits(y, raw, **kw)
    assert stratified and len(out) == 10 and scored_counts(y, out, 0.05).min() >= 1
    again, _ = checked_splits(y, raw, **kw)
    assert all((a[1] == b[1]).all() for a, b in zip(out, again))
    for r in range(2):  # still a partition per repeat
        assert sorted(np.concatenate([t for _, t in out[5 * r : 5 * r + 5]]).tolist()) == list(range(30))


def test_folds_that_cannot_score_a_target_are_refused_naming_the_fix() -> None:
    from placement.designs import splits
    from placement.folds import checked_splits

    y = np.zeros((30, 1))
    y[[0, 1, 2], 0] = 1000.0  # three conditions for five folds
    with pytest.raises(ConfigError, match=r"fold .* of 5.*\|Fx\|.*n_folds: 3 \(at least 2\).*mre_threshold"):
        checked_splits(y, splits(30, kind="kfold", n_folds=5, seed=0), targets=("Fx",), kind="kfold", n_folds=5, n_repeats=1, test_fraction=0.2, seed=0, threshold=0.05)


def test_the_seed_that_gave_an_empty_fold_now_has_a_front(tmp_path: Path) -> None:
    study = write_study(tmp_path, tiny_spec(seed=7))
    proc = run_cli(str(study), "--out", str(tmp_path / "r"), "--no-progress", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "stratified" in proc.stderr
    assert len(pd.read_csv(tmp_path / "r" / "pareto.csv")) > 0
    assert "without a validation block" not in (tmp_path / "r" / "summary.md").read_text()


def test_an_empty_front_exits_3_in_one_line_and_the_summary_stays_true(tmp_path: Path) -> None:
    study = write_study(tmp_path, tiny_spec(search={"n_trials": 4, "n_sparse": 1, "max_mre": 0.0001}))
    proc = run_cli(str(study), "--out", str(tmp_path / "r"), "--no-progress", "--quiet", cwd=tmp_path)
    assert proc.returncode == 3, proc.stderr[-2000:]
    lines = [line for line in proc.stderr.splitlines() if line.startswith("placement: error:")]
    assert len(lines) == 1 and "front is empty" in lines[0]
    summary = (tmp_path / "r" / "summary.md").read_text()
    assert "without a validation block" not in summary and "validation block of" in summary


# -------------------------------------------- 7. Ctrl-C with workers, a second run


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads worker PIDs from /proc")
def test_ctrl_c_with_workers_is_one_line_and_a_second_run_names_the_live_pids(tmp_path: Path) -> None:
    study = write_study(tmp_path, tiny_spec(search={"n_trials": 40, "n_sparse": 3}))
    argv = [str(study), "--out", str(tmp_path / "r"), "--workers", "2", "--no-progress"]
    # A session of its own: Ctrl-C reaches the whole process group, as from a terminal.
    proc = subprocess.Popen(
        [sys.executable, "-m", "placement.run", *argv], cwd=tmp_path, env=env(PLACEMENT_TEST_TRIAL_DELAY_S="1"),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        # A run started in the background of a non-interactive shell inherits SIGINT ignored,
        # and Python then keeps ignoring it: give the study Ctrl-C as a terminal would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        journal = tmp_path / "r" / "study.journal"
        deadline = time.monotonic() + 120
        while not (journal.exists() and len(children(proc.pid)) >= 2) and time.monotonic() < deadline:
            time.sleep(0.2)
        workers = children(proc.pid)
        second = run_cli(*argv, cwd=tmp_path, timeout=120)
        line = one_line(second)
        assert f"pid {proc.pid}" in line and "still running" in line
        assert all(str(w) in line for w in workers), (line, workers)
        os.killpg(proc.pid, signal.SIGINT)
        _out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    assert err.strip().splitlines()[-1].startswith("placement: interrupted")


def test_fresh_moves_a_sqlite_file_that_is_not_a_database_aside(tmp_path: Path) -> None:
    db = tmp_path / "study.db"
    db.write_bytes(b"SQLite format 3\x00" + os.urandom(200))  # the header, then garbage
    spec = StorageSpec("sqlite", f"sqlite:///{db}", f"sqlite:///{db}", db)
    with pytest.raises(ConfigError, match="SQLite database"):
        check_storage(spec)
    notes = check_storage(spec, fresh=True)
    aside = [p for p in tmp_path.iterdir() if p.name.startswith("study.db.corrupt-")]
    assert not db.exists() and len(aside) == 1 and str(aside[0]) in notes[0]
