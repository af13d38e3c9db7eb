"""The GP sampler (optuna's GPSampler, which needs PyTorch) on a real tiny study.

CI installs PyTorch's CPU build; without it the test is skipped and choosing
``sampler: gp`` is a one-line config error (tested in test_config.py).
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import optuna
import pandas as pd
import pytest
import yaml

from placement.run import main

ROOT = Path(__file__).resolve().parents[2]


def test_gp_sampler_runs_a_study_past_its_random_start(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    study = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    study["search"] = {**study.get("search", {}), "sampler": "gp", "n_trials": 13}
    path = tmp_path / "gp.yaml"
    path.write_text(yaml.safe_dump(study))
    out = tmp_path / "out"
    text = io.StringIO()
    with contextlib.redirect_stdout(text), contextlib.redirect_stderr(text):
        status = main([str(path), "--out", str(out), "--no-progress"])
    assert status == 0, text.getvalue()
    trials = pd.read_csv(out / "trials.csv")
    assert len(trials) == 13 and trials["number"].is_unique
    stored = optuna.load_study(study_name=study["name"], storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / "study.journal"))))
    # GPSampler starts with 10 independent trials; the baselines and sparse layouts
    # are enqueued first, so at least the last trial is a GP proposal.
    assert len(stored.trials) == 13
    assert stored.trials[-1].system_attrs.get("fixed_params") is None
    assert "sampler gp" in (out / "summary.md").read_text()
