"""One study, in order: data → feature indices and sensitivity map → evaluator →
search → reports.  The one place that knows the order (DESIGN.md).

Nothing is written before the data and the indices exist: a bad dataset or a
model failure leaves no folder behind.  Reports are generated into a temporary
folder inside the results folder and moved into place only when all of them
exist, so a failed run never leaves half a report (the study storage, written
trial by trial, is the exception by design: it is what a resumed run continues).
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import optuna
import pandas as pd

from . import robustness, search
from .columns import ATTR_KEY
from .config import StudyConfig, sensitivity_paths
from .data import load_dataset, load_datasets, tire_groups
from .errors import ConfigError, PlacementError, PlacementWarning
from .evaluate import Evaluator, EvaluatorSettings, feature_indices, pooled_indices
from .fitting import available_cores
from .names import NOMINAL_LINER_RADIUS_M, RATED_CONTACT_HALF_LENGTH_M
from .outputs import check_results_dir, discard_results_dir, prepare_results_dir
from .report.early import EarlyFigures, ForkedFigures
from .report.tables import remark_dominance
from .report.writer import ReportInput, draw_front, report_tables, write_reports
from .runs import study_design
from .search import WorkerOptions
from .seeds import study_seeds
from .sensitivity import design, match_design_runs, sensitivity_map, simulate_design
from .storage import StorageSpec, check_storage, resolve
from .tire import TireModel, simulate_line

__all__ = ["StudyResult", "load_data", "population_text", "build_evaluator", "run_study", "REPORT_FILES"]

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
    "figures/power.png",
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
    storage_notes : list of str
        What the storage check did before the run (a file moved aside, a torn
        tail cut), already given to ``log``.
    n_finished : int
        Finished trials of the study (complete, or failed with an evaluated
        set; not the trials lost and retried).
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
    n_finished: int = 0
    storage_notes: list[str] = field(default_factory=list)
    population: str = ""


def _model() -> Any:
    return TireModel()


def load_data(config: StudyConfig) -> tuple[Any, str]:
    """The training/test signals and a one-line description of their source."""
    if config.data.source == "dataset":
        if isinstance(config.data.path, list):
            signals = load_datasets(config.data.path)
            tires = tire_groups(signals)
            n_tires = 1 if tires is None else len(np.unique(tires))
            names = ", ".join(Path(p).name for p in config.data.path)
            return signals, f"datasets {names} ({n_tires} tires), {len(signals)} conditions"
        signals = load_dataset(config.data.path)  # type: ignore[arg-type]
        return signals, f"dataset {Path(str(config.data.path)).name}, {len(signals)} conditions"
    conditions = study_design(config)
    line = config.data.tire_line()
    if line is None:
        signals = _model().simulate(conditions, n_samples=config.data.n_samples)
        return signals, f"embedded tire model, design '{config.data.design.name}' with {len(signals)} conditions on the one nominal tire"
    # Each condition on its own tire of the line: the validation block's tires are, by construction, tires the pool never saw.
    rng = np.random.default_rng(study_seeds(config.seed)["tire_line"])
    signals = simulate_line(conditions, *line, rng=rng, n_samples=config.data.n_samples, model=_model())
    return signals, f"embedded tire model, design '{config.data.design.name}' with {len(signals)} conditions, each on its own tire of the line"


def population_text(config: StudyConfig, n_validation: int) -> str:
    """Which tires the study's numbers describe, in one line (summary.md, the command line, the dashboard)."""
    line = config.data.tire_line()
    if config.data.source == "dataset":
        return f"the dataset's own tires; validated on {n_validation} conditions the search never saw"
    if line is None:
        return f"the one nominal tire (no tire-to-tire spread, no road or sensor disturbance): validated on {n_validation} conditions of that same tire"
    tl, dist = line
    held = f"validated on {n_validation} tires the estimator never saw" if n_validation else "no validation block (evaluation.validation_fraction: 0)"
    spread = ", ".join(f"{k} {t.low:+.0%}..{t.high:+.0%}" if t.distribution == "uniform" else f"{k} sd {t.sd:.0%}" for k, t in tl.spread.items())
    on = [k for k in dist._SWITCHES if getattr(dist, k)]
    return (
        f"the tire line (spread {spread or 'none'}; wear {tl.wear[0]:g}-{tl.wear[1]:g}, {tl.temperature_C[0]:g}-{tl.temperature_C[1]:g} °C, "
        f"leak {tl.leak[0]:+.0%}..{tl.leak[1]:+.0%}; disturbances {', '.join(on) or 'off'}; mean of {dist.n_revolutions} revolutions): {held}"
    )


def sensitivity_runs(config: StudyConfig) -> tuple[Any, str]:
    """The MDRM design runs, in the design's order, and whose tire they are (one line).

    ``sensitivity.source: dataset`` reads the user's own runs of the Gauss nodes
    (``placement design`` lists them) and matches them to the nodes; otherwise the
    embedded model simulates them.
    """
    d = design(config.distributions(), n_nodes=config.sensitivity.n_nodes)
    if config.sensitivity.source == "dataset" and isinstance(config.sensitivity.path, list):
        # Several tires' runs: the named tire's, or (pooled) the first tire's for the 21-area map
        # while the indices average every tire's (study_indices).
        by_tire = tire_runs(config)
        tire = config.sensitivity.tire or "pooled"
        if tire == "pooled" and len(by_tire) > 1:
            first = next(iter(by_tire))
            return by_tire[first], (
                f"MDRM runs from your datasets of tires {', '.join(by_tire)} ({d.n_runs} runs each), indices averaged over the tires; "
                f"the sensitivity map is tire {first}'s"
            )
        tire = next(iter(by_tire)) if tire == "pooled" else tire
        return by_tire[tire], f"MDRM runs from your dataset of tire {tire} ({d.n_runs} runs)"
    if config.sensitivity.source == "dataset":
        path = str(config.sensitivity.path)
        runs = match_design_runs(load_dataset(path), d, source=Path(path).name)
        return runs, f"MDRM runs from your dataset {Path(path).name} ({d.n_runs} runs)"
    runs = simulate_design(d, _model(), n_samples=config.data.n_samples)
    return runs, f"MDRM runs of the embedded tire model ({d.n_runs} runs)"


def tire_runs(config: StudyConfig) -> dict[str, Any]:
    """Each tire's MDRM runs (``sensitivity.path`` as a list), by file stem, in the design's order."""
    d = design(config.distributions(), n_nodes=config.sensitivity.n_nodes)
    return {Path(p).stem: match_design_runs(load_dataset(p), d, source=Path(p).name) for p in sensitivity_paths(config)}


def study_indices(config: StudyConfig, runs: Any) -> pd.DataFrame | None:
    """The first-order indices the inner loop selects by (None with ``selection: none``).

    From ``runs`` (:func:`sensitivity_runs`), or with ``sensitivity.tire: pooled``
    over a list of tires' runs, each tire's own indices averaged
    (``placement.evaluate.pooled_indices``).
    """
    if config.sensitivity.selection != "mdrm":
        return None
    distributions, n_nodes, windows = config.distributions(), config.sensitivity.n_nodes, config.features.windows
    s = config.sensitivity
    if s.source == "dataset" and isinstance(s.path, list) and len(s.path) > 1 and (s.tire or "pooled") == "pooled":
        return pooled_indices(
            {tire: feature_indices(None, distributions, n_nodes=n_nodes, signals=r, windows=windows) for tire, r in tire_runs(config).items()}
        )
    return feature_indices(None, distributions, n_nodes=n_nodes, signals=runs, windows=windows)


def _map_geometry(runs: Any) -> Any:
    """The runs with the geometry the 21-area map needs.

    The map reproduces the paper's Figures 7-8 on the analyst's own FE geometry, so
    it reads the true contact length where the runs carry it; runs without one
    (most exports) are cut at the rated contact length and nominal liner radius.
    """
    derived = runs.derived.copy()
    a = derived["contact_half_length_m"].to_numpy(dtype=float)
    r = derived["liner_radius_m"].to_numpy(dtype=float)
    if np.isfinite(a).all() and np.isfinite(r).all():
        return runs
    derived["contact_half_length_m"] = np.where(np.isfinite(a), a, RATED_CONTACT_HALF_LENGTH_M)
    derived["liner_radius_m"] = np.where(np.isfinite(r), r, NOMINAL_LINER_RADIUS_M)
    return dataclasses.replace(runs, derived=derived)


def evaluation_threads(config: StudyConfig, workers: int = 1) -> int:
    """Threads of one evaluator: ``evaluation.threads``, or with ``auto`` the cores per worker process."""
    threads = config.evaluation.threads
    return max(1, available_cores() // max(1, workers)) if threads == "auto" else int(threads)


def build_evaluator(config: StudyConfig, signals: Any, indices: pd.DataFrame | None, *, workers: int = 1) -> Any:
    """The inner loop for this study (``placement.evaluate.Evaluator``).

    ``workers`` is the number of search processes that will share the machine
    (``--workers``), for ``evaluation.threads: auto``.
    """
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
        threads=evaluation_threads(config, workers),
        fold_models=e.fold_models,
        windows=config.features.windows,
        validation_by=e.validation.by,
        hold_out=None if e.validation.hold_out is None else tuple(e.validation.hold_out),
        n_revolutions=config.data.n_revolutions,
    )
    return Evaluator(signals, config.catalog(), settings, indices=indices)


def validation_tires(evaluator: Any, pareto: pd.DataFrame, baselines: pd.DataFrame) -> pd.DataFrame:
    """Front sets and baselines × held-out tire: the validated error on each tire (``validation_tires.csv``).

    Empty unless the validation block holds out whole tires.  Columns ``set``
    (P1… or the baseline's name), ``kind`` (``front`` or ``baseline``), ``tire``,
    ``n_conditions``, ``mre`` (%) with ``mre_lo``/``mre_hi`` and ``mre_<F>``
    (``Evaluator.validation_by_tire``).
    """
    from .report.tables import short_names

    if not getattr(evaluator, "held_out_tires", None):
        return pd.DataFrame()
    parts = []
    for kind, frame, names in (
        ("front", pareto, short_names(pareto) if len(pareto) else []),
        ("baseline", baselines, list(baselines["name"]) if "name" in baselines.columns else []),
    ):
        if frame.empty or "config_key" not in frame.columns:
            continue
        for name, key in zip(names, frame["config_key"]):
            if not isinstance(key, str) or not key or key == "empty":
                continue
            table = evaluator.validation_by_tire(robustness.set_from_key(key))
            parts.append(table.assign(set=str(name), kind=kind))
    if not parts:
        return pd.DataFrame()
    table = pd.concat(parts, ignore_index=True)
    first = ["set", "kind", "tire", "n_conditions"]
    return table.loc[:, first + [c for c in table.columns if c not in first]]


def _pool_scheme(config: StudyConfig, closed_form: bool, stratified: bool = False) -> str:
    """How the search scores a set inside the pool, in words (``closed_form``: the folds are the pool network's)."""
    e = config.evaluation
    if e.split == "kfold":
        text = f"{e.n_folds}-fold cross-validation"
    else:
        text = f"{round(100 * e.test_fraction)} % hold-out"
    text += f", {e.n_repeats} repeats" if e.n_repeats > 1 else ""
    return text + (" of the pool network, each fold's targets withheld (closed form)" if closed_form else ", refitted per fold") + (
        ", folds stratified on |F|" if stratified else ""
    )


def _peek_storage(spec: StorageSpec) -> Any:
    """An open handle on an existing storage, for reading only; None where there is nothing to read.

    A storage file that does not exist yet is not created (nothing is written
    before the data exists); a SQLite file without optuna's tables is not given them.
    """
    import optuna

    from .storage import open_storage

    if spec.kind == "memory":
        return None
    if spec.kind == "rdb":
        return open_storage(spec)
    if spec.path is None or not spec.path.is_file() or spec.path.stat().st_size == 0:
        return None
    if spec.kind == "journal":
        from optuna.storages.journal import JournalFileBackend

        return optuna.storages.JournalStorage(JournalFileBackend(str(spec.path)))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return optuna.storages.RDBStorage(spec.url, skip_table_creation=True, skip_compatibility_check=True)
    except Exception:  # noqa: BLE001 - not optuna's database yet: nothing stored to compare
        return None


def check_stored_study(config: StudyConfig, space: Any, spec: StorageSpec) -> None:
    """Refuse, before any data is simulated, a stored study of this name made with other settings.

    The same test :func:`placement.search.open_study` makes when it resumes (the
    objectives and :func:`placement.search.config_fingerprint`), read without
    writing anything.

    Raises
    ------
    ConfigError
        The stored study was created with different objectives or settings.
    """
    import optuna

    from . import search
    from .storage import dispose

    storage = _peek_storage(spec)
    if storage is None:
        return
    try:
        try:
            names = optuna.get_all_study_names(storage)
        except Exception:  # noqa: BLE001 - an empty or foreign database: nothing stored to compare
            return
        if config.name not in names:
            return
        study = optuna.load_study(study_name=config.name, storage=storage, sampler=optuna.samplers.RandomSampler(seed=0))
        metric_names = config.metric_names()
        if study.metric_names != metric_names or study.user_attrs.get("fingerprint") != search.config_fingerprint(config, space):
            what = "objectives" if study.metric_names != metric_names else "settings that change the scores"
            raise ConfigError(
                f"search: study {config.name!r} in {spec.display} was created with different {what}; "
                "rerun with --fresh to start over, or give the study another name"
            )
    finally:
        dispose(storage)


def run_study(
    config: StudyConfig,
    *,
    storage: StorageSpec | None = None,
    workers: WorkerOptions | None = None,
    report_only: bool = False,
    fresh: bool = False,
    progress: bool = True,
    debug: bool = False,
    log: Callable[[str], None] | None = None,
) -> StudyResult:
    """Run (or resume) a study and write its reports.

    Parameters
    ----------
    config : StudyConfig
        Validated (``placement.config.load_config``), overrides applied.
    storage : StorageSpec, optional
        Where the study lives; default ``placement.storage.resolve`` of
        ``search.storage`` (a journal file in the results folder).
    workers : WorkerOptions, optional
        Worker processes and their heartbeats; default one worker, in this process.
    report_only : bool
        Run no trial: the reports of the stored study (a missing study is refused
        before any work).  The data, the feature indices and the evaluator are
        still built: the robustness columns of the front and the baselines refit
        their sets (``placement.robustness.annotate_front_and_baselines``), and baselines the
        search never reached are evaluated, as after a search.
    fresh : bool
        Delete a stored study of the same name first instead of resuming it.
    progress : bool
        Show the progress bar on stderr.
    debug : bool
        Let figure errors propagate instead of noting them.
    log : callable, optional
        Receives one-line progress messages (stage names and times).

    Returns
    -------
    StudyResult

    Raises
    ------
    PlacementError
        Bad data, a stored study that does not match the study file, a bad storage URL.
    StorageFault
        The storage failed during the search (exit status 1 on the command line).
    """
    say = log or (lambda _msg: None)
    timings: dict[str, float] = {}
    t_start = time.perf_counter()
    options = workers or WorkerOptions()
    if report_only and fresh:
        raise ConfigError("--report-only: cannot be combined with --fresh (it would delete the study it reports)")
    spec = storage or resolve(config.search.storage, results_dir=config.results_dir(), workers=1 if report_only else options.workers)
    space = search.SearchSpace.from_config(config.space, config.catalog())
    # 0. checks that cost nothing, before any data is simulated -----------------
    check_results_dir(config.results_dir(), study=config.name, fresh=fresh)  # a folder we may not write
    stored = None
    storage_notes = check_storage(spec, fresh=fresh and not report_only)  # a file moved aside, a torn tail cut
    for note in storage_notes:
        say(f"placement: {note}")
    if report_only:
        # Before any work: a missing study is a one-line error that costs nothing.
        stored = search.open_stored_study(config, space, spec)
    else:
        if not fresh:
            check_stored_study(config, space, spec)

    # 1. data ------------------------------------------------------------------
    t = time.perf_counter()
    signals, data_text = load_data(config)
    timings["data"] = time.perf_counter() - t
    say(f"data: {data_text} ({timings['data']:.1f} s)")

    # 2. sensitivity: indices for selection, the map for the report ------------
    t = time.perf_counter()
    distributions = config.distributions()
    n_nodes = config.sensitivity.n_nodes
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlacementWarning)
        # The design runs feed both the feature indices and the 21-area map: simulate (or read) once.
        runs, sensitivity_text = sensitivity_runs(config)
        indices = study_indices(config, runs)
        smap = sensitivity_map(None, distributions, statistic=config.sensitivity.statistic, n_nodes=n_nodes, signals=_map_geometry(runs))
    n_sens_warnings = sum(1 for w in caught if issubclass(w.category, PlacementWarning))
    timings["sensitivity"] = time.perf_counter() - t
    say(
        f"sensitivity: {len(indices) if indices is not None else 0} feature indices, map of {len(smap.columns)} areas, "
        f"{sensitivity_text} ({timings['sensitivity']:.1f} s)"
    )

    # 3. evaluator and objective -----------------------------------------------------
    catalog = config.catalog()
    baselines = config.baseline_sets()
    evaluator = build_evaluator(config, signals, indices, workers=options.workers)
    if getattr(evaluator, "stratified_folds", False):
        say(
            f"evaluation: the seed's {config.evaluation.n_folds} folds left one without a condition above mre_threshold; "
            "folds stratified on |F| instead (placement.folds)"
        )
    objective = search.Objective(
        evaluator,
        space,
        catalog,
        metric_names=config.metric_names(),
        budget=config.search.budget,
        max_mre=config.search.max_mre,
        extras=robustness.SearchExtras.from_config(config),
        max_power_uW=config.search.max_power_uW,
        max_radio_kbps=config.search.max_radio_kbps,
        max_harvest_speed_kmh=config.search.max_harvest_speed_kmh,
    )
    validation: dict[str, Any] | None = None
    if evaluator.validation.size:
        validation = {
            "n_pool": int(evaluator.pool.size),
            "n_validation": int(evaluator.validation.size),
            "scheme": _pool_scheme(config, evaluator.closed_form, bool(getattr(evaluator, "stratified_folds", False))),
            "n_bootstrap": int(config.evaluation.n_bootstrap),
            "confidence": float(config.evaluation.confidence),
        }
        if getattr(evaluator, "held_out_tires", None):
            # Whole tires held out: the summary names them (placement.folds.tire_block).
            held = evaluator.signals.tires[evaluator.validation]
            validation["held_out_tires"] = {t: int((held == t).sum()) for t in evaluator.held_out_tires}
            validation["scheme"] += ", every tire wholly in one fold"

    population = population_text(config, int(evaluator.validation.size))
    say(f"population: {population}")

    if stored is None:
        # Every passage the space can reach, measured and extracted ahead on every core
        # (the search would otherwise extract each on first use, in its main thread);
        # workers forked for the search inherit them.
        t = time.perf_counter()
        reach = space.channels(catalog)
        n_ahead = evaluator.extract_passages(reach, processes=available_cores())
        timings["features"] = time.perf_counter() - t
        say(f"features: {n_ahead} passages of {len(reach)} channels measured ahead ({timings['features']:.1f} s)")

    # The figures that need no trial (sensitivity maps, signal sweeps) are drawn by a
    # child process while the search runs (started after the features, which take every
    # core); leaving this block stops it and cleans up.
    with EarlyFigures(config, smap, signals, debug=debug) as early:
        # 4. storage and search (the first writes) -----------------------------------
        out = config.results_dir()
        made_out = prepare_results_dir(out, study=config.name)
        t = time.perf_counter()
        if stored is not None:
            outcome = stored
        else:
            sparse = search.sparse_layouts(
                indices, space, catalog, driving_inputs=config.sensitivity.driving_inputs, targets=config.targets, n=config.search.n_sparse
            )
            try:
                with warnings.catch_warnings():
                    # Placement warnings are counted per evaluation by the evaluator; optuna's
                    # experimental-feature notes are noise in a CLI run.
                    warnings.simplefilter("ignore", PlacementWarning)
                    warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                    outcome = search.run_search(
                        config,
                        objective,
                        spec=spec,
                        options=options,
                        baselines=baselines,
                        sparse=sparse,
                        fresh=fresh,
                        progress=progress,
                        study_attrs={"data": data_text, "validation": validation, "population": population},
                    )
            except PlacementError:
                # A storage that cannot be opened or a study that does not match: leave no
                # empty results folder behind.
                if made_out:
                    discard_results_dir(out)
                raise
        timings["search"] = time.perf_counter() - t
        say(
            f"search: {outcome.n_run} new trials ({outcome.n_before} before), {outcome.n_evaluated} evaluations, "
            f"{outcome.n_duplicates} duplicates" + (f", {outcome.n_lost} lost and retried" if outcome.n_lost else "") + f" ({timings['search']:.1f} s)"
        )

        # 5. reports -------------------------------------------------------------------
        all_trials = outcome.study.get_trials(deepcopy=False)
        reached = {t.user_attrs.get(ATTR_KEY) for t in search.counted_trials(all_trials)}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlacementWarning)
            # Baselines the search did not reach (fewer trials than enqueued): evaluated
            # here, outside the study, so that baselines.csv always has their numbers.
            answers = {name: objective.evaluate_set(s) for name, s in baselines.items() if s.key not in reached}
        facts = {
            "data": data_text,
            "sensitivity_source": sensitivity_text,
            "sampler": config.search.sampler,
            "n_new": outcome.n_run,
            "budget": config.search.budget,
            "sensitivity_undefined": int(getattr(smap.result, "n_undefined", 0)) + int(indices.isna().to_numpy().sum() if indices is not None else 0),
            "sensitivity_warnings": n_sens_warnings,
            "windows": config.features.windows,
            "data_source": config.data.source,
            "population": population,
            "across_line": config.data.source == "model" and config.data.tire_line() is not None,
            "max_mre": config.search.max_mre,
            "threshold": config.sensitivity.threshold,
            "energy": {"max_power_uW": config.search.max_power_uW, "harvest_uW": dict(config.energy.harvest_uW), "radio_mode": config.energy.radio_mode},
        }
        t = time.perf_counter()
        data = ReportInput(
            config=config,
            trials=all_trials,
            baselines=baselines,
            baseline_answers=answers,
            smap=smap,
            signals=signals,
            facts=facts,
            validation=validation,
            storage_url=spec.dashboard_url or "memory",
        )
        tables = report_tables(data)
        trials_frame, front_frame, base_frame = tables.trials, tables.pareto, tables.baselines

        def front_figures(folder: Path, notes: list[str], debug: bool) -> None:
            draw_front(config, trials_frame, front_frame, base_frame, folder, notes, debug=debug, validation=validation)

        # The front's figures need none of the robustness columns: drawn beside them.
        with ForkedFigures(front_figures, wanted=config.report.figures, debug=debug) as front:
            # The robustness columns refit the front's and the baselines' sets (fallbacks, tire variants).
            tables.pareto, tables.baselines, facts["robustness"] = robustness.annotate_front_and_baselines(config, evaluator, tables.pareto, tables.baselines, log=say)
            tables.baselines = remark_dominance(tables.baselines, tables.pareto, objectives=config.metric_names())
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PlacementWarning)
                facts["validation_tires"] = validation_tires(evaluator, tables.pareto, tables.baselines)
            reports = write_reports(data, out, tables=tables, timings=timings, started=t_start, debug=debug, early=early, front=front)
        say(f"reports: {len(reports.files)} files in {out} ({time.perf_counter() - t:.1f} s)")
        return StudyResult(
            out_dir=out,
            trials=reports.trials,
            pareto=reports.pareto,
            baselines=reports.baselines,
            files=reports.files,
            storage_url=spec.display,
            dashboard=reports.dashboard,
            timings=timings,
            n_new=outcome.n_run,
            notes=outcome.notes + reports.notes,
            n_finished=len(search.counted_trials(all_trials)),
            storage_notes=storage_notes,
            population=population,
        )
