"""Many workers on one study: journal file and a real PostgreSQL, exact budget, no lost trial.

The PostgreSQL tests use ``PLACEMENT_TEST_POSTGRES_URL`` (``.ci/run`` starts the
server); without it they start a throw-away server from Debian's binaries.  They
skip, with the reason, when the psycopg2 driver or the server is missing, but
only outside CI: with ``CI=true`` a missing service is a failure.  Each test gets
a database of its own.
"""

from __future__ import annotations

import contextlib
import glob
import importlib.util
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Iterator

import numpy as np
import optuna
import pandas as pd
import pytest
from conftest import missing_service, run_cli, tiny_study
from hypothesis import given, settings
from hypothesis import strategies as st

from placement import search as psearch
from placement import storage as pst
from placement.seeds import STREAMS, study_seeds, worker_seed
from placement.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
N_TRIALS = 14

# --------------------------------------------------------------------- helpers


def study_file(folder: Path, name: str, *, n_trials: int = N_TRIALS, budget: float | None = None) -> Path:
    """A tiny study (three positions, two types), no figures: seconds per run."""
    return tiny_study(folder, name, n_trials=n_trials, budget=budget)


def cli_process(*args: str, delay: float = 0.0) -> subprocess.Popen:
    env = {**os.environ, psearch.TRIAL_DELAY_ENV: str(delay), "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", "placement.run", *args, "--no-progress", "--quiet"],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def finished(trials: pd.DataFrame) -> pd.DataFrame:
    """Rows that used the budget: COMPLETE, or FAIL with an evaluated configuration."""
    return trials[(trials["state"] == "COMPLETE") | ((trials["state"] == "FAIL") & trials["config_key"].fillna("").ne(""))]


def check_study_outcome(out: Path, n_trials: int) -> pd.DataFrame:
    """The invariants every multi-worker run must keep; returns trials.csv."""
    trials = pd.read_csv(out / "trials.csv", keep_default_na=True)
    done = finished(trials)
    assert len(done) == n_trials, trials[["number", "state", "config_key"]]
    assert trials["number"].is_unique
    assert sorted(trials["number"]) == list(range(len(trials)))
    assert not trials["state"].isin(["RUNNING", "WAITING"]).any(), trials[["number", "state"]]
    evaluated = done[done["duplicate_of"].isna()]
    # One evaluation per configuration: every other trial of it points back to the first.
    assert evaluated["config_key"].is_unique, evaluated["config_key"].value_counts().head()
    dups = done[done["duplicate_of"].notna()]
    first = dict(zip(evaluated["config_key"], evaluated["number"]))
    for _, r in dups.iterrows():
        assert first[r["config_key"]] == int(r["duplicate_of"])
    return trials


def report_form(out: Path) -> dict[str, object]:
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and not p.name.startswith("study.") and ".lock" not in p.name)
    return {
        "files": files,
        **{name: list(pd.read_csv(out / name).columns) for name in ("trials.csv", "pareto.csv", "baselines.csv")},
    }


@pytest.fixture(scope="module")
def single_worker_form(tmp_path_factory) -> dict[str, object]:
    folder = tmp_path_factory.mktemp("single")
    status, text = run_cli(str(study_file(folder, "form")), "--out", str(folder / "out"), "--storage", "memory")
    assert status == 0, text
    return report_form(folder / "out")


# ------------------------------------------------------------------ PostgreSQL


def _pg_bin() -> Path | None:
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/postgres"), key=lambda p: [int(x) for x in Path(p).parts[-3].split(".") if x.isdigit()])
    return Path(found[-1]).parent if found else None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _as_postgres(cmd: list[str]) -> list[str]:
    if os.geteuid() == 0:  # initdb refuses to run as root
        return ["su", "postgres", "-s", "/bin/sh", "-c", " ".join(cmd)]
    return cmd


@pytest.fixture(scope="session")
def pg_server() -> Iterator[str]:
    """A PostgreSQL server URL (the CI service, or a throw-away local one)."""
    if importlib.util.find_spec("psycopg2") is None:
        missing_service("no psycopg2 driver for PostgreSQL (pip install 'placement[postgres]')")
    url = os.environ.get("PLACEMENT_TEST_POSTGRES_URL")
    if url:
        yield url
        return
    bin_dir = _pg_bin()
    if bin_dir is None:
        missing_service("no PostgreSQL server: set PLACEMENT_TEST_POSTGRES_URL or install Debian's postgresql package")
    data = Path(tempfile.mkdtemp(prefix="placement-pg-test."))
    port = _free_port()
    if os.geteuid() == 0:
        shutil.chown(data, "postgres")
    subprocess.run(_as_postgres([f"{bin_dir}/initdb", "-D", str(data), "-A", "trust", "-U", "postgres"]), check=True, capture_output=True)
    opts = f"'-h 127.0.0.1 -p {port} -k /tmp -c fsync=off -c synchronous_commit=off'"
    subprocess.run(_as_postgres([f"{bin_dir}/pg_ctl", "-D", str(data), "-l", f"{data}/log", "-o", opts, "-w", "start"]), check=True, capture_output=True)
    try:
        yield f"postgresql+psycopg2://postgres:test-secret@127.0.0.1:{port}/postgres"
    finally:
        subprocess.run(_as_postgres([f"{bin_dir}/pg_ctl", "-D", str(data), "-m", "immediate", "stop"]), capture_output=True)
        shutil.rmtree(data, ignore_errors=True)


@pytest.fixture
def pg_url(pg_server: str) -> Iterator[str]:
    """A fresh database on the server, dropped afterwards."""
    import sqlalchemy as sa

    name = f"placement_{uuid.uuid4().hex[:12]}"
    admin = sa.create_engine(pg_server, isolation_level="AUTOCOMMIT", poolclass=sa.pool.NullPool)
    with admin.connect() as c:
        c.execute(sa.text(f'CREATE DATABASE "{name}"'))
    base, _ = pg_server.rsplit("/", 1)
    try:
        yield f"{base}/{name}"
    finally:
        with admin.connect() as c:
            c.execute(sa.text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


def _password(url: str) -> str:
    from sqlalchemy.engine import make_url

    return str(make_url(url).password)


def _no_password_anywhere(out: Path, text: str, url: str) -> None:
    pw = _password(url)
    assert pw not in text
    for p in out.rglob("*"):
        if p.is_file() and p.suffix in (".csv", ".md", ".yaml", ".txt", ".json"):
            assert pw not in p.read_text(errors="replace"), p


def _load(url: str, name: str) -> optuna.Study:
    return optuna.load_study(study_name=name, storage=url)


# ------------------------------------------------------------------- unit tests


def test_worker_seeds_are_distinct_and_worker_zero_is_the_runners() -> None:
    seeds = [worker_seed(7, k) for k in range(64)]
    assert len(set(seeds)) == 64
    assert seeds[0] == study_seeds(7)["sampler"]  # a one-process run's sampler seed
    workers_stream = np.random.SeedSequence(7).spawn(len(STREAMS))[STREAMS.index("workers")]
    assert seeds[3] == int(workers_stream.spawn(3)[2].generate_state(1)[0])
    assert worker_seed(8, 1) != worker_seed(7, 1)
    with pytest.raises(ValueError):
        worker_seed(7, -1)


_PASSWORDS = st.text(alphabet=st.characters(codec="ascii", categories=("L", "N", "P", "S")), min_size=1, max_size=20).map(lambda s: "pw-" + s)


@settings(max_examples=60, deadline=None)
@given(password=_PASSWORDS, user=st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True))
def test_mask_url_never_shows_the_password(password: str, user: str) -> None:
    from urllib.parse import quote

    url = f"postgresql+psycopg2://{user}:{quote(password, safe='')}@db.example:5432/studies"
    masked = pst.mask_url(url)
    assert "pw-" not in masked  # neither raw nor quoted
    assert masked == f"postgresql+psycopg2://{user}:***@db.example:5432/studies"
    red = pst.redact(f"failed for {url} ({password})", url)
    assert "pw-" not in red and red.count("***") == 2


def test_mask_url_keeps_urls_without_password_and_masks_query_passwords() -> None:
    assert pst.mask_url("sqlite:////tmp/a.db") == "sqlite:////tmp/a.db"
    assert pst.mask_url("postgresql://bob@h/db") == "postgresql://bob@h/db"
    assert "s3cr3t" not in pst.mask_url("postgresql://bob@h/db?password=s3cr3t")


def test_resolve_defaults_and_refusals(tmp_path: Path) -> None:
    assert pst.resolve(None, results_dir=tmp_path).kind == "journal"
    j = pst.resolve(None, results_dir=tmp_path, workers=2)
    assert (j.kind, j.path) == ("journal", (tmp_path / "study.journal").resolve())
    assert pst.resolve("journal:///x/s.journal", results_dir=tmp_path).path == Path("/x/s.journal")
    assert pst.resolve("runs/s.journal", results_dir=tmp_path).kind == "journal"
    assert pst.resolve("postgresql+psycopg2://u:p@h/db", results_dir=tmp_path, workers=4).display == "postgresql+psycopg2://u:***@h/db"
    with pytest.raises(ConfigError, match="SQLite cannot take 2"):
        pst.resolve("sqlite:////tmp/a.db", results_dir=tmp_path, workers=2)
    with pytest.raises(ConfigError, match="memory"):
        pst.resolve("memory", results_dir=tmp_path, workers=2)
    with pytest.raises(ConfigError, match="not a storage URL"):
        pst.resolve("nonsense", results_dir=tmp_path)
    # a folder holding a SQLite study is not silently switched to a new journal
    (tmp_path / "study.db").write_bytes(b"")
    with pytest.raises(ConfigError, match="resume it with --workers 1"):
        pst.resolve(None, results_dir=tmp_path, workers=2)


def test_file_study_lock_excludes_another_process(tmp_path: Path) -> None:
    spec = pst.resolve(f"journal:///{tmp_path}/s.journal", results_dir=tmp_path)
    lock = pst.StudyLock(spec, name="study:x", timeout=5)
    code = "import fcntl,os,sys; fd=os.open(sys.argv[1],os.O_RDWR); fcntl.flock(fd, fcntl.LOCK_EX|fcntl.LOCK_NB)"
    with lock:
        probe = subprocess.run([sys.executable, "-c", code, str(lock._file())], capture_output=True)
        assert probe.returncode != 0 and b"BlockingIOError" in probe.stderr
    probe = subprocess.run([sys.executable, "-c", code, str(lock._file())], capture_output=True)
    assert probe.returncode == 0, probe.stderr
    lock.close()


def test_session_lock_refuses_a_second_run_on_the_same_file(tmp_path: Path) -> None:
    spec = pst.resolve(None, results_dir=tmp_path, workers=2)
    with pst.SessionLock(spec):
        with pytest.raises(ConfigError, match="another placement run"):
            with pst.SessionLock(spec):
                pass
    with pst.SessionLock(spec):  # released: usable again
        pass


def test_counted_trials_excludes_retried_failures() -> None:
    study = optuna.create_study(directions=["minimize", "minimize"])
    dist = {"x": optuna.distributions.IntDistribution(0, 3)}
    mk = optuna.trial.create_trial
    study.add_trial(mk(state=optuna.trial.TrialState.COMPLETE, values=[1, 2], params={"x": 1}, distributions=dist, user_attrs={"config_key": "a"}))
    study.add_trial(mk(state=optuna.trial.TrialState.FAIL, params={"x": 0}, distributions=dist, user_attrs={"config_key": "", "reason": "empty"}))
    study.add_trial(mk(state=optuna.trial.TrialState.FAIL, params={"x": 2}, distributions=dist, user_attrs={"config_key": "b"}))  # lost, retried
    study.add_trial(mk(state=optuna.trial.TrialState.FAIL, params={"x": 3}, distributions=dist))  # lost before any attribute
    study.add_trial(mk(state=optuna.trial.TrialState.WAITING, params={"x": 2}, distributions=dist, system_attrs={"failed_trial": 2, "retry_history": [2]}))
    assert [t.number for t in psearch.counted_trials(study.trials)] == [0, 1]


# ------------------------------------------------------------- journal, N = 2


def test_two_workers_on_the_journal_file(tmp_path: Path, single_worker_form) -> None:
    out = tmp_path / "out"
    status, text = run_cli(str(study_file(tmp_path, "journal2")), "--out", str(out), "--workers", "2")
    assert status == 0, text
    assert (out / "study.journal").exists() and not (out / "study.db").exists()
    check_study_outcome(out, N_TRIALS)
    assert report_form(out) == single_worker_form
    study = optuna.load_study(study_name="journal2", storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / "study.journal"))))
    owners = {t.system_attrs.get(pst.ATTR_WORKER, "").rsplit(":", 2)[-1] for t in study.trials}
    assert owners == {"0", "1"}, owners  # both workers ran trials, with their own serials
    # rerun: already complete, nothing added, same report
    before = pd.read_csv(out / "trials.csv")
    status, text = run_cli(str(study_file(tmp_path, "journal2")), "--out", str(out), "--workers", "2")
    assert status == 0, text
    assert len(pd.read_csv(out / "trials.csv")) == len(study.trials) == len(before)
    # --report-only without --storage finds the folder's journal (not a new SQLite file)
    status, text = run_cli(str(study_file(tmp_path, "journal2")), "--out", str(out), "--report-only")
    assert status == 0, text
    assert not (out / "study.db").exists()
    pd.testing.assert_frame_equal(pd.read_csv(out / "trials.csv"), before)


def test_report_only_without_a_stored_study_writes_nothing(tmp_path: Path) -> None:
    status, text = run_cli(str(study_file(tmp_path, "none")), "--out", str(tmp_path / "o"), "--report-only")
    assert status == 2 and "no study storage at" in text
    assert not (tmp_path / "o").exists()


def test_sqlite_refuses_parallel_workers(tmp_path: Path) -> None:
    status, text = run_cli(str(study_file(tmp_path, "sq")), "--out", str(tmp_path / "o"), "--workers", "2", "--storage", f"sqlite:///{tmp_path}/s.db")
    assert status == 2 and "SQLite cannot take 2 parallel workers" in text
    assert not (tmp_path / "o" / "trials.csv").exists()


# ---------------------------------------------------------------- PostgreSQL


@pytest.mark.services
def test_two_workers_on_postgresql(tmp_path: Path, pg_url: str, single_worker_form) -> None:
    out = tmp_path / "out"
    status, text = run_cli(str(study_file(tmp_path, "pg2")), "--out", str(out), "--workers", "2", "--storage", pg_url)
    assert status == 0, text
    trials = check_study_outcome(out, N_TRIALS)
    assert report_form(out) == single_worker_form
    _no_password_anywhere(out, text, pg_url)
    assert "***" in (out / "summary.md").read_text() + (out / "study.yaml").read_text()
    study = _load(pg_url, "pg2")
    assert len(study.trials) == len(trials)
    assert study.metric_names == ["cost", "mre"]
    # the report-only command rebuilds the same tables from the shared study
    out2 = tmp_path / "report"
    status, text = run_cli(str(study_file(tmp_path, "pg2")), "--out", str(out2), "--report-only", "--storage", pg_url)
    assert status == 0, text
    pd.testing.assert_frame_equal(pd.read_csv(out2 / "trials.csv").drop(columns="duration_s"), trials.drop(columns="duration_s"))
    pd.testing.assert_frame_equal(pd.read_csv(out2 / "pareto.csv"), pd.read_csv(out / "pareto.csv"))
    _no_password_anywhere(out2, text, pg_url)


@pytest.mark.services
def test_report_only_without_a_study_is_a_user_error(tmp_path: Path, pg_url: str) -> None:
    status, text = run_cli(str(study_file(tmp_path, "absent")), "--out", str(tmp_path / "o"), "--report-only", "--storage", pg_url)
    assert status == 2 and "no study named 'absent'" in text
    assert _password(pg_url) not in text


@pytest.mark.services
def test_independent_runs_racing_on_an_empty_database(tmp_path: Path, pg_url: str) -> None:
    """Two machines started at once: schema and study created once, budget exact overall."""
    path = study_file(tmp_path, "race", n_trials=12)
    procs = [cli_process(str(path), "--out", str(tmp_path / f"m{i}"), "--storage", pg_url, delay=0.05) for i in range(2)]
    logs = [p.communicate(timeout=180)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], logs
    study = _load(pg_url, "race")
    counted = psearch.counted_trials(study.trials)
    assert len(counted) == 12
    enq = [t.user_attrs["enqueued_as"] for t in study.trials if "enqueued_as" in t.user_attrs]
    assert len(enq) == len(set(enq)) > 0  # the baselines were enqueued once, not per machine
    keys = [t.user_attrs["config_key"] for t in counted if "duplicate_of" not in t.user_attrs]
    assert len(keys) == len(set(keys))


def _wait_for_running(url: str, name: str, *, exclude_pid: int, timeout: float = 90) -> tuple[int, set[int]]:
    """(pid of a worker that is mid-trial, numbers of the COMPLETE trials at that moment)."""
    deadline = time.monotonic() + timeout
    storage = url if "://" in url else optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(url))
    while time.monotonic() < deadline:
        with contextlib.suppress(KeyError, Exception):
            study = optuna.load_study(study_name=name, storage=storage)
            trials = study.get_trials(deepcopy=False)
            complete = {t.number for t in trials if t.state == optuna.trial.TrialState.COMPLETE}
            for t in trials:
                owner = t.system_attrs.get(pst.ATTR_WORKER, "")
                if t.state == optuna.trial.TrialState.RUNNING and owner and len(complete) >= 2:
                    pid = int(owner.rsplit(":", 2)[1])
                    if pid != exclude_pid:
                        return pid, complete
        time.sleep(0.05)
    raise AssertionError("no worker was seen mid-trial")


@pytest.mark.services
def test_sigkill_of_one_of_two_workers_on_postgresql_loses_nothing(tmp_path: Path, pg_url: str) -> None:
    out = tmp_path / "out"
    proc = cli_process(str(study_file(tmp_path, "kill")), "--out", str(out), "--workers", "2", "--storage", pg_url, delay=0.4)
    try:
        victim, complete_before = _wait_for_running(pg_url, "kill", exclude_pid=proc.pid)
        os.kill(victim, signal.SIGKILL)
        log = proc.communicate(timeout=180)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, log
    trials = check_study_outcome(out, N_TRIALS)
    assert complete_before <= set(trials.loc[trials["state"] == "COMPLETE", "number"])  # nothing lost
    study = _load(pg_url, "kill")
    lost = [t for t in study.trials if t.state == optuna.trial.TrialState.FAIL and t.system_attrs.get(pst.ATTR_WORKER, "").split(":")[1:2] == [str(victim)]]
    # The trial delay keeps a worker mid-trial ~99 % of the time; in the few ms between
    # its tell and its next ask the kill loses nothing at all, which is also correct.
    assert len(lost) <= 1
    for t in lost:
        retries = [r for r in study.trials if r.system_attrs.get("failed_trial") == t.number]
        assert len(retries) == 1 and retries[0].state == optuna.trial.TrialState.COMPLETE
    serials = {t.system_attrs.get(pst.ATTR_WORKER, "::").rsplit(":", 2)[-1] for t in study.trials}
    assert {"0", "1", "2"} <= serials  # the killed worker was replaced by worker 2


@pytest.mark.services
@pytest.mark.filterwarnings("ignore::optuna.exceptions.ExperimentalWarning")
def test_a_dead_machines_trial_is_failed_by_heartbeat_and_retried(tmp_path: Path, pg_url: str) -> None:
    """A RUNNING trial of another host whose heartbeat stopped: failed after the grace period."""
    path = study_file(tmp_path, "beat", n_trials=8)
    status, text = run_cli(str(path), "--out", str(tmp_path / "a"), "--storage", pg_url, "--n-trials", "3", "--heartbeat", "1")
    assert status == 0, text
    storage = optuna.storages.RDBStorage(pg_url, heartbeat_interval=1, grace_period=3)
    study = optuna.load_study(study_name="beat", storage=storage)
    with pytest.warns(UserWarning):  # optuna: heartbeats are meant for Study.optimize
        ghost = study.ask()
    storage.set_trial_system_attr(ghost._trial_id, pst.ATTR_WORKER, "another-host:4242:99")
    storage.record_heartbeat(ghost._trial_id)  # then the machine "dies": no more beats
    storage.engine.dispose()
    status, text = run_cli(str(path), "--out", str(tmp_path / "b"), "--storage", pg_url, "--heartbeat", "1")
    assert status == 0, text
    check_study_outcome(tmp_path / "b", 8)
    study = _load(pg_url, "beat")
    assert study.trials[ghost.number].state == optuna.trial.TrialState.FAIL
    assert [t.system_attrs.get("failed_trial") for t in study.trials].count(ghost.number) == 1


# ------------------------------------------------------------ SQLite, one worker


def test_single_worker_on_sqlite_killed_and_rerun(tmp_path: Path) -> None:
    out = tmp_path / "out"
    path = study_file(tmp_path, "rerun")
    db = tmp_path / "study.db"
    proc = cli_process(str(path), "--out", str(out), "--storage", f"sqlite:///{db}", delay=0.3)
    try:
        _pid, complete_before = _wait_for_running(f"sqlite:///{db}", "rerun", exclude_pid=-1)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    study = _load(f"sqlite:///{db}", "rerun")
    n_stuck = sum(t.state == optuna.trial.TrialState.RUNNING for t in study.trials)  # what the kill leaves
    assert n_stuck <= 1  # 0 only if the kill fell in the few ms between two trials
    status, text = run_cli(str(path), "--out", str(out), "--storage", f"sqlite:///{db}")
    assert status == 0, text
    trials = check_study_outcome(out, N_TRIALS)
    assert complete_before <= set(trials.loc[trials["state"] == "COMPLETE", "number"])
    lost = trials[(trials["state"] == "FAIL") & trials["config_key"].isna()]
    assert len(lost) == n_stuck
