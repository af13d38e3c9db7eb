"""Search quality against the limit: the share of the exhaustive Pareto front's hypervolume each sampler reaches.

The landscape is the product's: ``studies/default.yaml`` (extended design, measured
signals, MDRM feature selection with its thresholds and driving inputs, the study
default estimator ``placement.estimator.STUDY_DEFAULT``, 80/20 holdout) with the
design shrunk to ``--n-conditions`` (default 250, i.e. 200 training rows) and the
sensor space shrunk until it can be enumerated on one core in a few minutes:

    7 positions × {accelerometer reading A1+A3, displacement reading U2+U3},
    count 0 or 1  →  2¹⁴ − 1 = 16 383 non-empty sensor sets.

1. Every set is scored once by the study's own ``Evaluator``
   (``placement.pipeline.build_evaluator``), and the table is cached in the temp
   folder under a hash of every setting that changes a score
   (``placement.search.config_fingerprint``), so reruns skip this step.  That
   gives the exact Pareto front of (cost €, test MRE %).
2. NSGA-II, TPE and random search then run the product's search
   (``placement.search.run_search``: its flat encoding, ``make_sampler``, the
   enqueued baselines and MDRM-ranked sparse layouts, the dedup cache) with the
   inner loop replaced by a lookup in that table.  The lookup returns exactly
   what evaluating would, because the evaluator is deterministic per sensor set
   (common random numbers), so the sampler comparison costs seconds.
   The study's baselines (the paper's three models) are projected onto the
   reduced space: a placement keeps its position and type and reads the space's
   axes for that type (Model 2's ``sidewall_l U3`` becomes ``U2+U3``).
3. Hypervolume, 2-D, both objectives minimised, of the trials' front after each
   budget, as a fraction of the exhaustive front's.  Reference point: cost
   1.1 × the most expensive set of the space; error 1.1 × the MRE of the
   cheapest set on the exhaustive front (the best cheapest sensor), errors above
   it clipped (they add nothing).  The primary error axis is log10(MRE): the
   front spans about two decades (≈15 % down to ≈0.2 %), and on a linear axis
   the sub-percent part a design decision is made in would be worth almost
   nothing against the first accelerometer's step; the linear-axis fractions are
   printed too.
   NSGA-II's default population depends on the study's trial count
   (``search.default_population``), so it runs one study per budget, as a user
   setting ``n_trials`` would; TPE and random do not, so their budgets are the
   prefixes of one run.  Several seeds per sampler: mean and worst.
4. Per-trial time, measured in this process: the sampler (in-memory storage,
   lookup as objective), the default SQLite storage (the same NSGA-II study on
   SQLite minus in memory), and one real evaluation (mean over the exhaustive
   scoring; single-threaded BLAS, as the evaluator sets it).

Sampler variants for tuning: ``nsga2:pop=20`` (population, through
``search.population_size`` as a study file would set it), ``nsga2:pop=20,mut=0.1``
(mutation probability per parameter; ``cx=`` crossover probability, ``swap=``
swapping probability; these are not study-file settings, so the bench builds
the ``NSGAIISampler`` itself in place of ``search.make_sampler``).

Run::

    python benchmarks/bench_search.py                      # ~4 min the first time (scoring on one core), then ~25 s
    python benchmarks/bench_search.py --objectives per_force   # cost, MRE Fx, MRE Fy: 3-D hypervolume, same table
    python benchmarks/bench_search.py --seeds 5 --budgets 100 200 400 800
    python benchmarks/bench_search.py --samplers nsga2 nsga2:pop=20 nsga2:pop=20,mut=0.1 random
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence
from unittest import mock

import numpy as np
import optuna
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from placement import search  # noqa: E402
from placement.storage import resolve  # noqa: E402
from placement.config import StudyConfig, parse_config  # noqa: E402
from placement.errors import ConfigError, PlacementWarning  # noqa: E402
from placement.evaluate import EvaluationResult  # noqa: E402
from placement.report.tables import non_dominated  # noqa: E402
from placement.sensors import Placement, SensorSet  # noqa: E402

#: The enumerable sensor space (see the module docstring).
REDUCED_SPACE: dict[str, Any] = {
    "types": ["accelerometer", "displacement"],
    "axes": {"accelerometer": ["13"], "displacement": ["23"]},
    "max_count": 1,
}

#: Sampler options a variant spec may set: spec key → NSGAIISampler keyword.
_NSGA2_OPTIONS: dict[str, str] = {"mut": "mutation_prob", "cx": "crossover_prob", "swap": "swapping_prob"}


# ------------------------------------------------------------------------ pure helpers


def hypervolume_2d(points: np.ndarray, ref: Sequence[float]) -> float:
    """Area dominated by ``points`` and bounded by ``ref``, both objectives minimised.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Objective vectors; rows with NaN, or not strictly better than ``ref`` in
        both objectives, add nothing.
    ref : sequence of 2 floats
        Reference (worst) point.

    Returns
    -------
    float
        In the product of the objectives' units; 0.0 for no contributing point.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    r = np.asarray(ref, dtype=float)
    p = p[np.isfinite(p).all(axis=1) & (p[:, 0] < r[0]) & (p[:, 1] < r[1])]
    if not len(p):
        return 0.0
    # sweep in increasing first objective; each point adds the strip below the best second value so far
    p = p[np.lexsort((p[:, 1], p[:, 0]))]
    best = np.minimum.accumulate(p[:, 1])
    upper = np.concatenate(([r[1]], best[:-1]))
    return float(np.sum((r[0] - p[:, 0]) * np.maximum(upper - best, 0.0)))


def hypervolume(points: np.ndarray, ref: Sequence[float]) -> float:
    """Volume dominated by ``points`` and bounded by ``ref``, all objectives minimised (2 or 3 of them).

    Three objectives are cut into slabs along the first one: between consecutive
    first-objective values the dominated region is the 2-D one of the points
    already passed (O(n² log n), ample for fronts of a few hundred points).

    Parameters
    ----------
    points : array_like, shape (n, m), m in {2, 3}
        Objective vectors; rows with NaN or not strictly better than ``ref``
        everywhere add nothing.
    ref : sequence of m floats

    Returns
    -------
    float
    """
    r = np.asarray(ref, dtype=float).ravel()
    p = np.asarray(points, dtype=float).reshape(-1, len(r))
    if len(r) == 2:
        return hypervolume_2d(p, r)
    if len(r) != 3:
        raise ValueError(f"hypervolume: 2 or 3 objectives, got {len(r)}")
    p = p[np.isfinite(p).all(axis=1) & (p < r).all(axis=1)]
    if not len(p):
        return 0.0
    p = p[non_dominated(p)]
    p = p[np.argsort(p[:, 0], kind="stable")]
    cuts = np.unique(p[:, 0])
    edges = np.append(cuts[1:], r[0])
    return float(sum((hi - lo) * hypervolume_2d(p[p[:, 0] <= lo, 1:], r[1:]) for lo, hi in zip(cuts, edges)))


def error_axis(mre_pct: np.ndarray, scale: str) -> np.ndarray:
    """The error coordinate of the hypervolume: ``log10(MRE %)`` or MRE % itself.

    Parameters
    ----------
    mre_pct : array_like
        Test MRE in %, any shape; must be > 0 for ``"log"`` (0 gives -inf, which
        :func:`hypervolume` drops, so an exact fit cannot inflate the area).
    scale : {"log", "linear"}
    """
    m = np.asarray(mre_pct, dtype=float)
    if scale == "log":
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.log10(m)
    if scale == "linear":
        return m.copy()
    raise ValueError(f"scale: expected 'log' or 'linear', got {scale!r}")


def parse_sampler_spec(spec: str) -> tuple[str, dict[str, float]]:
    """``"nsga2:pop=20,mut=0.1"`` → ``("nsga2", {"pop": 20, "mut": 0.1})``.

    Raises
    ------
    ConfigError
        Unknown sampler or option, or a bad value.
    """
    name, _, rest = spec.partition(":")
    if name not in ("nsga2", "tpe", "random", "gp"):
        raise ConfigError(f"--samplers: unknown sampler {name!r} in {spec!r}; use nsga2, tpe, random or gp")
    options: dict[str, float] = {}
    for item in filter(None, rest.split(",")):
        key, eq, value = item.partition("=")
        if name != "nsga2" or key not in ("pop", *_NSGA2_OPTIONS) or not eq:
            raise ConfigError(f"--samplers: bad option {item!r} in {spec!r}; nsga2 takes pop=INT, mut=P, cx=P, swap=P")
        try:
            options[key] = int(value) if key == "pop" else float(value)
        except ValueError:
            raise ConfigError(f"--samplers: {key} in {spec!r} must be a number, got {value!r}") from None
        if key == "pop" and options[key] < 2 or key != "pop" and not 0.0 <= options[key] <= 1.0:
            raise ConfigError(f"--samplers: {key}={value} in {spec!r} out of range (pop >= 2, probabilities in [0, 1])")
    return name, options


def project(sensor_set: SensorSet, space: search.SearchSpace) -> SensorSet | None:
    """The set moved into ``space``: each placement reads the smallest allowed axis subset holding its axes.

    Placements whose (position, type) is not in the space are dropped; counts are
    clipped to the space's limit.  None when nothing is left.
    """
    out = []
    for pl in sensor_set:
        if (pl.position, pl.sensor) not in space.cells:
            continue
        allowed = [a for a in space.axes[pl.sensor] if set(map(str, pl.axes)) <= set(a)]
        axes = min(allowed, key=len) if allowed else max(space.axes[pl.sensor], key=len)
        out.append(Placement(pl.position, pl.sensor, tuple(int(a) for a in axes), min(pl.count, space.max_count[pl.position])))
    return SensorSet(tuple(out)) if out else None


# --------------------------------------------------------------------- the landscape


def bench_config(study: Path, n_conditions: int) -> StudyConfig:
    """The study file with the design shrunk, the reduced space, projected baselines, in-memory storage, no figures."""
    raw = yaml.safe_load(study.read_text(encoding="utf-8"))
    original = parse_config(raw, base_dir=study.parent, check_data=False)
    raw.setdefault("data", {}).setdefault("design", {})["n"] = n_conditions
    raw["space"] = dict(REDUCED_SPACE)
    raw.setdefault("search", {})["storage"] = "memory"
    raw["report"] = {"figures": False, "signals": False}
    raw["name"] = "bench_search"
    # the study's baselines must lie inside the space to be enqueued: project them (see project())
    space = search.SearchSpace.from_config(parse_config({**raw, "baselines": {}}, base_dir=study.parent, check_data=False).space)
    catalog = original.catalog()
    baselines: dict[str, dict[str, Any]] = {}
    seen: set[str] = set()
    for name, s in original.baseline_sets().items():
        p = project(s, space)
        if p is None or p.key in seen:
            continue
        seen.add(p.key)
        spec: dict[str, Any] = {}
        for pl in p:
            spec.setdefault(pl.position, {"responses": [], "count": pl.count})["responses"] += list(pl.responses(catalog))
        baselines[name if p.key == s.key else f"{name}_projected"] = spec
    raw["baselines"] = baselines
    return parse_config(raw, base_dir=study.parent)


@dataclass
class Landscape:
    """Everything the sampler runs need, built once per process."""

    config: StudyConfig
    space: search.SearchSpace
    table: pd.DataFrame  # config_key, description, cost, mre, mre_<F>, ... (MRE in %)
    meta: dict[str, Any]
    baselines: dict[str, SensorSet]
    sparse: list[SensorSet]


def build_landscape(config: StudyConfig, cache: Path | None, *, rescore: bool = False) -> Landscape:
    """Score every set of the reduced space with the study's evaluator, or read the cached table."""
    from placement.evaluate import feature_indices
    from placement.pipeline import build_evaluator, load_data
    from placement.tire import TireModel

    space = search.SearchSpace.from_config(config.space)
    # the table holds every metric, so the objectives' choice must not change the cache key
    combined = config.model_copy(update={"search": config.search.model_copy(update={"objectives": "combined"})})
    fingerprint = search.config_fingerprint(combined, space)
    path = cache or Path(tempfile.gettempdir()) / f"placement_bench_search_{fingerprint}.csv"
    meta_path = path.with_suffix(".json")
    # the MDRM indices are needed in every run for the sparse layouts the search enqueues; they take < 1 s
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        indices = feature_indices(TireModel(), config.distributions(), n_nodes=config.sensitivity.n_nodes, n_samples=config.data.n_samples)
    sparse = search.sparse_layouts(
        indices, space, config.catalog(), driving_inputs=config.sensitivity.driving_inputs, targets=config.targets, n=config.search.n_sparse
    )
    baselines = config.baseline_sets()
    if path.is_file() and meta_path.is_file() and not rescore:
        meta = json.loads(meta_path.read_text())
        if meta.get("fingerprint") == fingerprint:
            meta["cached"] = str(path)
            return Landscape(config, space, pd.read_csv(path), meta, baselines, sparse)
    signals, _ = load_data(config)
    evaluator = build_evaluator(config, signals, indices)
    rows = []
    total = space.n_configurations() - 1
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        for i, s in enumerate(space.enumerate()):
            r = evaluator.evaluate(s)
            rows.append({"config_key": s.key, "description": r.description, "cost": r.cost, "mre": r.metrics["mre"],
                         **{f"mre_{f}": r.metrics[f"mre_{f}"] for f in config.targets}})
            if i % 2000 == 1999:
                el = time.perf_counter() - t0
                print(f"  scored {i + 1}/{total} sets ({el:.0f} s, ~{el / (i + 1) * (total - i - 1):.0f} s left)", file=sys.stderr, flush=True)
    seconds = time.perf_counter() - t0
    table = pd.DataFrame(rows)
    meta = {"fingerprint": fingerprint, "n_sets": len(rows), "n_conditions": len(signals), "scoring_s": seconds, "eval_s": seconds / len(rows)}
    table.to_csv(path, index=False, float_format="%.10g")
    meta_path.write_text(json.dumps(meta, indent=1))
    meta["cached"] = f"{path} (written now)"
    return Landscape(config, space, table, meta, baselines, sparse)


def verify_table(land: Landscape, n: int, *, seed: int = 0) -> float:
    """Re-score ``n`` random sets of the table with a fresh evaluator; the largest |ΔMRE| in percentage points.

    The evaluator draws each channel's noise from its own seeded stream (common
    random numbers), so a set's score does not depend on what was evaluated
    before: the difference is 0 unless the code or data changed since the table
    was written (then run with ``--rescore``).
    """
    from placement.evaluate import feature_indices
    from placement.pipeline import build_evaluator, load_data
    from placement.tire import TireModel

    if n <= 0:
        return 0.0
    config = land.config
    rng = np.random.default_rng(seed)
    rows = land.table.iloc[rng.choice(len(land.table), size=min(n, len(land.table)), replace=False)]
    wanted = set(rows["config_key"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        indices = feature_indices(TireModel(), config.distributions(), n_nodes=config.sensitivity.n_nodes, n_samples=config.data.n_samples)
        evaluator = build_evaluator(config, load_data(config)[0], indices)
        fresh = {s.key: evaluator.evaluate(s).metrics["mre"] for s in land.space.enumerate() if s.key in wanted}
    return float(np.nanmax(np.abs(rows["mre"].to_numpy() - np.array([fresh[k] for k in rows["config_key"]]))))


# ------------------------------------------------------------------------- searching


class TableEvaluator:
    """The inner loop replaced by a lookup in the exhaustive table (same answers, no fitting)."""

    def __init__(self, table: pd.DataFrame) -> None:
        self._metric_columns = [c for c in table.columns if c == "mre" or c.startswith("mre_")]
        self._rows: dict[str, dict[str, Any]] = table.set_index("config_key").to_dict("index")

    def evaluate(self, sensor_set: SensorSet) -> EvaluationResult:
        row = self._rows[sensor_set.key]
        return EvaluationResult(
            key=sensor_set.key,
            description=sensor_set.describe(),
            cost=float(row["cost"]),
            metrics={k: float(row[k]) for k in self._metric_columns},
            features={},
            fallback={},
            timings={"total": 0.0},
            warnings={},
        )


@contextlib.contextmanager
def _sampler_override(name: str, options: Mapping[str, float]) -> Iterator[None]:
    """Make ``run_search`` build an NSGA-II sampler with options the study file does not expose."""
    extra = {_NSGA2_OPTIONS[k]: v for k, v in options.items() if k in _NSGA2_OPTIONS}
    if not extra:
        yield
        return
    real = search.make_sampler

    def make(sampler: str, *, seed: int, n_trials: int, population_size: int | None = None) -> optuna.samplers.BaseSampler:
        pop = population_size or search.default_population(n_trials)
        return optuna.samplers.NSGAIISampler(population_size=pop, seed=seed, **extra)

    with mock.patch.object(search, "make_sampler", make):
        yield
    assert search.make_sampler is real


def run_sampler(land: Landscape, spec: str, seed: int, n_trials: int, storage: str = "memory") -> tuple[np.ndarray, list[str], float]:
    """One search of ``n_trials`` trials against the table.

    Returns
    -------
    values : ndarray, shape (n_trials, n_objectives)
        (cost €, MRE % …) per trial in trial order; NaN for failed trials.
    keys : list of str, length n_trials
        The trials' ``config_key``.
    seconds_per_trial : float
        Wall time of ``study.optimize`` per trial (sampler + storage + lookup).
    """
    name, options = parse_sampler_spec(spec)
    update = {"sampler": name, "n_trials": n_trials, "population_size": int(options["pop"]) if "pop" in options else None}
    cfg = land.config.model_copy(update={"seed": seed, "search": land.config.search.model_copy(update=update)})
    objective = search.Objective(TableEvaluator(land.table), land.space, cfg.catalog(), metric_names=cfg.metric_names())
    with warnings.catch_warnings(), _sampler_override(name, options):
        warnings.simplefilter("ignore")  # optuna's experimental-feature notes
        out = search.run_search(
            cfg,
            objective,
            spec=resolve(storage, results_dir="."),
            baselines=land.baselines,
            sparse=land.sparse,
            progress=False,
        )
    trials = sorted(out.study.get_trials(deepcopy=False), key=lambda t: t.number)
    nan = (float("nan"),) * len(cfg.metric_names())
    values = np.array([t.values if t.values is not None else nan for t in trials], dtype=float).reshape(len(trials), -1)
    keys = [str(t.user_attrs.get(search.ATTR_KEY, "")) for t in trials]
    return values, keys, out.seconds / max(1, out.n_run)


def budget_dependent(spec: str) -> bool:
    """Whether the sampler's settings depend on the study's trial count (NSGA-II's default population)."""
    name, options = parse_sampler_spec(spec)
    return name == "nsga2" and "pop" not in options


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog="Tables go to stdout, progress to stderr. The method (space, reference point, error axis) is described at the top of benchmarks/bench_search.py.",
    )
    p.add_argument("--study", type=Path, default=ROOT / "studies" / "default.yaml", help="study file whose data, sensitivity, estimator and evaluation are used (default: studies/default.yaml)")
    p.add_argument("--n-conditions", type=int, default=250, help="size of the study's design (default: %(default)s, i.e. 200 training rows at the 80/20 split)")
    p.add_argument("--objectives", choices=["combined", "per_force"], default=None,
                   help="search.objectives: 'combined' (cost, mean MRE; 2-D hypervolume) or 'per_force' (cost, MRE per force; 3-D); default: the study's")
    p.add_argument("--seeds", type=int, default=3, help="searches per sampler and budget (default: %(default)s)")
    p.add_argument("--budgets", type=int, nargs="+", default=[100, 200, 400], help="trial counts at which the front is measured (default: %(default)s)")
    p.add_argument("--samplers", nargs="+", default=["nsga2", "tpe", "random"],
                   help="sampler specs: nsga2, tpe, random, gp, or nsga2:pop=N,mut=P,cx=P,swap=P (default: %(default)s); 'random' is the baseline of the ratios")
    p.add_argument("--table", type=Path, default=None, help="cache file of the exhaustive scores (default: in the temp folder, named by the settings' fingerprint)")
    p.add_argument("--rescore", action="store_true", help="score the space again even if the cache exists")
    p.add_argument("--no-storage", action="store_true", help="skip the SQLite storage timing")
    p.add_argument("--verify", type=int, default=20, metavar="N", help="re-score N random sets of a cached table with a fresh evaluator (default: %(default)s; 0 skips)")
    args = p.parse_args(argv)
    for spec in args.samplers:
        parse_sampler_spec(spec)
    budgets = sorted(set(args.budgets))
    if budgets[0] < 1 or args.seeds < 1 or args.n_conditions < 10:
        p.error("--budgets and --seeds must be >= 1, --n-conditions >= 10")
    optuna.logging.set_verbosity(optuna.logging.ERROR)

    config = bench_config(args.study, args.n_conditions)
    if args.objectives is not None:
        config = config.model_copy(update={"search": config.search.model_copy(update={"objectives": args.objectives})})
    land = build_landscape(config, args.table, rescore=args.rescore)
    table, meta = land.table, land.meta
    names = config.metric_names()  # "cost" then the error objectives, MRE in %
    errors = names[1:]
    print(f"study {args.study.name}: {meta['n_conditions']} conditions, estimator {dict(config.estimator) or 'STUDY_DEFAULT'}, objectives {names}")
    print(f"space: {len(land.space.cells)} cells ({', '.join(f'{t} {a[0]}' for t, a in REDUCED_SPACE['axes'].items())} at 7 positions, count 0-1), {meta['n_sets']} non-empty sets")
    print(f"exhaustive scoring: {meta['scoring_s']:.0f} s, {1e3 * meta['eval_s']:.2f} ms per evaluation; table {meta['cached']}")
    if "written now" not in meta["cached"] and args.verify > 0:
        diff = verify_table(land, args.verify)
        print(f"cached table checked: {args.verify} random sets re-scored by a fresh evaluator, max |ΔMRE| = {diff:.2g} points"
              + ("" if diff < 1e-6 else "  <-- STALE: rerun with --rescore"))
    print(f"enqueued first: baselines {', '.join(f'{k} [{v.key}]' for k, v in land.baselines.items())}; {len(land.sparse)} sparse layouts")

    finite = table[np.isfinite(table[errors].to_numpy()).all(axis=1)]
    exact = finite[names].to_numpy()
    front_rows = finite[non_dominated(exact)].sort_values(names)
    front = front_rows[names].to_numpy()
    front_keys = set(front_rows["config_key"])
    print(f"\nexhaustive front: {len(front)} sets of {len(finite)} with defined errors ({len(table) - len(finite)} undefined); "
          f"cost {front[:, 0].min():.0f}–{front[:, 0].max():.0f} €")
    print(f"{'cost €':>8}" + "".join(f"{e + ' %':>11}" for e in errors) + "  sensors")
    for _, r in front_rows.iterrows():
        print(f"{r['cost']:>8.0f}" + "".join(f"{r[e]:>11.3f}" for e in errors) + f"  {r['description']}")
    n_sensors = table["config_key"].str.count("[|]") + 1
    print("median MRE by number of sensors: " + ", ".join(f"{k}: {v:.2f} %" for k, v in table.groupby(n_sensors)["mre"].median().items()))

    cheapest = front[front[:, 0] == front[:, 0].min()]
    caps = 1.1 * cheapest[:, 1:].max(axis=0)
    scales = ("log", "linear")

    def to_axes(v: np.ndarray, scale: str) -> np.ndarray:
        return np.column_stack([v[:, 0], error_axis(v[:, 1:], scale)])

    refs = {s: np.concatenate(([1.1 * float(table["cost"].max())], error_axis(caps, s))) for s in scales}
    hv_star = {s: hypervolume(to_axes(front, s), refs[s]) for s in scales}
    print(f"reference point: {refs['linear'][0]:.1f} € (1.1 × the dearest set), "
          + ", ".join(f"{e} {c:.2f} %" for e, c in zip(errors, caps))
          + " (1.1 × the cheapest front sets' worst); error axes log10(MRE %) (primary) and MRE % (linear)")

    n_max = budgets[-1]
    fracs: dict[str, dict[str, np.ndarray]] = {}  # spec → scale → (seeds, budgets)
    found: dict[str, list[int]] = {}
    unique: dict[str, list[int]] = {}
    per_trial: dict[str, float] = {}
    t_search = time.perf_counter()
    for spec in args.samplers:
        f = {s: np.zeros((args.seeds, len(budgets))) for s in scales}
        times, nf, nu = [], [], []
        for seed in range(args.seeds):
            runs = {b: run_sampler(land, spec, seed, b)[0] for b in budgets[:-1]} if budget_dependent(spec) else {}
            values, keys, sec = run_sampler(land, spec, seed, n_max)
            times.append(sec)
            for j, b in enumerate(budgets):
                v = runs.get(b, values[:b])
                for s in scales:
                    f[s][seed, j] = hypervolume(to_axes(v, s), refs[s]) / hv_star[s]
            nf.append(len(set(keys) & front_keys))  # which exhaustive-front sets the n_max run found
            nu.append(len(set(keys) - {"", "empty"}))  # distinct sets it evaluated
        fracs[spec], found[spec], unique[spec], per_trial[spec] = f, nf, nu, float(np.mean(times))
        print(f"  searched {spec}: {args.seeds} seeds ({time.perf_counter() - t_search:.0f} s so far)", file=sys.stderr, flush=True)

    base = fracs.get("random")
    for s in scales:
        title = "log10(MRE) axes, primary" if s == "log" else "linear MRE axes"
        print(f"\nhypervolume reached / exhaustive hypervolume, {title}: mean over {args.seeds} seeds (worst)")
        head = f"{'sampler':<24}" + "".join(f"{f'{b} trials':>17}" for b in budgets) + "".join(f"{f'÷random@{b}':>13}" for b in budgets)
        print(head)
        print("-" * len(head))
        for spec, f in fracs.items():
            cells = "".join(f"{100 * f[s][:, j].mean():>9.1f} % ({100 * f[s][:, j].min():>4.1f})" for j in range(len(budgets)))
            ratios = "".join(
                f"{f[s][:, j].mean() / base[s][:, j].mean():>12.3f}x" if base is not None and base[s][:, j].mean() > 0 else f"{'—':>13}"
                for j in range(len(budgets))
            )
            print(f"{spec:<24}{cells}{ratios}")
    print(f"\nat {n_max} trials: exhaustive-front sets found (of {len(front)}) and distinct sets evaluated, mean over seeds (min–max)")
    for spec in fracs:
        print(f"{spec:<24}front {np.mean(found[spec]):>5.1f} ({min(found[spec])}–{max(found[spec])})   "
              f"distinct {np.mean(unique[spec]):>6.1f} ({min(unique[spec])}–{max(unique[spec])})")

    eval_s = float(meta["eval_s"])
    rows = [(f"sampler {spec} (in memory, {n_max} trials)", v) for spec, v in per_trial.items()]
    if not args.no_storage:
        with tempfile.TemporaryDirectory() as tmp:
            sqlite_s = run_sampler(land, "nsga2", 0, 100, storage=f"sqlite:///{Path(tmp) / 'study.db'}")[2]
            memory_s = run_sampler(land, "nsga2", 0, 100)[2]
        rows.append(("SQLite storage (WAL), NSGA-II 100 trials", sqlite_s - memory_s))
    rows.append(("one evaluation (real inner loop)", eval_s))
    print(f"\nper-trial time{'':<29}{'ms/trial':>10}{'÷ evaluation':>14}")
    for label, sec in rows:
        print(f"{label:<43}{1e3 * sec:>10.2f}{sec / eval_s:>14.2f}")

    nsga = fracs.get("nsga2")
    if nsga is not None and base is not None:
        m = nsga["log"].mean(axis=0)
        ok95 = m[-1] >= 0.95
        ahead = bool(np.all(m > base["log"].mean(axis=0)))
        print(f"\ntarget (log axes): NSGA-II >= 95 % within {n_max} trials: {'met' if ok95 else 'NOT met'} ({100 * m[-1]:.1f} %); "
              f"ahead of random at every budget: {'yes' if ahead else 'NO'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
