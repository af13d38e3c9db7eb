"""Shared pytest setup: a non-interactive matplotlib backend, and the rule for missing services."""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

import pytest
import yaml

os.environ.setdefault("MPLBACKEND", "Agg")


def missing_service(reason: str) -> None:
    """A service or optional extra a test needs is missing: skip with ``reason``, or fail in CI.

    CI (``CI=true``) installs and starts every one (.ci/run), so there a missing one is a
    broken CI, never a silent skip.  Only third-party services and extras come here;
    the project's own modules are imported plainly and fail loudly.
    """
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI: {reason}; .ci/run must provide it")
    pytest.skip(reason)


ROOT = Path(__file__).resolve().parents[1]


def tiny_study(
    folder: Path,
    name: str,
    *,
    n_trials: int = 14,
    seed: int | None = None,
    design: dict | None = None,
    budget: float | None = None,
) -> Path:
    """``studies/tiny.yaml`` renamed, without figures (seconds per run), written into ``folder``."""
    spec = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    spec["name"] = name
    if seed is not None:
        spec["seed"] = seed
    spec["search"]["n_trials"] = n_trials
    if budget is not None:
        spec["search"]["budget"] = budget
    if design is not None:
        spec["data"]["design"] = design
    spec["report"] = {"figures": False, "signals": False}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def tiny_spec(**changes: object) -> dict:
    """``studies/tiny.yaml`` as a mapping with top-level ``changes``, no figures (seconds per run)."""
    spec = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    spec["report"] = {"figures": False, "signals": False}
    spec.update(changes)
    return spec


def write_study(folder: Path, content: dict | str, name: str = "study.yaml") -> Path:
    """``content`` (a mapping, or a study file's text as it is) written to ``folder / name``."""
    path = folder / name
    path.write_text(content if isinstance(content, str) else yaml.safe_dump(content, sort_keys=False), encoding="utf-8")
    return path


def run_cli(*args: str) -> tuple[int, str]:
    """``placement.run.main`` in-process without a progress bar: (exit status, stdout + stderr)."""
    from placement.run import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([*args, "--no-progress"])
    return status, out.getvalue() + err.getvalue()
