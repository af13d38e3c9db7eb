"""The runs a study needs from your own FE model or rig, as tables to hand to whoever makes them.

The paper's method is cheap on purpose: a few runs at Gauss nodes give the
sensitivity map (``1 + Σ (mᵢ − 1)`` for the study's ``sensitivity.inputs``), and a
training design gives the estimator its data.  ``placement design study.yaml``
(or ``python -m placement.run study.yaml --design-only``) writes

``mdrm_runs.csv``
    one row per MDRM run: ``run`` (its id), ``line`` (the input whose cut line it
    lies on, ``centre`` for the shared centre run), ``node`` (its index on that
    line), then the operating conditions.  Run these, export them in the long
    format (docs/data-format.md), import them (``placement import``) and point
    ``sensitivity: {source: dataset, path: ...}`` at the dataset;
``training_runs.csv``
    one row per training condition of ``data.design`` (the same conditions, with
    the same seed, that the embedded model would simulate): ``condition`` and the
    operating conditions.  Run, export and import them for ``data: {source:
    dataset, path: ...}``;
``long_format_template.csv`` and ``conditions_template.csv``
    the headers (and a few example rows) that the import expects.

Units are in the column names: ``slip_ratio`` (–, positive driving),
``slip_angle_deg`` (°, positive gives a lateral force toward the L side),
``load_N`` (N), ``pressure_MPa`` (MPa), ``speed_kmh`` (km/h), ``friction`` (–).
Nodes are written exactly (the shortest repr of each float); an export may round them to about
six (the import matches each run to its node within a stated tolerance,
:func:`placement.sensitivity.match_design_runs`).
"""

from __future__ import annotations

import inspect
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from .config import StudyConfig
from .designs import DESIGNS, make_design
from .names import CONDITION_COLUMNS, POSITIONS, RATED_CONDITIONS, RESPONSES
from .seeds import study_seeds
from .sensitivity import design

__all__ = ["study_design", "mdrm_runs_table", "training_runs_table", "write_run_tables", "RUN_FILES"]

#: The files :func:`write_run_tables` writes.
RUN_FILES: tuple[str, ...] = ("mdrm_runs.csv", "training_runs.csv", "long_format_template.csv", "conditions_template.csv")


def study_design(config: StudyConfig) -> pd.DataFrame:
    """The training conditions of ``data.design``, exactly as the study simulates them.

    A sampled design (one whose own default seed is a number) draws from the
    study's ``design`` seed stream unless the study file fixes its seed.
    """
    options = dict(config.data.design.options)
    default_seed = inspect.signature(DESIGNS[config.data.design.name]).parameters.get("seed")
    if default_seed is not None and isinstance(default_seed.default, int) and "seed" not in options:
        options["seed"] = study_seeds(config.seed)["design"]
    return make_design(config.data.design.name, **options)


def mdrm_runs_table(config: StudyConfig) -> pd.DataFrame:
    """The MDRM design of ``sensitivity.inputs`` at ``sensitivity.n_nodes`` Gauss nodes, one row per run."""
    d = design(config.distributions(), n_nodes=config.sensitivity.n_nodes)
    conditions = d.conditions.loc[:, list(CONDITION_COLUMNS)]
    names = list(d.names)
    node = np.zeros(d.n_runs, dtype=int)
    for name, runs in d.line_runs.items():
        for k, r in enumerate(runs):
            if r != 0:
                node[r] = k
    line = ["centre" if i < 0 else names[i] for i in d.line]
    table = pd.DataFrame({"run": np.arange(d.n_runs), "line": line, "node": node})
    return pd.concat([table, conditions.reset_index(drop=True)], axis=1)


def training_runs_table(config: StudyConfig) -> pd.DataFrame:
    """The training design (:func:`study_design`) with a ``condition`` id per row."""
    conditions = study_design(config).loc[:, list(CONDITION_COLUMNS)].reset_index(drop=True)
    conditions.insert(0, "condition", np.arange(len(conditions)))
    return conditions


def _templates() -> tuple[pd.DataFrame, pd.DataFrame]:
    """A few rows of each table the import reads (docs/data-format.md)."""
    angles = [-180.0, -179.296875, 0.0, 179.296875]
    signals = pd.DataFrame(
        [(0, POSITIONS[3], RESPONSES[0], a, v) for a, v in zip(angles, [1187.3, 1187.2, 3.1, 1187.4])]
        + [(0, POSITIONS[1], "LE2", a, v) for a, v in zip(angles, [1.2e-4, 1.2e-4, -2.1e-3, 1.2e-4])],
        columns=["condition", "position", "response", "angle_deg", "value"],
    )
    rated = {c: RATED_CONDITIONS[c] for c in CONDITION_COLUMNS}
    conditions = pd.DataFrame(
        [{"condition": 0, **rated, "Fx": 0.0, "Fy": 0.0, "Fz": rated["load_N"], "spin_rad_s": 63.1}],
    )
    return signals, conditions


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    """Write atomically (a temporary file renamed), so a failure leaves no half file."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            frame.to_csv(fh, index=False)  # shortest repr: round-trips every float exactly
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_run_tables(config: StudyConfig, out: str | os.PathLike) -> list[Path]:
    """Write :data:`RUN_FILES` into ``out`` (created if missing); returns the paths."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    signals, conditions = _templates()
    frames = {
        "mdrm_runs.csv": mdrm_runs_table(config),
        "training_runs.csv": training_runs_table(config),
        "long_format_template.csv": signals,
        "conditions_template.csv": conditions,
    }
    paths = []
    for name in RUN_FILES:
        path = folder / name
        _write_csv(frames[name], path)
        paths.append(path)
    return paths
