"""optuna-dashboard shows our studies right: metric names, attributes, feasibility, the Pareto front.

A real ``optuna-dashboard`` (the version pinned in the ``dashboard`` extra) is
started on 127.0.0.1 against two finished studies in one SQLite file; its JSON
API is checked against our reports, and Debian's headless Chromium takes a
screenshot of the study page, which must show the Pareto-front plot.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import pandas as pd
import pytest
from conftest import missing_service, tiny_study

from placement.run import main

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
BUDGET = 100.0


def _dashboard_command() -> str | None:
    """The optuna-dashboard of the Python running the tests (not one elsewhere on PATH)."""
    if importlib.util.find_spec("optuna_dashboard") is None:
        return None
    beside = Path(sys.executable).with_name("optuna-dashboard")
    return str(beside) if beside.is_file() else shutil.which("optuna-dashboard")


DASHBOARD = _dashboard_command()

pytestmark = pytest.mark.services


_INSTALL = {"optuna-dashboard": "pip install 'placement[dashboard]'", "chromium": "apt-get install chromium"}


def _require(tool: str | None, what: str) -> None:
    """``what`` must be installed: skip outside CI, fail in CI (``conftest.missing_service``)."""
    if tool is None:
        missing_service(f"{what} is not installed ({_INSTALL[what]})")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _get(url: str) -> Any:
    with urllib.request.urlopen(url, timeout=10) as r:
        return json.loads(r.read())


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> dict[str, Any]:
    """Two finished studies in one SQLite file: with a budget constraint, and without."""
    _require(DASHBOARD, "optuna-dashboard")  # before the studies: no use without it
    folder = tmp_path_factory.mktemp("dash")
    db = folder / "studies.db"
    outs = {}
    for name, budget in (("dash_budget", BUDGET), ("dash_open", None)):
        out = folder / name
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
            status = main([str(tiny_study(folder, name, n_trials=16, budget=budget)), "--out", str(out), "--storage", f"sqlite:///{db}", "--no-progress", "--quiet"])
        assert status == 0, buf.getvalue()
        outs[name] = out
    return {"db": db, "outs": outs, "folder": folder}


@contextlib.contextmanager
def _serving(storage: str, log_path: Path) -> Iterator[str]:
    """``optuna-dashboard`` on ``storage`` at a free port of 127.0.0.1, once it answers; killed on exit."""
    port = _free_port()
    with open(log_path, "wb") as log:
        proc = subprocess.Popen(
            [DASHBOARD, storage, "--host", "127.0.0.1", "--port", str(port)], stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
        base = f"http://127.0.0.1:{port}"
        try:
            deadline = time.monotonic() + 60
            while True:
                try:
                    _get(f"{base}/api/studies")
                    break
                except OSError:
                    if proc.poll() is not None or time.monotonic() > deadline:
                        raise AssertionError(f"optuna-dashboard did not answer: {log_path.read_text()}") from None
                    time.sleep(0.2)
            yield base
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


@pytest.fixture(scope="module")
def dashboard(finished) -> Iterator[str]:
    """``optuna-dashboard`` on the two studies' SQLite file; killed at teardown."""
    _require(DASHBOARD, "optuna-dashboard")
    with _serving(f"sqlite:///{finished['db']}", finished["folder"] / "dashboard.log") as base:
        yield base


def _study_ids(base: str) -> dict[str, int]:
    return {s["study_name"]: s["study_id"] for s in _get(f"{base}/api/studies")["study_summaries"]}


def _attrs(trial: dict[str, Any]) -> dict[str, str]:
    return {a["key"]: a["value"] for a in trial["user_attrs"]}


def _front_keys(points: np.ndarray, keys: list[str]) -> set[str]:
    le = (points[None, :, :] <= points[:, None, :]).all(axis=2)
    lt = (points[None, :, :] < points[:, None, :]).any(axis=2)
    return {k for k, d in zip(keys, (le & lt).any(axis=1)) if not d}


def test_api_lists_both_studies_with_two_named_directions(dashboard, finished) -> None:
    ids = _study_ids(dashboard)
    assert set(ids) == {"dash_budget", "dash_open"}
    for name, sid in ids.items():
        detail = _get(f"{dashboard}/api/studies/{sid}?after=0")
        assert detail["directions"] == ["minimize", "minimize"]
        assert detail["objective_names"] == ["cost", "mre"]
        trials = pd.read_csv(finished["outs"][name] / "trials.csv")
        assert len(detail["trials"]) == len(trials) == 16
        # every user attribute the reports are made of is visible per trial
        union = {a["key"] for a in detail["union_user_attrs"]}
        assert {"config_key", "description", "cost", "mre", "feasible", "result"} <= union
        study_attrs = {a["key"] for a in detail["user_attrs"]}
        assert {"fingerprint", "targets", "constraint_names"} <= study_attrs


def test_best_trials_equal_pareto_csv(dashboard, finished) -> None:
    """Unconstrained study: the dashboard's best trials are exactly pareto.csv's configurations."""
    sid = _study_ids(dashboard)["dash_open"]
    detail = _get(f"{dashboard}/api/studies/{sid}?after=0")
    pareto = pd.read_csv(finished["outs"]["dash_open"] / "pareto.csv")
    best = {_attrs(t)["config_key"]: t["values"] for t in detail["best_trials"]}
    assert set(best) == set(pareto["config_key"])
    for _, r in pareto.iterrows():
        np.testing.assert_allclose(best[r["config_key"]], [r["cost"], r["mre"]], rtol=1e-5)


def test_infeasible_trials_are_marked_and_the_feasible_front_is_pareto_csv(dashboard, finished) -> None:
    """Budget study: the old-format constraint list makes the dashboard's plot use feasibility."""
    sid = _study_ids(dashboard)["dash_budget"]
    detail = _get(f"{dashboard}/api/studies/{sid}?after=0")
    trials = pd.read_csv(finished["outs"]["dash_budget"] / "trials.csv").set_index("number")
    complete = [t for t in detail["trials"] if t["state"] == "Complete"]
    n_infeasible = 0
    for t in complete:
        assert len(t["constraints"]) == 1  # [cost − budget]
        attrs = _attrs(t)
        np.testing.assert_allclose(t["constraints"][0], float(attrs["cost"]) - BUDGET)
        feasible = all(c <= 0 for c in t["constraints"])
        assert feasible == (attrs["feasible"] == "True") == bool(trials.loc[t["number"], "feasible"])
        n_infeasible += not feasible
    assert 0 < n_infeasible < len(complete)  # the test would not see a wrong mark otherwise
    # The dashboard's Pareto plot: non-dominated among trials whose constraints are all <= 0.
    ok = [t for t in complete if all(c <= 0 for c in t["constraints"])]
    front = _front_keys(np.array([t["values"] for t in ok]), [_attrs(t)["config_key"] for t in ok])
    assert front == set(pd.read_csv(finished["outs"]["dash_budget"] / "pareto.csv")["config_key"])


def test_screenshot_of_the_study_page_shows_the_pareto_front(dashboard, finished) -> None:
    _require(CHROMIUM, "chromium")
    import matplotlib.image as mpimg

    sid = _study_ids(dashboard)["dash_budget"]
    shot = finished["folder"] / "study_page.png"
    profile = finished["folder"] / "chromium-profile"
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--window-size=1400,1000",
        "--virtual-time-budget=10000",
        f"--screenshot={shot}",
        f"{dashboard}/dashboard/studies/{sid}",
    ]
    run = subprocess.run(cmd, capture_output=True, timeout=120)
    assert run.returncode == 0 and shot.exists(), run.stderr.decode(errors="replace")[-2000:]
    img = mpimg.imread(shot)[..., :3]
    assert img.shape[:2] == (1000, 1400)
    non_white = (img < 0.95).any(axis=2)
    assert img.std() > 0.05 and 0.05 < non_white.mean() < 0.95
    # The Pareto-front panel is the first card under the app bar: its scatter area
    # (plot region of the left half, below the bar) holds coloured markers: the
    # feasible front is drawn in the red/blue colour scales, infeasible trials grey.
    plot = img[160:590, 440:1060]
    saturation = plot.max(axis=2) - plot.min(axis=2)
    assert (saturation > 0.3).sum() > 20, "no coloured trial markers in the Pareto-front plot area"
    # The app bar (material blue) proves the page rendered rather than an error page.
    bar = img[5:55, 200:1300].reshape(-1, 3).mean(axis=0)
    assert bar[2] > 0.8 and bar[0] < 0.3, bar


@pytest.mark.services
def test_the_default_journal_storage_opens_in_the_dashboard(tmp_path: Path) -> None:
    """The default storage (a journal file written once per trial) is what the dashboard reads."""
    _require(DASHBOARD, "optuna-dashboard")
    out = tmp_path / "journal_out"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        status = main([str(tiny_study(tmp_path, "dash_journal", n_trials=16, budget=BUDGET)), "--out", str(out), "--no-progress", "--quiet"])
    assert status == 0, buf.getvalue()
    journal = out / "study.journal"
    assert journal.is_file() and f"dashboard: optuna-dashboard {journal.resolve()}" in buf.getvalue()
    with _serving(str(journal), tmp_path / "dashboard.log") as base:
        ids = _study_ids(base)
        detail = _get(f"{base}/api/studies/{ids['dash_journal']}?after=0")
        assert detail["objective_names"] == ["cost", "mre"]
        trials = pd.read_csv(out / "trials.csv")
        assert len(detail["trials"]) == len(trials)
        # the old constraint list reaches the dashboard: infeasible trials have a positive value
        complete = [t for t in detail["trials"] if t["state"] == "Complete"]
        over = [t for t in complete if _attrs(t).get("feasible") == "False"]
        assert over and all(len(t["constraints"]) == 1 and t["constraints"][0] > 0 for t in over)
