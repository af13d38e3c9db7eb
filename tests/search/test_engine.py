"""The outer loop's one engine: one process and N workers run it; one seed feeds every stream;
storage faults stop the run in one line and lose nothing a rerun cannot redo.

Real storages (journal file, SQLite), real processes and a real full disk (a small
tmpfs in a mount namespace of the child's own); no mocks.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import optuna
import pandas as pd
import pytest
from conftest import run_cli, tiny_study
import yaml

from placement import search
from placement.config import parse_config
from placement.errors import StorageFault
from placement.pipeline import build_evaluator, load_data
from placement.seeds import STREAMS, study_seeds, worker_seed
from placement.storage import ATTR_WORKER, BufferedJournal, resolve, storage_fault

ROOT = Path(__file__).resolve().parents[2]


def study_file(folder: Path, name: str, *, n_trials: int = 14, design: dict | None = None, seed: int = 0) -> Path:
    return tiny_study(folder, name, n_trials=n_trials, design=design, seed=seed)


def journal_study(path: Path, name: str) -> optuna.Study:
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(path)))
    return optuna.load_study(study_name=name, storage=storage)


def finished(trials: pd.DataFrame) -> pd.DataFrame:
    return trials[(trials["state"] == "COMPLETE") | ((trials["state"] == "FAIL") & trials["config_key"].fillna("").ne(""))]


# ------------------------------------------------------------- one engine


def test_one_process_and_two_workers_run_the_same_engine(tmp_path: Path) -> None:
    """Every trial carries the engine's owner mark: in this process, then in two children.

    ``study.optimize`` (or any loop but :func:`placement.search.engine.work`) would leave
    no owner; a two-worker run that ran in the launcher would carry its pid.
    """
    host = socket.gethostname()
    one = tmp_path / "one"
    status, text = run_cli(str(study_file(tmp_path, "one")), "--out", str(one))
    assert status == 0, text
    owners = [t.system_attrs.get(ATTR_WORKER) for t in journal_study(one / "study.journal", "one").trials]
    assert owners == [f"{host}:{os.getpid()}:0"] * 14

    two = tmp_path / "two"
    status, text = run_cli(str(study_file(tmp_path, "two")), "--out", str(two), "--workers", "2")
    assert status == 0, text
    owners = [t.system_attrs.get(ATTR_WORKER) for t in journal_study(two / "study.journal", "two").trials]
    assert all(o is not None for o in owners), owners
    pids = {o.split(":")[1] for o in owners}
    assert str(os.getpid()) not in pids and {o.rsplit(":", 1)[1] for o in owners} <= {"0", "1"}
    # --report-only runs no trial and rebuilds the same tables
    status, report_text = run_cli(str(study_file(tmp_path, "two")), "--out", str(two / "again"), "--report-only", "--storage", str(two / "study.journal"))
    assert status == 0, report_text
    assert "search: 0 new trials (14 before)" in report_text, report_text[-1500:]
    pd.testing.assert_frame_equal(pd.read_csv(two / "again" / "pareto.csv"), pd.read_csv(two / "pareto.csv"))
    # the run's own counts are the summary's
    trials = pd.read_csv(two / "trials.csv")
    evaluations = int((trials["duplicate_of"].isna() & trials["config_key"].fillna("").ne("")).sum())
    assert f"{evaluations} evaluations" in text, text


# ------------------------------------------------------------------ one seed


def _streams(seed: int) -> dict[str, object]:
    """What each random stream produced for a study of ``seed``: design, noise, splits, first proposal."""
    spec = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    spec.update(seed=seed)
    spec["data"]["design"] = {"name": "extended", "n": 40}
    spec["sensitivity"] = {"selection": "none"}  # indices come from the Gauss design, which has no random stream
    # NSGA-II's first generation is drawn from its seed; the local-search sampler starts
    # with a greedy, seed-free path (its randomness comes later, in its moves).
    spec.setdefault("search", {})["sampler"] = "nsga2"
    config = parse_config(spec, check_data=False)
    signals, _ = load_data(config)
    evaluator = build_evaluator(config, signals, None)
    one = config.baseline_sets()["paper_model_1"]
    space = search.SearchSpace.from_config(config.space)
    sampler = search.make_sampler(config.search.sampler, seed=worker_seed(config.seed, 0), n_trials=100, population_size=None, space=space, catalog=config.catalog())
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
    first = study.ask()
    space.suggest(first)
    return {
        "design": signals.conditions.to_numpy().round(9).tobytes(),
        "noise+splits": round(float(evaluator.evaluate(one).metrics["mre"]), 9),
        "validation": tuple(np.asarray(evaluator.validation).tolist()),
        "sampler": tuple(sorted(first.params.items())),
    }


def test_the_seed_reaches_every_stream_from_one_place() -> None:
    # New streams go last, so the older ones keep their draws (seeds.py).
    assert STREAMS[:6] == ("design", "evaluation", "validation", "tire_variants", "sampler", "workers")
    a, again, b = _streams(0), _streams(0), _streams(1)
    assert a == again
    for stream in a:
        assert a[stream] != b[stream], stream
    assert len(set(study_seeds(0).values())) == len(STREAMS)


def test_the_same_seed_reproduces_a_study_exactly(tmp_path: Path) -> None:
    frames = []
    for run in ("a", "b"):
        path = study_file(tmp_path, "rep", design={"name": "extended", "n": 40}, seed=3)
        status, text = run_cli(str(path), "--out", str(tmp_path / run), "--storage", "memory")
        assert status == 0, text
        frames.append(pd.read_csv(tmp_path / run / "trials.csv").drop(columns=["duration_s", "eval_time_s"], errors="ignore"))
    pd.testing.assert_frame_equal(frames[0], frames[1])


# ----------------------------------------------------------- batched journal


def test_a_killed_single_worker_loses_at_most_its_running_trial(tmp_path: Path) -> None:
    """The default journal is written once per finished trial: a SIGKILL leaves no RUNNING trial."""
    out = tmp_path / "out"
    path = study_file(tmp_path, "kill1")
    env = {**os.environ, search.TRIAL_DELAY_ENV: "0.3", "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "placement.run", str(path), "--out", str(out), "--no-progress", "--quiet"], cwd=ROOT, env=env)
    journal = out / "study.journal"
    try:
        import time

        deadline = time.monotonic() + 120
        done_before: set[int] = set()
        while time.monotonic() < deadline:
            with contextlib.suppress(Exception):
                done_before = {t.number for t in journal_study(journal, "kill1").trials if t.state.is_finished()}
                if len(done_before) >= 3:
                    break
            time.sleep(0.05)
        assert len(done_before) >= 3, "the run never finished three trials"
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    states = [t.state for t in journal_study(journal, "kill1").trials]
    assert optuna.trial.TrialState.RUNNING not in states  # the running trial never reached the file
    status, text = run_cli(str(path), "--out", str(out))
    assert status == 0, text
    trials = pd.read_csv(out / "trials.csv")
    assert len(finished(trials)) == 14 and sorted(trials["number"]) == list(range(len(trials)))
    assert done_before <= set(trials["number"])


def test_a_journal_cut_mid_line_is_repaired_on_open(tmp_path: Path) -> None:
    path = tmp_path / "s.journal"
    storage = optuna.storages.JournalStorage(BufferedJournal(path))
    study = optuna.create_study(study_name="s", storage=storage)
    study.optimize(lambda t: t.suggest_float("x", 0, 1), n_trials=3)
    storage._backend.flush()  # noqa: SLF001
    whole = path.read_bytes()
    path.write_bytes(whole + b'{"op_code":4,"worker')  # a write cut short by a full disk
    again = optuna.load_study(study_name="s", storage=optuna.storages.JournalStorage(BufferedJournal(path)))
    assert len(again.trials) == 3 and path.read_bytes() == whole


# --------------------------------------------------------------------- faults


def test_storage_fault_names_the_cause_in_one_line() -> None:
    spec = resolve("postgresql+psycopg2://u:secret@h/db", results_dir=".")
    fault = storage_fault(OSError(28, "No space left on device"), spec)
    assert isinstance(fault, StorageFault) and isinstance(fault, OSError)
    assert "(disk full)" in str(fault) and "secret" not in str(fault) and "\n" not in str(fault)
    import sqlalchemy.exc

    gone = sqlalchemy.exc.OperationalError("INSERT …", {}, Exception("server closed the connection unexpectedly"))
    assert "(database server gone)" in str(storage_fault(gone, spec))


def _tmpfs_script(folder: Path, free_kb: int, study: Path, out: Path, storage: list[str]) -> list[str]:
    """A shell run inside a private mount namespace: fill a small tmpfs, run, free it, run again."""
    cli = " ".join([sys.executable, "-m", "placement.run", str(study), "--out", str(out), "--no-progress", "--quiet", *storage])
    script = f"""
set -u
mount -t tmpfs -o size=4m tmpfs "{folder}" || exit 90
mkdir -p "{out}"
used=$(df -k --output=used "{folder}" | tail -1)
avail=$(df -k --output=avail "{folder}" | tail -1)
head -c $(( (avail - {free_kb}) * 1024 )) /dev/zero > "{folder}/filler" 2>/dev/null
{cli} 2> "{folder}/../err1.txt"; echo "rc1=$?"
rm -f "{folder}/filler"
mount -o remount,size=64m "{folder}"
{cli} 2> "{folder}/../err2.txt"; echo "rc2=$?"
cp "{out}/trials.csv" "{folder}/../trials.csv" 2>/dev/null
"""
    return [str(shutil.which("unshare")), "--mount", "sh", "-c", script]


@pytest.mark.parametrize(
    ("storage", "free_kb"),
    [([], 120), (["--storage", "sqlite:///{out}/study.db"], 600)],
    ids=["journal", "sqlite"],
)
def test_a_disk_that_fills_mid_study_stops_in_one_line_and_the_rerun_completes(tmp_path: Path, storage: list[str], free_kb: int) -> None:
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        pytest.skip("needs root and unshare --mount to make a small tmpfs (a full disk) for one child process")
    work = tmp_path / "w"
    folder = work / "disk"
    folder.mkdir(parents=True)
    out = folder / "out"
    study = study_file(work, "full", n_trials=30)
    storage = [s.format(out=out) for s in storage]
    proc = subprocess.run(_tmpfs_script(folder, free_kb, study, out, storage), capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=600)
    if "rc1=" not in proc.stdout:
        pytest.skip(f"could not mount a tmpfs here: {proc.stderr.strip()[:200]}")
    codes = dict(line.split("=") for line in proc.stdout.split() if line.startswith("rc"))
    err1 = (work / "err1.txt").read_text()
    assert codes["rc1"] == "1", err1
    lines = [line for line in err1.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err1, err1
    assert lines[0].startswith("placement: error: the machine failed the run: the study storage ") and "(disk full)" in lines[0], lines[0]
    assert codes["rc2"] == "0", (work / "err2.txt").read_text()
    trials = pd.read_csv(work / "trials.csv")
    assert len(finished(trials)) == 30, trials[["number", "state", "config_key"]]
    assert sorted(trials["number"]) == list(range(len(trials))) and not trials["state"].isin(["RUNNING"]).any()
    # no set is left failed by the fault: every failure is an undefined error or the empty set
    failed = trials[trials["state"] == "FAIL"]
    assert failed["reason"].fillna("").map(lambda r: r == "" or r.startswith(("undefined", "empty", "lost"))).all(), failed
    assert not failed[failed["config_key"].fillna("").ne("")]["reason"].fillna("").eq("").any(), failed


def test_an_interrupted_two_worker_run_counts_its_lost_trial_apart(tmp_path: Path) -> None:
    """Ctrl-C mid-trial: the trial is lost (retried), never an undefined error; the rerun completes."""
    import signal
    import time

    out = tmp_path / "out"
    path = study_file(tmp_path, "intr", n_trials=16)
    # Slow trials leave seconds between the 4th finished trial and the end of the search,
    # so the interrupt lands mid-search even on a loaded machine.
    env = {**os.environ, search.TRIAL_DELAY_ENV: "1.0", "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "placement.run", str(path), "--out", str(out), "--workers", "2", "--no-progress", "--quiet"],
        cwd=ROOT,
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        # Started in the background of a non-interactive shell, pytest (and so the run)
        # inherits SIGINT ignored: give the study Ctrl-C as a terminal would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            with contextlib.suppress(Exception):
                trials = journal_study(out / "study.journal", "intr").trials
                if sum(t.state.is_finished() for t in trials) >= 4 and any(t.state == optuna.trial.TrialState.RUNNING for t in trials):
                    break
            time.sleep(0.05)
        assert proc.poll() is None, "the run ended before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        err = proc.communicate(timeout=60)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "run the same command again to resume" in err and "Traceback" not in err
    status, text = run_cli(str(path), "--out", str(out), "--workers", "2")
    assert status == 0, text
    trials = pd.read_csv(out / "trials.csv")
    assert len(finished(trials)) == 16 and sorted(trials["number"]) == list(range(len(trials)))
    reason = trials["reason"].fillna("")
    lost = trials[reason.str.startswith("lost")]
    assert len(lost) >= 1 and (lost["state"] == "FAIL").all() and lost["config_key"].fillna("").eq("").all()
    undefined = int(((trials["state"] == "FAIL") & ~reason.str.startswith("lost")).sum())
    summary = (out / "summary.md").read_text()
    assert f"**Undefined errors**: {undefined} trial" in summary
    assert f"**Lost trials**: {len(lost)} trial" in summary
