"""One study, in order: data → feature indices and sensitivity map → evaluator →
search → reports.  The one place that knows the order (DESIGN.md).

Nothing is written before the data and the indices exist: a bad dataset or a
model failure leaves no folder behind.  Reports are generated into a temporary
folder inside the results folder and moved into place only when all of them
exist, so a failed run never leaves half a report (the study storage, written
trial by trial, is the exception by design: it is what a resumed run continues).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd
import yaml

from .config import StudyConfig
from .errors import PlacementError, PlacementWarning
from .outputs import check_results_dir, discard_results_dir, prepare_results_dir
from .sensors import SensorSet

__all__ = ["StudyResult", "load_data", "build_evaluator", "run_study", "REPORT_FILES"]

#: The files every finished study has in its results folder (figures as globs).
REPORT_FILES: tuple[str, ...] = (
    "trials.csv",
    "pareto.csv",
    "baselines.csv",
    "sensitivity.csv",
    "summary.md",
    "features.csv",
    "study.yaml",
    "figures/pareto.png",
    "figures/position_type_frequency.png",
    "figures/sensitivity_*.png",
    "figures/signals_*.png",
)


@dataclass
class StudyResult:
    """What :func:`run_study` produced.

    Attributes
    ----------
    out_dir : Path
        The results folder.
    trials, pareto, baselines : DataFrame
        The tables as written.
    files : list of Path
        Every report file written.
    storage_url : str
        Display URL (password masked).
    dashboard : str or None
        The optuna-dashboard command.
    timings : dict
        Seconds per stage.
    n_new : int
        Trials run in this call (0 when the study was already complete).
    notes : list of str
        Non-fatal problems (a figure that could not be drawn).
    """

    out_dir: Path
    trials: pd.DataFrame
    pareto: pd.DataFrame
    baselines: pd.DataFrame
    files: list[Path]
    storage_url: str
    dashboard: str | None
    timings: dict[str, float]
    n_new: int
    notes: list[str] = field(default_factory=list)


def _model() -> Any:
    from .tire import TireModel

    return TireModel()


def load_data(config: StudyConfig) -> tuple[Any, str]:
    """The training/test signals and a one-line description of their source."""
    if config.data.source == "dataset":
        from .data import load_dataset

        signals = load_dataset(config.data.path)  # type: ignore[arg-type]
        return signals, f"dataset {Path(str(config.data.path)).name}, {len(signals)} conditions"
    from .runs import study_design

    conditions = study_design(config)
    signals = _model().simulate(conditions, n_samples=config.data.n_samples)
    return signals, f"embedded tire model, design '{config.data.design.name}' with {len(signals)} conditions"


def sensitivity_runs(config: StudyConfig) -> tuple[Any, str]:
    """The MDRM design runs, in the design's order, and whose tire they are (one line).

    ``sensitivity.source: dataset`` reads the user's own runs of the Gauss nodes
    (``placement design`` lists them) and matches them to the nodes; otherwise the
    embedded model simulates them.
    """
    from .sensitivity import design, match_design_runs, simulate_design

    d = design(config.distributions(), n_nodes=config.sensitivity.n_nodes)
    if config.sensitivity.source == "dataset":
        from .data import load_dataset

        path = str(config.sensitivity.path)
        runs = match_design_runs(load_dataset(path), d, source=Path(path).name)
        return runs, f"MDRM runs from your dataset {Path(path).name} ({d.n_runs} runs)"
    runs = simulate_design(d, _model(), n_samples=config.data.n_samples)
    return runs, f"MDRM runs of the embedded tire model ({d.n_runs} runs)"


def _map_geometry(runs: Any) -> Any:
    """The runs with the geometry the 21-area map needs.

    The map reproduces the paper's Figures 7-8 on the analyst's own FE geometry, so
    it reads the true contact length where the runs carry it; runs without one
    (most exports) are cut at the rated contact length and nominal liner radius.
    """
    import dataclasses

    from .names import NOMINAL_LINER_RADIUS_M, RATED_CONTACT_HALF_LENGTH_M

    derived = runs.derived.copy()
    a = derived["contact_half_length_m"].to_numpy(dtype=float)
    r = derived["liner_radius_m"].to_numpy(dtype=float)
    if np.isfinite(a).all() and np.isfinite(r).all():
        return runs
    derived["contact_half_length_m"] = np.where(np.isfinite(a), a, RATED_CONTACT_HALF_LENGTH_M)
    derived["liner_radius_m"] = np.where(np.isfinite(r), r, NOMINAL_LINER_RADIUS_M)
    return dataclasses.replace(runs, derived=derived)


def build_evaluator(config: StudyConfig, signals: Any, indices: pd.DataFrame | None) -> Any:
    """The inner loop for this study (``placement.evaluate.Evaluator``)."""
    from .evaluate import Evaluator, EvaluatorSettings
    from .seeds import study_seeds

    s = config.sensitivity
    e = config.evaluation
    seeds = study_seeds(config.seed)
    settings = EvaluatorSettings(
        targets=tuple(config.targets),
        driving_inputs={k: tuple(v) for k, v in s.driving_inputs.items()},
        selection=s.selection,
        threshold=s.threshold,
        fallback_k=s.fallback_k,
        estimator=dict(config.estimator),
        split=e.split,
        test_fraction=e.test_fraction,
        n_repeats=e.n_repeats,
        n_folds=e.n_folds,
        mre_threshold=e.mre_threshold,
        noise=e.noise,
        seed=seeds["evaluation"],
        validation_fraction=e.validation_fraction,
        validation_seed=seeds["validation"],
        n_bootstrap=e.n_bootstrap,
        confidence=e.confidence,
        windows=config.features.windows,
    )
    return Evaluator(signals, config.catalog(), settings, indices=indices)


def _paper_reference(baselines: Mapping[str, SensorSet]) -> dict[str, dict[str, float]]:
    """Table 5 of the paper beside each baseline that is one of its models."""
    try:
        from .evaluate import PAPER_MODELS, PAPER_TABLE5_MRE_PCT
    except ImportError:
        return {}
    by_key = {s.key: name for name, s in PAPER_MODELS.items()}
    out = {}
    for name, s in baselines.items():
        model = by_key.get(s.key)
        if model is not None:
            out[name] = {"paper_model": model, **{f"paper_mre_{f}_pct": v for f, v in PAPER_TABLE5_MRE_PCT[model].items()}}
    return out


def _pool_scheme(config: StudyConfig) -> str:
    """How the search scores a set inside the pool, in words."""
    e = config.evaluation
    if e.split == "kfold":
        text = f"{e.n_folds}-fold cross-validation"
    else:
        text = f"{round(100 * e.test_fraction)} % hold-out"
    return text + (f", {e.n_repeats} repeats" if e.n_repeats > 1 else "")


def _masked_dump(config: StudyConfig) -> dict[str, Any]:
    """The config as written to the report, with a storage password masked."""
    dump = config.model_dump(mode="json")
    if dump.get("search", {}).get("storage"):
        from .storage import mask_url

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


def run_study(
    config: StudyConfig,
    *,
    fresh: bool = False,
    progress: bool = True,
    debug: bool = False,
    log: Callable[[str], None] | None = None,
    make_storage: Callable[..., tuple[Any, str]] | None = None,
    search_fn: Callable[..., Any] | None = None,
) -> StudyResult:
    """Run (or resume) a study and write its reports.

    Parameters
    ----------
    config : StudyConfig
        Validated (``placement.config.load_config``), overrides applied.
    fresh : bool
        Delete a stored study of the same name first instead of resuming it.
    progress : bool
        Show the progress bar on stderr.
    debug : bool
        Let figure errors propagate instead of noting them.
    log : callable, optional
        Receives one-line progress messages (stage names and times).
    make_storage : callable, optional
        Replaces ``search.make_storage`` (same signature); ``placement.workers``
        gives journal/RDB storages with study locks.
    search_fn : callable, optional
        Replaces ``search.run_search`` (same signature): several workers
        (``placement.workers.make_search``) or none (``report_only_search``).

    Returns
    -------
    StudyResult

    Raises
    ------
    PlacementError
        Bad data, a stored study that does not match the study file, a bad storage URL.
    """
    import optuna

    from . import robustness, search
    from .report.tables import baselines_frame, features_frame, pareto_frame, trial_row, trials_frame

    say = log or (lambda _msg: None)
    timings: dict[str, float] = {}
    t_start = time.perf_counter()

    # 1. data ------------------------------------------------------------------
    check_results_dir(config.results_dir())  # a folder we may not write: refused before any work
    t = time.perf_counter()
    signals, data_text = load_data(config)
    timings["data"] = time.perf_counter() - t
    say(f"data: {data_text} ({timings['data']:.1f} s)")

    # 2. sensitivity: indices for selection, the map for the report ------------
    t = time.perf_counter()
    distributions = config.distributions()
    from .evaluate import feature_indices
    from .sensitivity import sensitivity_map

    n_nodes = config.sensitivity.n_nodes
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlacementWarning)
        # The design runs feed both the feature indices and the 21-area map: simulate (or read) once.
        runs, sensitivity_text = sensitivity_runs(config)
        indices = (
            feature_indices(None, distributions, n_nodes=n_nodes, signals=runs, windows=config.features.windows) if config.sensitivity.selection == "mdrm" else None
        )
        smap = sensitivity_map(None, distributions, statistic=config.sensitivity.statistic, n_nodes=n_nodes, signals=_map_geometry(runs))
    n_sens_warnings = sum(1 for w in caught if issubclass(w.category, PlacementWarning))
    timings["sensitivity"] = time.perf_counter() - t
    say(
        f"sensitivity: {len(indices) if indices is not None else 0} feature indices, map of {len(smap.columns)} areas, "
        f"{sensitivity_text} ({timings['sensitivity']:.1f} s)"
    )

    # 3. evaluator and search space ---------------------------------------------
    evaluator = build_evaluator(config, signals, indices)
    catalog = config.catalog()
    space = search.SearchSpace.from_config(config.space)
    baselines = config.baseline_sets()
    sparse = search.sparse_layouts(
        indices,
        space,
        catalog,
        driving_inputs=config.sensitivity.driving_inputs,
        targets=config.targets,
        n=config.search.n_sparse,
    )
    objective = search.Objective(
        evaluator,
        space,
        catalog,
        metric_names=config.metric_names(),
        budget=config.search.budget,
        max_mre=config.search.max_mre,
        extras=robustness.SearchExtras.from_config(config),
    )

    # 4. storage and search (the first writes) -----------------------------------
    out = config.results_dir()
    made_out = prepare_results_dir(out)
    try:
        storage, storage_url = (make_storage or search.make_storage)(config.search.storage, default_path=out / "study.db")
    except PlacementError:
        # A bad storage URL: leave no empty results folder behind.
        if made_out:
            discard_results_dir(out)
        raise
    t = time.perf_counter()
    with warnings.catch_warnings():
        # Placement warnings are counted per evaluation by the evaluator; optuna's
        # experimental-feature notes are noise in a CLI run.
        warnings.simplefilter("ignore", PlacementWarning)
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        outcome = (search_fn or search.run_search)(
            config,
            objective,
            storage,
            storage_url=storage_url,
            baselines=baselines,
            sparse=sparse,
            fresh=fresh,
            progress=progress,
        )
    timings["search"] = time.perf_counter() - t
    say(
        f"search: {outcome.n_run} new trials ({outcome.n_before} before), {outcome.n_evaluated} evaluations, "
        f"{outcome.n_duplicates} duplicates ({timings['search']:.1f} s)"
    )

    # 5. reports, into a temporary folder first --------------------------------
    t = time.perf_counter()
    study = outcome.study
    trials = trials_frame(study.get_trials(deepcopy=False), targets=config.targets)
    objectives = config.metric_names()
    pareto = pareto_frame(trials, objectives=objectives)
    rows: dict[str, dict[str, Any]] = {}
    first_by_key = trials[trials["duplicate_of"].isna() & (trials["config_key"] != "")].drop_duplicates("config_key").set_index("config_key")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        for name, s in baselines.items():
            if s.key in first_by_key.index:
                r = first_by_key.loc[s.key]
                rows[name] = {"number": int(r["number"]), **{c: s.key if c == "config_key" else r[c] for c in trial_row({}, targets=config.targets)}}
            else:  # not reached by the search (fewer trials than enqueued): evaluate now
                attrs = objective._answer(s, -1).attrs
                rows[name] = {"number": pd.NA, **trial_row(attrs, targets=config.targets)}
    base = baselines_frame(rows, pareto, objectives=objectives, reference=_paper_reference(baselines))
    pareto, base, robust_facts = robustness.report_tables(config, evaluator, pareto, base, log=say)

    notes: list[str] = []
    validation = None
    if evaluator.validation.size:
        validation = {
            "n_pool": int(evaluator.pool.size),
            "n_validation": int(evaluator.validation.size),
            "scheme": _pool_scheme(config),
            "n_bootstrap": int(config.evaluation.n_bootstrap),
            "confidence": float(config.evaluation.confidence),
        }
    tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
    try:
        (tmp / "figures").mkdir()
        trials.to_csv(tmp / "trials.csv", index=False, float_format="%.6g")
        pareto.to_csv(tmp / "pareto.csv", index=False, float_format="%.6g")
        base.to_csv(tmp / "baselines.csv", index=False, float_format="%.6g")
        # The selected features of the front and the baselines, apart from the numbers.
        pd.concat(
            [features_frame(pareto, targets=config.targets), features_frame(base, targets=config.targets)], ignore_index=True
        ).to_csv(tmp / "features.csv", index=False)
        from .report.sensitivity import write_sensitivity_csv

        write_sensitivity_csv(smap, tmp / "sensitivity.csv")
        (tmp / "study.yaml").write_text(
            "# The study as run, every default filled in (placement.config).\n"
            + yaml.safe_dump(_masked_dump(config), sort_keys=False, allow_unicode=True),
            encoding="utf-8",
        )
        if config.report.figures:
            _figures(config, trials, pareto, base, smap, signals, tmp / "figures", notes, debug=debug, validation=validation)
        dashboard = None
        if storage_url != "memory":
            dashboard = f"optuna-dashboard {storage_url}"
        timings["reports"] = time.perf_counter() - t
        timings["total"] = time.perf_counter() - t_start
        from .report.summary import summary_markdown, write_summary

        facts = {
            "data": data_text,
            "sensitivity_source": sensitivity_text,
            "sampler": config.search.sampler,
            "n_new": outcome.n_run,
            "budget": config.search.budget,
            "sensitivity_undefined": int(getattr(smap.result, "n_undefined", 0)) + int(indices.isna().to_numpy().sum() if indices is not None else 0),
            "sensitivity_warnings": n_sens_warnings,
            "storage": storage_url,
            "validation": validation,
            "windows": config.features.windows,
            "data_source": config.data.source,
            "max_mre": config.search.max_mre,
            "threshold": config.sensitivity.threshold,
            "robustness": robust_facts,
        }
        text = summary_markdown(
            name=config.name,
            description=config.description,
            targets=config.targets,
            trials=trials,
            pareto=pareto,
            baselines=base,
            facts=facts,
            timings=timings,
            dashboard=dashboard,
        )
        if notes:
            text += "\n## Notes\n\n" + "\n".join(f"- {n}" for n in notes) + "\n"
        write_summary(tmp / "summary.md", text)
        files = _move_into(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    say(f"reports: {len(files)} files in {out} ({time.perf_counter() - t:.1f} s)")
    return StudyResult(
        out_dir=out,
        trials=trials,
        pareto=pareto,
        baselines=base,
        files=files,
        storage_url=storage_url,
        dashboard=dashboard,
        timings=timings,
        n_new=outcome.n_run,
        notes=notes,
    )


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
) -> None:
    """Every figure; one that fails is noted (and raised with ``debug``), the rest still drawn."""
    from .report.figures import plot_pareto, plot_position_type_frequency

    def attempt(what: str, fn: Callable[[], Any]) -> None:
        try:
            fn()
        except Exception as exc:  # a figure must not cost the engineer the study
            if debug:
                raise
            notes.append(f"figure {what} not drawn: {exc.__class__.__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")
            traceback.clear_frames(exc.__traceback__)

    attempt("pareto", lambda: plot_pareto(trials, pareto, baselines, folder / "pareto.png", budget=config.search.budget, title=f"{config.name}: cost against error", validation=validation))
    attempt(
        "position_type_frequency",
        lambda: plot_position_type_frequency(pareto, folder / "position_type_frequency.png", types=config.space.types, positions=config.space.positions),
    )

    def sensitivity() -> None:
        from .report.sensitivity import plot_sensitivity

        # First-order index of the targets' main driving inputs (the paper's Figures 7-8),
        # which is what the feature selection reads; then every input's map, one file each.
        main_inputs = [config.sensitivity.driving_inputs[f][0] for f in config.targets if config.sensitivity.driving_inputs.get(f)]
        inputs = [i for i in dict.fromkeys(main_inputs) if i in config.sensitivity.inputs] or None
        plot_sensitivity(smap, folder / "sensitivity_S.png", value="S", inputs=inputs, title=f"{config.name}: first-order MDRM index S")
        for name in config.sensitivity.inputs:
            plot_sensitivity(
                smap, folder / f"sensitivity_S_{name}.png", value="S", inputs=[name], title=f"{config.name}: first-order MDRM index S of {name}"
            )

    attempt("sensitivity", sensitivity)
    if config.report.signals:

        def signal_figures() -> None:
            from .report.signals import plot_signals

            # The paper's Figures 9-12 need pure slip sweeps: the model simulates them;
            # a dataset is drawn as it is (its sweep rows, if it has them).
            source = _model() if config.data.source == "model" else signals
            plot_signals(source, path=folder / "signals")

        attempt("signals", signal_figures)


