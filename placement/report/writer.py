"""Every report file of a study, written from its tables in one call.

:func:`write_reports` turns the study's trials (and the baseline answers the
search did not reach) into ``trials.csv``, ``pareto.csv``, ``baselines.csv``,
``features.csv``, ``sensitivity.csv``, ``study.yaml``, ``summary.md`` and the
figures.  They are generated into a temporary folder inside the results folder
and moved into place only when all of them exist, so a failed run never leaves
half a report.
"""

from __future__ import annotations

import os
import shutil
import shlex
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import pandas as pd
import yaml

from ..config import StudyConfig
from ..sensors import SensorSet

__all__ = ["ReportInput", "Tables", "Reports", "draw_front", "report_tables", "write_reports"]


@dataclass
class ReportInput:
    """What the reports are made of (no live objects beyond the figures' data source).

    Attributes
    ----------
    config : StudyConfig
    trials : sequence of FrozenTrial
        Every trial of the study.
    baselines : mapping name → SensorSet
    baseline_answers : mapping name → dict
        User attributes of baselines the search did not reach (evaluated
        outside the study), by name; a baseline missing from both the trials
        and this mapping is reported without numbers.
    smap : sensitivity map
        ``placement.sensitivity.sensitivity_map``'s result.
    signals : Signals or None
        The study's data, for the signal figures of a dataset study.
    facts : dict
        What ``summary.md`` states about the run (``report.summary.summary_markdown``).
    validation : dict or None
        Pool and validation block sizes and scheme, for the figures and the summary.
    storage_url : str
        Password masked; ``memory`` for none.
    """

    config: StudyConfig
    trials: Sequence[Any]
    baselines: Mapping[str, SensorSet]
    baseline_answers: Mapping[str, Mapping[str, Any]]
    smap: Any
    signals: Any
    facts: dict[str, Any]
    validation: Mapping[str, Any] | None
    storage_url: str


@dataclass
class Tables:
    """The three tables of a study, before they are written (:func:`report_tables`)."""

    trials: pd.DataFrame
    pareto: pd.DataFrame
    baselines: pd.DataFrame


@dataclass
class Reports:
    """What :func:`write_reports` wrote."""

    trials: pd.DataFrame
    pareto: pd.DataFrame
    baselines: pd.DataFrame
    files: list[Path]
    dashboard: str | None
    notes: list[str] = field(default_factory=list)


def _paper_reference(baselines: Mapping[str, SensorSet]) -> dict[str, dict[str, Any]]:
    """Table 5 of the paper beside each baseline that is one of its models."""
    from ..paper import PAPER_TABLE5_MRE_PCT, paper_model_of

    out: dict[str, dict[str, Any]] = {}
    for name, s in baselines.items():
        model = paper_model_of(s)
        if model is not None:
            out[name] = {"paper_model": model, **{f"paper_mre_{f}_pct": v for f, v in PAPER_TABLE5_MRE_PCT[model].items()}}
    return out


def _masked_dump(config: StudyConfig) -> dict[str, Any]:
    """The config as written to the report, with a storage password masked."""
    dump = config.model_dump(mode="json")
    if dump.get("search", {}).get("storage"):
        from ..storage import mask_url

        dump["search"]["storage"] = mask_url(str(dump["search"]["storage"]))
    return dump


def _move_into(tmp: Path, out: Path) -> list[Path]:
    """Move every file of ``tmp`` into ``out`` (replacing), folders merged; returns the paths."""
    moved = []
    for src in sorted(tmp.rglob("*")):
        if src.is_dir():
            continue
        dst = out / src.relative_to(tmp)
        dst.parent.mkdir(parents=True, exist_ok=True)
        os.replace(src, dst)
        moved.append(dst)
    return moved


def report_tables(data: ReportInput) -> Tables:
    """``trials``, ``pareto`` and ``baselines`` of a study from its trials and baseline answers."""
    from .tables import baselines_frame, pareto_frame, trial_row, trials_frame

    config = data.config
    trials = trials_frame(data.trials, targets=config.targets)
    objectives = config.metric_names()
    pareto = pareto_frame(trials, objectives=objectives)
    rows: dict[str, dict[str, Any]] = {}
    first_by_key = trials[trials["duplicate_of"].isna() & (trials["config_key"] != "")].drop_duplicates("config_key").set_index("config_key")
    for name, s in data.baselines.items():
        if s.key in first_by_key.index:
            r = first_by_key.loc[s.key]
            rows[name] = {"number": int(r["number"]), **{c: s.key if c == "config_key" else r[c] for c in trial_row({}, targets=config.targets)}}
        else:  # not reached by the search (fewer trials than enqueued)
            attrs = dict(data.baseline_answers.get(name, {"config_key": s.key}))
            rows[name] = {"number": pd.NA, **trial_row(attrs, targets=config.targets)}
    base = baselines_frame(rows, pareto, objectives=objectives, reference=_paper_reference(data.baselines))
    return Tables(trials=trials, pareto=pareto, baselines=base)


def write_reports(
    data: ReportInput,
    out: Path,
    *,
    tables: Tables | None = None,
    timings: dict[str, float],
    started: float | None = None,
    debug: bool = False,
    early: Any = None,
    front: Any = None,
) -> Reports:
    """Write every report file of a study into ``out``.

    Parameters
    ----------
    data : ReportInput
    out : Path
        The results folder (exists).
    tables : Tables, optional
        The tables to write (default :func:`report_tables` of ``data``; the
        pipeline adds the robustness columns first).
    timings : dict
        Seconds per stage so far; ``reports`` is added, and ``total`` when
        ``started`` is given.
    started : float, optional
        ``time.perf_counter()`` at the start of the study, for ``total``.
    debug : bool
        Let figure errors propagate instead of noting them.
    early : EarlyFigures, optional
        The search-independent figures, started before the search
        (:mod:`placement.report.early`).
    front : ForkedFigures, optional
        The front's figures (:func:`draw_front`), started once the front was known.

    Returns
    -------
    Reports
    """
    from .sensitivity import write_sensitivity_csv
    from .summary import summary_markdown, write_summary
    from .tables import features_frame

    config = data.config
    t = time.perf_counter()
    tables = tables or report_tables(data)
    trials, pareto, base = tables.trials, tables.pareto, tables.baselines

    notes: list[str] = []
    dashboard = None if data.storage_url == "memory" else f"optuna-dashboard {shlex.quote(data.storage_url)}"  # a path with spaces
    tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
    try:
        (tmp / "figures").mkdir()
        trials.to_csv(tmp / "trials.csv", index=False, float_format="%.6g")
        pareto.to_csv(tmp / "pareto.csv", index=False, float_format="%.6g")
        base.to_csv(tmp / "baselines.csv", index=False, float_format="%.6g")
        # The selected features of the front and the baselines, apart from the numbers.
        pd.concat([features_frame(pareto, targets=config.targets), features_frame(base, targets=config.targets)], ignore_index=True).to_csv(
            tmp / "features.csv", index=False
        )
        write_sensitivity_csv(data.smap, tmp / "sensitivity.csv")
        by_tire = data.facts.get("validation_tires")
        if isinstance(by_tire, pd.DataFrame) and len(by_tire):
            by_tire.to_csv(tmp / "validation_tires.csv", index=False, float_format="%.6g")  # whole tires held out
        (tmp / "study.yaml").write_text(
            "# The study as run, every default filled in (placement.config).\n" + yaml.safe_dump(_masked_dump(config), sort_keys=False, allow_unicode=True),
            encoding="utf-8",
        )
        if config.report.figures:
            _figures(config, trials, pareto, base, data.smap, data.signals, tmp / "figures", notes, debug=debug, validation=data.validation, early=early, front=front)
        timings["reports"] = time.perf_counter() - t
        if started is not None:
            timings["total"] = time.perf_counter() - started
        text = summary_markdown(
            name=config.name,
            description=config.description,
            targets=config.targets,
            trials=trials,
            pareto=pareto,
            baselines=base,
            facts={**data.facts, "validation": data.validation, "storage": data.storage_url},
            timings=timings,
            dashboard=dashboard,
        )
        if notes:
            text += "\n## Notes\n\n" + "\n".join(f"- {n}" for n in notes) + "\n"
        write_summary(tmp / "summary.md", text)
        files = _move_into(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return Reports(trials=trials, pareto=pareto, baselines=base, files=files, dashboard=dashboard, notes=notes)


def _figures(
    config: StudyConfig,
    trials: pd.DataFrame,
    pareto: pd.DataFrame,
    baselines: pd.DataFrame,
    smap: Any,
    signals: Any,
    folder: Path,
    notes: list[str],
    *,
    debug: bool,
    validation: Mapping[str, Any] | None = None,
    early: Any = None,
    front: Any = None,
) -> None:
    """Every figure; one that fails is noted (and raised with ``debug``), the rest still drawn.

    ``early`` (:class:`~placement.report.early.EarlyFigures`) holds the figures
    that do not depend on the search, drawn while it ran, and ``front``
    (:class:`~placement.report.early.ForkedFigures` of :func:`draw_front`) the
    front's, drawn while the robustness columns were computed; without them they
    are drawn here.
    """
    from .early import draw_search_independent

    if front is not None:
        front.collect(folder, notes, debug=debug)
    else:
        draw_front(config, trials, pareto, baselines, folder, notes, debug=debug, validation=validation)
    if early is not None:
        early.collect(folder, notes, debug=debug)
    else:
        draw_search_independent(config, smap, signals, folder, notes, debug=debug)


def draw_front(
    config: StudyConfig,
    trials: pd.DataFrame,
    pareto: pd.DataFrame,
    baselines: pd.DataFrame,
    folder: Path,
    notes: list[str],
    *,
    debug: bool,
    validation: Mapping[str, Any] | None = None,
) -> None:
    """The figures of the search's answer: cost against error, and positions and types on the front.

    They read the trials, the front and the baselines but none of the robustness
    columns, so they can be drawn while those are computed.  A figure that fails
    is a line in ``notes`` (raised with ``debug``).
    """
    from .early import try_figure
    from .figures import plot_pareto, plot_position_type_frequency, plot_power

    def attempt(what: str, fn: Callable[[], Any]) -> None:
        try_figure(what, fn, notes, debug=debug)

    attempt("pareto", lambda: plot_pareto(trials, pareto, baselines, folder / "pareto.png", budget=config.search.budget, title=f"{config.name}: cost against error", validation=validation))
    attempt(
        "power",
        lambda: plot_power(
            pareto, folder / "power.png", max_power_uW=config.search.max_power_uW, harvest_uW=dict(config.energy.harvest_uW), title=f"{config.name}: error against power"
        ),
    )
    attempt(
        "position_type_frequency",
        lambda: plot_position_type_frequency(pareto, folder / "position_type_frequency.png", types=config.space.types, positions=config.space.positions),
    )
