"""Search quality: the share of the best-known (or exhaustive) Pareto front's log-hypervolume each method reaches.

Two modes.

``--landscape full`` (default): the study's own space and scoring (``studies/default.yaml``:
21 cells, counts 0-2, ~5e24 sets; its data, MDRM selection, estimator, pool k-fold score and
validation block through ``placement.pipeline.load_data``/``build_evaluator``).  Methods: the
local-search sampler (``local``), NSGA-II, TPE and random search through the product's
``run_search`` (baselines and sparse layouts enqueued, dedup cache); greedy forward selection
and greedy forward-backward (cost-efficiency: log10 MRE drop per euro); PySensors QR and CCQR
on the feature bank of every channel (optional extra ``peers``; skipped with a note when
missing).  Every evaluated set's (cost, pool MRE, validated MRE) goes to one CSV under the temp
folder keyed by the config fingerprint, shared by methods and reruns; each run's evaluation
order is cached beside it (``--report-only`` rescores them).  A run's front is chosen on the
pool MRE; its hypervolume (cost € × log10 validated MRE %, reference 1.1 × the dearest set
and 100 %) is divided by that of the best-known front, the non-dominated union of every
evaluated set on (cost, validated MRE), an upper bound of every run.  It is chosen on the
validated errors, which no search sees, so no front chosen on the pool score reaches it; the
*ceiling* line prints what one does when chosen from every set any method evaluated, the most
a search over those sets could report.

    python benchmarks/bench_search.py                       # 5 seeds, 600 trials; ~15 min cold on a busy 2-core box
    python benchmarks/bench_search.py --report-only         # the table from the cached runs
    python benchmarks/bench_search.py --quick --study studies/tiny.yaml   # the test suite's smoke run

``--landscape reduced``: the exhaustive small-space benchmark described below.

Search quality against the limit (reduced mode): the share of the exhaustive Pareto front's hypervolume each sampler reaches.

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

    python benchmarks/bench_search.py --landscape reduced                      # ~4 min the first time (scoring on one core), then ~25 s
    python benchmarks/bench_search.py --landscape reduced --objectives per_force   # cost, MRE Fx, MRE Fy: 3-D hypervolume, same table
    python benchmarks/bench_search.py --landscape reduced --seeds 5 --budgets 100 200 400 800
    python benchmarks/bench_search.py --landscape reduced --samplers local nsga2 nsga2:pop=20,mut=0.1 random
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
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
from placement.columns import ATTR_KEY  # noqa: E402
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
    if name not in ("nsga2", "tpe", "random", "gp", "local"):
        raise ConfigError(f"--samplers: unknown sampler {name!r} in {spec!r}; use nsga2, tpe, random, gp or local")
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

    def make(sampler: str, *, seed: int, n_trials: int, population_size: int | None = None, **_space: Any) -> optuna.samplers.BaseSampler:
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
    keys = [str(t.user_attrs.get(ATTR_KEY, "")) for t in trials]
    return values, keys, out.seconds / max(1, out.n_run)


def budget_dependent(spec: str) -> bool:
    """Whether the sampler's settings depend on the study's trial count (NSGA-II's default population)."""
    name, options = parse_sampler_spec(spec)
    return name == "nsga2" and "pop" not in options


def main_reduced(argv: list[str] | None = None) -> int:
    """The exhaustive small-space mode (``--landscape reduced``)."""
    p = argparse.ArgumentParser(
        prog="bench_search.py --landscape reduced",
        description=__doc__.splitlines()[0],
        epilog="Tables go to stdout, progress to stderr. The method (space, reference point, error axis) is described at the top of benchmarks/bench_search.py.",
    )
    p.add_argument("--study", type=Path, default=ROOT / "studies" / "default.yaml", help="study file whose data, sensitivity, estimator and evaluation are used (default: studies/default.yaml)")
    p.add_argument("--n-conditions", type=int, default=250, help="size of the study's design (default: %(default)s, i.e. 200 training rows at the 80/20 split)")
    p.add_argument("--objectives", choices=["combined", "per_force"], default=None,
                   help="search.objectives: 'combined' (cost, mean MRE; 2-D hypervolume) or 'per_force' (cost, MRE per force; 3-D); default: the study's")
    p.add_argument("--seeds", type=int, default=3, help="searches per sampler and budget (default: %(default)s)")
    p.add_argument("--budgets", type=int, nargs="+", default=[100, 200, 400], help="trial counts at which the front is measured (default: %(default)s)")
    p.add_argument("--samplers", nargs="+", default=["local", "nsga2", "tpe", "random"],
                   help="sampler specs: local, nsga2, tpe, random, gp, or nsga2:pop=N,mut=P,cx=P,swap=P (default: %(default)s); 'random' is the baseline of the ratios")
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



# ============================================================ the full landscape (default mode)
#
# The study's own space (studies/default.yaml: 7 positions x 3 types x 7 axis subsets x count 0-2,
# about 5e24 sets) cannot be enumerated, so the reference is the best-known front: the
# non-dominated union, in (cost, validated MRE), of every set any method evaluated.  Every
# evaluation goes through one table (cost, pool MRE, validated MRE per set) cached under the temp
# folder by config fingerprint, so methods and reruns share evaluations; the evaluator is
# deterministic per set (common random numbers), so a cached row is what evaluating again returns.

#: Methods of the full mode, in run order; the deterministic ones run once.
FULL_METHODS: tuple[str, ...] = ("greedy", "greedy_fb", "qr", "ccqr", "local", "nsga2", "random", "tpe")
DETERMINISTIC: frozenset[str] = frozenset({"greedy", "greedy_fb", "qr", "ccqr"})
#: Cost caps (euro) of the "best validated MRE at or under" columns.
COST_CAPS: tuple[float, ...] = (50.0, 100.0, 200.0)
#: The error reference of the full mode's hypervolume, in %: a set no better than this adds nothing.
FULL_REF_MRE_PCT = 100.0


class EvaluationTable:
    """Every evaluated set's (cost, pool MRE, validated MRE), appended to a CSV as it is scored.

    Parameters
    ----------
    path : Path
        The CSV (created with a header when missing); one line per set.
    evaluator : callable () -> Evaluator
        Builds the study's evaluator on first need (a cached table needs none).
    targets : sequence of str
        Force names of the per-target columns.
    """

    COLUMNS = ("config_key", "cost", "mre", "mre_validation")

    def __init__(self, path: Path, evaluator: Any, targets: Sequence[str]) -> None:
        self.path = path
        self._make = evaluator
        self._evaluator: Any = None
        self.targets = tuple(targets)
        self.columns = list(self.COLUMNS) + [f"mre_{t}" for t in self.targets] + [f"mre_validation_{t}" for t in self.targets]
        self.rows: dict[str, dict[str, float]] = {}
        self.n_new = 0
        self.seconds = 0.0
        if path.is_file():
            for r in pd.read_csv(path).to_dict("records"):
                self.rows[str(r["config_key"])] = {c: float(r[c]) for c in self.columns[1:] if c in r}

    def evaluator(self) -> Any:
        if self._evaluator is None:
            self._evaluator = self._make()
        return self._evaluator

    def score(self, sensor_set: SensorSet) -> dict[str, float]:
        """The set's row, evaluating (and appending) it when new."""
        row = self.rows.get(sensor_set.key)
        if row is not None:
            return row
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlacementWarning)
            r = self.evaluator().evaluate(sensor_set)
        self.seconds += time.perf_counter() - t0
        self.n_new += 1
        row = {"cost": float(r.cost), **{c: float(r.metrics.get(c, float("nan"))) for c in self.columns[2:]}}
        self.rows[sensor_set.key] = row
        new_file = not self.path.is_file()
        with self.path.open("a", encoding="utf-8") as fh:
            if new_file:
                fh.write(",".join(self.columns) + "\n")
            fh.write(",".join([f'"{sensor_set.key}"'] + [f"{row[c]:.10g}" for c in self.columns[1:]]) + "\n")
        return row


class TableObjectiveEvaluator:
    """The inner loop seen by ``search.Objective``: a lookup in (or an evaluation into) an :class:`EvaluationTable`."""

    def __init__(self, table: EvaluationTable) -> None:
        self.table = table

    def evaluate(self, sensor_set: SensorSet) -> EvaluationResult:
        row = self.table.score(sensor_set)
        return EvaluationResult(
            key=sensor_set.key, description=sensor_set.describe(), cost=row["cost"],
            metrics={k: v for k, v in row.items() if k.startswith("mre")}, features={}, fallback={},
            timings={"total": 0.0}, warnings={},
        )


@dataclass
class FullLandscape:
    """The study's own space and scoring, shared by every method of the full mode."""

    config: StudyConfig
    space: search.SearchSpace
    catalog: Any
    table: EvaluationTable
    baselines: dict[str, SensorSet]
    sparse: list[SensorSet]
    fingerprint: str
    runs_dir: Path


def build_full_landscape(study: Path, *, n_conditions: int | None, cache_dir: Path | None) -> FullLandscape:
    """The study file as it is (optionally with a smaller design), its evaluator built lazily, the shared table."""
    from placement.evaluate import feature_indices
    from placement.pipeline import build_evaluator, load_data
    from placement.sensitivity import design, simulate_design
    from placement.tire import TireModel

    raw = yaml.safe_load(study.read_text(encoding="utf-8"))
    if n_conditions is not None:
        raw.setdefault("data", {}).setdefault("design", {})["n"] = n_conditions
    raw.setdefault("search", {})["storage"] = "memory"
    raw["report"] = {"figures": False, "signals": False}
    config = parse_config(raw, base_dir=study.parent)
    space = search.SearchSpace.from_config(config.space)
    combined = config.model_copy(update={"search": config.search.model_copy(update={"objectives": "combined"})})
    fingerprint = search.config_fingerprint(combined, space)
    base = (cache_dir or Path(tempfile.gettempdir())) / f"placement_bench_full_{fingerprint}"
    base.mkdir(parents=True, exist_ok=True)
    (base / "runs").mkdir(exist_ok=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        runs = simulate_design(design(config.distributions(), n_nodes=config.sensitivity.n_nodes), TireModel(), n_samples=config.data.n_samples)
        indices = feature_indices(None, config.distributions(), n_nodes=config.sensitivity.n_nodes, signals=runs) if config.sensitivity.selection == "mdrm" else None
    sparse = search.sparse_layouts(indices, space, config.catalog(), driving_inputs=config.sensitivity.driving_inputs, targets=config.targets, n=config.search.n_sparse)

    def make() -> Any:
        return build_evaluator(config, load_data(config)[0], indices)

    table = EvaluationTable(base / "evaluations.csv", make, config.targets)
    return FullLandscape(config, space, config.catalog(), table, config.baseline_sets(), sparse, fingerprint, base / "runs")


# ---- the methods: each returns the keys it evaluated, in order (its own count of evaluations)


def run_optuna_method(land: FullLandscape, sampler: str, seed: int, n_trials: int) -> list[str]:
    """The product's search (run_search: baselines and sparse layouts enqueued, dedup cache) with ``sampler``."""
    update = {"sampler": sampler, "n_trials": n_trials, "population_size": None}
    cfg = land.config.model_copy(update={"seed": seed, "search": land.config.search.model_copy(update=update)})
    objective = search.Objective(TableObjectiveEvaluator(land.table), land.space, land.catalog, metric_names=cfg.metric_names())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = search.run_search(cfg, objective, spec=resolve("memory", results_dir="."), baselines=land.baselines, sparse=land.sparse, progress=False)
    trials = sorted(out.study.get_trials(deepcopy=False), key=lambda t: t.number)
    return [str(t.user_attrs.get(ATTR_KEY, "")) for t in trials]


def run_greedy(land: FullLandscape, *, backward: bool, max_evaluations: int) -> list[str]:
    """Greedy forward (and optionally backward) selection by cost-efficiency on the pool MRE.

    Forward: from the empty set, evaluate every forward move (one sensor reading one
    axis, one axis more, one sensor more) and step to the largest drop of log10 MRE
    per euro (:func:`placement.search.samplers.greedy.efficiency`); stop when none lowers the error.
    Backward (``backward=True``): after each forward step, evaluate every backward
    move (one placement, axis or sensor less) and step to the one with the lowest
    error while it is not worse than the current set's (a channel made redundant by
    the last addition), never to a set already on the path.
    """
    from placement.search.moves import backward_neighbours, forward_neighbours
    from placement.search.samplers.greedy import EMPTY_MRE_PCT, efficiency

    order: list[str] = []

    def mre(s: SensorSet) -> float:
        if s.key not in order:
            order.append(s.key)
        v = land.table.score(s)["mre"]
        return v if np.isfinite(v) else np.inf

    current, cur_mre, cur_cost = SensorSet(()), EMPTY_MRE_PCT, 0.0
    visited: set[str] = set()
    while len(order) < max_evaluations:
        best, gain = None, 0.0
        for n in forward_neighbours(current, land.space, land.catalog):
            if len(order) >= max_evaluations:
                break
            g = efficiency(cur_mre, cur_cost, mre(n.sensor_set), n.cost)
            if g > gain:
                best, gain = n, g
        if best is None:
            break
        current, cur_mre, cur_cost = best.sensor_set, mre(best.sensor_set), best.cost
        visited.add(current.key)
        while backward and len(current) and len(order) < max_evaluations:
            options = [(mre(n.sensor_set), n.cost, n.sensor_set) for n in backward_neighbours(current, land.space, land.catalog)
                       if n.sensor_set.key not in visited]
            better = [o for o in options if o[0] <= cur_mre]
            if not better:
                break
            cur_mre, cur_cost, current = min(better, key=lambda o: (o[0], o[1], o[2].key))
            visited.add(current.key)
    return order


def feature_bank(land: FullLandscape) -> tuple[np.ndarray, list[tuple[str, str, str]]]:
    """Features of every channel of the space on the search pool, standardised; NaN-rich columns dropped.

    Returns
    -------
    X : ndarray, shape (n_pool, n_features)
    channels : list of (position, sensor type, axis) per column
    """
    cells = [Placement(p, t, tuple(int(c) for c in max(land.space.axes[t], key=len)), 1) for p, t in land.space.cells]
    ev = land.table.evaluator()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        frame = ev.feature_table(SensorSet(tuple(cells)))
    frame = frame.iloc[ev.pool]
    keep = frame.columns[frame.isna().mean() <= 0.1]
    X = frame[keep].to_numpy(dtype=float)
    X = np.where(np.isnan(X), np.nanmean(X, axis=0), X)
    sd = X.std(axis=0)
    ok = sd > 1e-12
    X = (X[:, ok] - X[:, ok].mean(axis=0)) / sd[ok]
    names = [n for n, o in zip(keep, ok) if o]
    symbol_type = {land.catalog[t].symbol: t for t in land.catalog.names()}
    channels = []
    for n in names:
        position, response = n.split(".")[:2]
        channels.append((position, symbol_type[response.rstrip("123")], response[-1]))
    return X, channels


def run_pysensors(land: FullLandscape, *, cost_constrained: bool, n_modes: int = 20) -> list[str]:
    """PySensors QR (or CCQR with the catalog's channel costs) on the feature bank; each prefix of its ranking as a set.

    The basis is the leading ``n_modes`` SVD modes of the standardised pool
    features.  A feature's cost is its channel's (one sensor of its type reading
    that axis: ``unit_cost + axis_cost``), scaled for CCQR to the mean column norm
    of the basis so cost and pivot norm are comparable.  The ranked features are
    turned into channels (first appearance), and the set of the first k channels,
    k = 1, 2, …, is evaluated: the method's natural number of evaluations.
    """
    import pysensors as ps

    X, channels = feature_bank(land)
    modes = min(n_modes, X.shape[0] - 1, X.shape[1])
    if cost_constrained:
        euro = np.array([land.catalog[t].unit_cost + land.catalog[t].axis_cost for _, t, _ in channels])
        basis = np.linalg.svd(X, full_matrices=False)[2][:modes]  # (modes, n_features)
        scale = float(np.linalg.norm(basis, axis=0).mean())
        optimizer: Any = ps.optimizers.CCQR(sensor_costs=scale * euro / euro.max())
    else:
        optimizer = ps.optimizers.QR()
    model = ps.SSPOR(basis=ps.basis.SVD(n_basis_modes=modes), optimizer=optimizer)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(X, seed=0) if "seed" in model.fit.__code__.co_varnames else model.fit(X)
    ranking = model.get_all_sensors()
    chosen: list[tuple[str, str, str]] = []
    for i in ranking:
        if channels[i] not in chosen:
            chosen.append(channels[i])
    order: list[str] = []
    for k in range(1, len(chosen) + 1):
        by_cell: dict[tuple[str, str], set[int]] = {}
        for p, t, a in chosen[:k]:
            by_cell.setdefault((p, t), set()).add(int(a))
        placements = []
        for (p, t), axes in by_cell.items():
            allowed = [x for x in land.space.axes[t] if axes <= set(map(int, x))]
            placements.append(Placement(p, t, tuple(int(c) for c in min(allowed, key=len)), 1))
        s = SensorSet(tuple(placements))
        if s.key not in order:
            land.table.score(s)
            order.append(s.key)
    return order


def run_method(land: FullLandscape, method: str, seed: int, budget: int, greedy_cap: int) -> dict[str, Any]:
    """One run, cached as JSON under the landscape's runs folder (keys in evaluation order, wall time)."""
    path = land.runs_dir / f"{method}_{seed}_{budget if method not in DETERMINISTIC else greedy_cap}.json"
    if path.is_file():
        return json.loads(path.read_text())
    t0 = time.perf_counter()
    n0, s0 = land.table.n_new, land.table.seconds
    if method in ("greedy", "greedy_fb"):
        keys = run_greedy(land, backward=method == "greedy_fb", max_evaluations=greedy_cap)
    elif method in ("qr", "ccqr"):
        keys = run_pysensors(land, cost_constrained=method == "ccqr")
    else:
        keys = run_optuna_method(land, method, seed, budget)
    run = {"method": method, "seed": seed, "keys": keys, "wall_s": time.perf_counter() - t0,
           "new_evaluations": land.table.n_new - n0, "evaluation_s": land.table.seconds - s0}
    path.write_text(json.dumps(run))
    return run


# ---- scoring a run


def run_metrics(keys: Sequence[str], rows: Mapping[str, Mapping[str, float]], n_evals: int, ref: Sequence[float]) -> dict[str, float]:
    """Front on the search's own MRE among the first ``n_evals`` distinct sets, scored on validated errors.

    Returns
    -------
    dict
        ``hv`` (cost x log10 validated MRE, against ``ref``), ``best_<cap>``
        (lowest validated MRE % of a front set costing at most cap euro, NaN if
        none), ``n_front_50`` (front sets at or under 50 euro), ``n_evals``.
    """
    distinct = list(dict.fromkeys(k for k in keys if k in rows))[:n_evals]
    pts = np.array([[rows[k]["cost"], rows[k]["mre"], rows[k]["mre_validation"]] for k in distinct]).reshape(-1, 3)
    ok = np.isfinite(pts).all(axis=1)
    pts = pts[ok]
    front = pts[non_dominated(pts[:, :2])] if len(pts) else pts
    hv = hypervolume_2d(np.column_stack([front[:, 0], error_axis(front[:, 2], "log")]), ref) if len(front) else 0.0
    out: dict[str, float] = {"hv": hv, "n_evals": float(len(distinct)), "n_front_50": float(np.sum(front[:, 0] <= 50.0)) if len(front) else 0.0}
    for cap in COST_CAPS:
        sel = front[front[:, 0] <= cap] if len(front) else front
        out[f"best_{cap:g}"] = float(sel[:, 2].min()) if len(sel) else float("nan")
    return out


def main_full(argv: list[str] | None = None) -> int:
    """The full-landscape comparison (``--landscape full``, the default)."""
    p = argparse.ArgumentParser(prog="bench_search.py [--landscape full]", description="Search quality on the study's own landscape against greedy selection, PySensors and optuna's samplers.")
    p.add_argument("--study", type=Path, default=ROOT / "studies" / "default.yaml")
    p.add_argument("--n-conditions", type=int, default=None, help="shrink the study's design (default: the study's own)")
    p.add_argument("--methods", nargs="+", default=list(FULL_METHODS), choices=list(FULL_METHODS))
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--budget", type=int, default=600, help="trials per optuna run (default: %(default)s)")
    p.add_argument("--greedy-cap", type=int, default=2000, help="most evaluations of a greedy run (default: %(default)s)")
    p.add_argument("--checkpoints", type=int, nargs="+", default=[100, 200, 400, 600], help="evaluation counts of the curve table")
    p.add_argument("--cache-dir", type=Path, default=None, help="folder of the evaluation table and runs (default: the temp folder)")
    p.add_argument("--report-only", action="store_true", help="score the cached runs only, run nothing new")
    p.add_argument("--fronts", action="store_true", help="also list the best-known front and the ceiling's (pool-chosen) front")
    p.add_argument("--quick", action="store_true", help="2 seeds, budget 60, greedy cap 120, checkpoints 30 60 (for the test suite)")
    args = p.parse_args(argv)
    if args.quick:
        args.seeds, args.budget, args.greedy_cap, args.checkpoints = 2, 60, 120, [30, 60]
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    land = build_full_landscape(args.study, n_conditions=args.n_conditions, cache_dir=args.cache_dir)
    methods = list(args.methods)
    notes: list[str] = []
    if any(m in ("qr", "ccqr") for m in methods) and importlib.util.find_spec("pysensors") is None:
        methods = [m for m in methods if m not in ("qr", "ccqr")]
        notes.append("PySensors QR/CCQR skipped: python-sensors is not installed (pip install 'placement[peers]')")
    runs: dict[str, list[dict[str, Any]]] = {}
    for m in methods:
        seeds = [0] if m in DETERMINISTIC else list(range(args.seeds))
        for seed in seeds:
            tag = f"{m}_{seed}_{args.budget if m not in DETERMINISTIC else args.greedy_cap}.json"
            if args.report_only and not (land.runs_dir / tag).is_file():
                continue
            run = run_method(land, m, seed, args.budget, args.greedy_cap)
            runs.setdefault(m, []).append(run)
            print(f"  {m} seed {seed}: {len(set(run['keys']))} sets, {run['wall_s']:.0f} s", file=sys.stderr, flush=True)
    rows = land.table.rows
    cfg = land.config
    dearest = sum(max(land.catalog[t].cost(len(a), land.space.max_count[p]) for a in land.space.axes[t]) for p, t in land.space.cells)
    ref = (1.1 * dearest, float(np.log10(FULL_REF_MRE_PCT)))
    every = np.array([[r["cost"], r["mre_validation"]] for r in rows.values()], dtype=float)
    every = every[np.isfinite(every).all(axis=1)]
    best_front = every[non_dominated(every)]
    hv_star = hypervolume_2d(np.column_stack([best_front[:, 0], error_axis(best_front[:, 1], "log")]), ref)
    print(f"study {args.study.name}: {len(land.space.cells)} cells, counts 0-{max(land.space.max_count.values())}, "
          f"{land.space.n_configurations():.3g} sets; evaluation table {land.table.path} ({len(rows)} sets)")
    print(f"reference point: cost {ref[0]:.0f} € (1.1 × the dearest set), MRE {FULL_REF_MRE_PCT:g} %; axes cost € × log10(validated MRE %)")
    print(f"best-known front: non-dominated union of every evaluated set on (cost, validated MRE): {len(best_front)} sets")
    print("fronts are chosen on the search's own pool MRE; their hypervolume uses the same sets' validated MRE")
    # The best-known front is picked on validated errors, which no search sees; the
    # front picked on the pool score from every set any method evaluated is what a
    # perfect search over these sets could report.
    ceiling = run_metrics(list(rows), rows, len(rows), ref)["hv"] / hv_star * 100
    print(f"ceiling: the front chosen on the pool MRE from all {len(rows)} evaluated sets reaches {ceiling:.2f} % of the best-known\n")
    if args.fronts:
        keys = list(rows)
        pts = np.array([[rows[k]["cost"], rows[k]["mre"], rows[k]["mre_validation"]] for k in keys], dtype=float)
        ok = np.isfinite(pts).all(axis=1)
        for title, cols in (("best-known (chosen on validated MRE)", [0, 2]), ("ceiling (chosen on pool MRE)", [0, 1])):
            idx = np.flatnonzero(ok)[non_dominated(pts[ok][:, cols])]
            print(f"{title}:")
            for i in idx[np.argsort(pts[idx, 0], kind="stable")]:
                print(f"  {pts[i, 0]:>6.0f} €  pool {pts[i, 1]:8.3f} %  validated {pts[i, 2]:8.3f} %  {keys[i]}")
        print()
    head = (f"{'method':<11}{'runs':>5}{'evals':>14}{'wall s':>14}{'log-HV % of best':>22}"
            + "".join(f"{f'best ≤{c:g} €':>15}" for c in COST_CAPS) + f"{'front ≤50 €':>13}")
    print(head)
    print("-" * len(head))
    summary: dict[str, dict[str, Any]] = {}
    for m, rs in runs.items():
        n_eval = args.budget if m not in DETERMINISTIC else args.greedy_cap
        ms = [run_metrics(r["keys"], rows, n_eval, ref) for r in rs]
        hv = np.array([x["hv"] for x in ms]) / hv_star * 100
        ev = np.array([x["n_evals"] for x in ms])
        wall = np.array([r["wall_s"] for r in rs])

        def pm(a: np.ndarray, fmt: str) -> str:
            return f"{a.mean():{fmt}} ± {a.std(ddof=1):{fmt}}" if len(a) > 1 else f"{a.mean():{fmt}} (det.)"

        best = "".join(f"{np.nanmean([x[f'best_{c:g}'] for x in ms]) if any(np.isfinite(x[f'best_{c:g}']) for x in ms) else float('nan'):>13.2f} %" for c in COST_CAPS)
        n50 = np.array([x["n_front_50"] for x in ms])
        print(f"{m:<11}{len(rs):>5}{pm(ev, '.0f'):>14}{pm(wall, '.0f'):>14}{pm(hv, '.2f'):>22}{best}{pm(n50, '.1f'):>13}")
        summary[m] = {"hv": hv, "ms": ms}
    curve_methods = [m for m in runs]
    print(f"\nlog-HV % of best-known after n distinct evaluations (mean over runs; greedy runs truncated at n)")
    print(f"{'method':<11}" + "".join(f"{n:>10}" for n in args.checkpoints))
    curves: dict[str, list[float]] = {}
    for m in curve_methods:
        vals = [float(np.mean([run_metrics(r["keys"], rows, n, ref)["hv"] for r in runs[m]]) / hv_star * 100) for n in args.checkpoints]
        curves[m] = vals
        print(f"{m:<11}" + "".join(f"{v:>10.2f}" for v in vals))
    if "local" in summary:
        hv = summary["local"]["hv"]
        n50 = [x["n_front_50"] for x in summary["local"]["ms"]]
        g = curves.get("greedy")
        beats = all(a >= b - 1e-9 for a, b in zip(curves["local"], g)) if g else None
        print(f"\ngoal for local: mean log-HV >= 99 %: {'met' if hv.mean() >= 99 else 'NOT met'} ({hv.mean():.2f} %, "
              f"{100 * hv.mean() / ceiling:.2f} % of the ceiling); "
              f">= greedy at every checkpoint: {'n/a' if beats is None else ('met' if beats else 'NOT met')}; "
              f">= 3 front sets at or under 50 € in every run: {'met' if min(n50) >= 3 else 'NOT met'} (min {min(n50):.0f})")
    for n in notes:
        print(f"note: {n}")
    print(f"(new evaluations this invocation: {land.table.n_new}, {land.table.seconds:.0f} s)", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    """``--landscape full`` (default): the study's own space; ``--landscape reduced``: the exhaustive small space."""
    argv = list(sys.argv[1:] if argv is None else argv)
    mode = "full"
    if "--landscape" in argv:
        i = argv.index("--landscape")
        if i + 1 >= len(argv) or argv[i + 1] not in ("full", "reduced"):
            print("--landscape: expected 'full' or 'reduced'", file=sys.stderr)
            return 2
        mode = argv[i + 1]
        del argv[i : i + 2]
    return main_full(argv) if mode == "full" else main_reduced(argv)


if __name__ == "__main__":
    sys.exit(main())
