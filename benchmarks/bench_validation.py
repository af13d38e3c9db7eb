"""How the search should score a set inside its pool: the validated error against the search's spread.

Usage::

    python benchmarks/bench_validation.py [--study studies/default.yaml] [--trials 600]
                                          [--schemes holdout kfold3 kfold5 kfold5_refit kfold5x2]

For each pool scheme the study runs as shipped (same seed, so the same design,
the same validation block and the same validation noise; in-memory storage, no
figures) and the Pareto front chosen on the search's own score (``mre``, the
pool score) is compared with the validated error of the same sets
(``mre_validation``: refit on the whole pool, scored on the 20 % block the search
never saw):

* ``inside pool interval``: share of front sets whose validated error lies
  inside the search's own interval ``[mre_pool_lo, mre_pool_hi]`` (a predictive
  bootstrap of the pool's out-of-fold errors for a block of the validation
  block's size, with the fold-to-fold spread added in quadrature;
  ``Evaluator._pool_interval``), the spread a reader of the search's score is
  given; nominal 95 %;
* ``inside ±2 sd``: the same against the fold spread alone, ``mre ± 2 ·
  mre_pool_sd`` (a single hold-out split has no spread);
* ``val − pool``: mean and largest difference over the front, in points: how
  much a front number read off the search moves when validated (the front is
  chosen as the minimum of noisy scores, so the pool score is optimistic there);
* ``Spearman``: rank agreement of pool score and validated error over every
  evaluated set (does the search order sets as the validation does?);
* ``search s``: wall time of the search (the price of the scheme).

With ``--seeds`` every seed draws its own design, validation block and noise,
and the shares are pooled over all front sets of all seeds: one seed's block
can hold, by the luck of the draw, the few conditions of largest force that no
pool condition is near (seed 0 of the default study holds the three largest
|Fy| of its 256 conditions), and one seed says little about a rate.

The default scheme is the cheapest whose interval holds the front's validated
errors at about its nominal rate while ranking the sets as the validation does.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from placement.config import load_config
from placement.errors import PlacementWarning
from placement.pipeline import run_study

SCHEMES: dict[str, dict] = {
    "holdout": {"split": "holdout", "test_fraction": 0.2, "n_repeats": 1},
    "holdout3": {"split": "holdout", "test_fraction": 0.2, "n_repeats": 3},
    "kfold3": {"split": "kfold", "n_folds": 3, "n_repeats": 1},
    "kfold5": {"split": "kfold", "n_folds": 5, "n_repeats": 1},
    # The same folds, each scored by a network refitted from scratch on its training conditions
    # instead of the pool network with the fold's targets withheld (evaluation.fold_models).
    "kfold5_refit": {"split": "kfold", "n_folds": 5, "n_repeats": 1, "fold_models": "refit"},
    "kfold5x2": {"split": "kfold", "n_folds": 5, "n_repeats": 2},
    "kfold10": {"split": "kfold", "n_folds": 10, "n_repeats": 1},
}


def run_scheme(study: str, scheme: str, trials: int, seed: int | None = None) -> dict:
    """One study run with the pool scheme ``scheme``; the front's pool and validated errors."""
    config = load_config(study)
    with tempfile.TemporaryDirectory() as out:
        config = config.model_copy(
            update={
                "seed": config.seed if seed is None else seed,
                "evaluation": config.evaluation.model_copy(update=SCHEMES[scheme]),
                "search": config.search.model_copy(update={"storage": "memory", "n_trials": trials}),
                "report": config.report.model_copy(update={"out": out, "figures": False}),
            }
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlacementWarning)
            result = run_study(config, progress=False)
    front = result.pareto
    trials_frame = result.trials
    evaluated = trials_frame[trials_frame["duplicate_of"].isna() & np.isfinite(trials_frame["mre"].to_numpy(float))]
    pool = front["mre"].to_numpy(float)
    sd = front["mre_pool_sd"].to_numpy(float)
    val = front["mre_validation"].to_numpy(float)
    inside = np.abs(val - pool) <= 2.0 * np.nan_to_num(sd, nan=0.0)
    lo = front["mre_pool_lo"].to_numpy(float)
    hi = front["mre_pool_hi"].to_numpy(float)
    within = (val >= lo) & (val <= hi)
    rho = spearmanr(evaluated["mre"], evaluated["mre_validation"], nan_policy="omit").statistic
    return {
        "scheme": scheme,
        "front": len(front),
        "inside": float(np.mean(inside)),
        "within": float(np.mean(within)),
        "diff_mean": float(np.mean(val - pool)),
        "diff_max": float(np.max(np.abs(val - pool))),
        "rel_sd": float(np.nanmedian(sd / pool)) if np.isfinite(sd).any() else float("nan"),
        "spearman": float(rho),
        "search_s": float(result.timings.get("search", float("nan"))),
        "table": front[["cost", "mre", "mre_pool_lo", "mre_pool_hi", "mre_pool_sd", "mre_validation", "mre_validation_lo", "mre_validation_hi"]],
    }


def largest_forces(study: str, seed: int) -> str:
    """Where the largest force of each target lies: in the validation block or the pool (N).

    The block is the study's own (the evaluator the study builds, with the seed's
    validation stream); a block holding the largest forces asks the networks to
    extrapolate, which no pool split does.
    """
    from placement.pipeline import build_evaluator, load_data

    config = load_config(study)
    config = config.model_copy(update={"seed": seed, "sensitivity": config.sensitivity.model_copy(update={"selection": "none"})})
    ev = build_evaluator(config, load_data(config)[0], None)
    forces = ev.signals.forces
    return ", ".join(
        f"|{t}| max {np.abs(forces[t].to_numpy()[ev.validation]).max():,.0f} N in the block, {np.abs(forces[t].to_numpy()[ev.pool]).max():,.0f} N in the pool"
        for t in config.targets
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", default="studies/default.yaml")
    parser.add_argument("--trials", type=int, default=600)
    parser.add_argument("--schemes", nargs="+", default=["holdout", "kfold3", "kfold5", "kfold5_refit"], choices=list(SCHEMES))
    parser.add_argument("--fronts", action="store_true", help="also print each scheme's front")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4], help="study seeds (each draws its own design, block and noise); default 0-4")
    args = parser.parse_args(argv)
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    t0 = time.perf_counter()
    seeds = args.seeds
    rows = []
    for s in args.schemes:
        runs = [run_scheme(args.study, s, args.trials, seed) for seed in seeds]
        # Pooled over seeds: shares over every front set of every seed, means of the rest.
        n = sum(r["front"] for r in runs)
        row = {k: float(np.mean([r[k] for r in runs])) for k in ("diff_mean", "rel_sd", "spearman", "search_s")}
        row |= {k: sum(r[k] * r["front"] for r in runs) / n for k in ("inside", "within")}
        row |= {"scheme": s, "front": n, "diff_max": max(r["diff_max"] for r in runs), "table": pd.concat([r["table"] for r in runs])}
        row["per_seed"] = [(seed, r["front"], r["within"]) for seed, r in zip(seeds, runs)]
        rows.append(row)
    base = rows[0]["search_s"]
    print(f"# {args.study}, {args.trials} trials per scheme, seeds {seeds}; front chosen on the pool score, then validated\n")
    print("| pool scheme | front sets | validated inside pool interval | validated inside ±2 sd | mean val − pool (pts) | largest abs (pts) | median sd / pool | Spearman pool vs validated | search s | time ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['scheme']} | {r['front']} | {100 * r['within']:.0f} % | {100 * r['inside']:.0f} % | {r['diff_mean']:+.2f} | {r['diff_max']:.2f} | "
            f"{r['rel_sd']:.2f} | {r['spearman']:.3f} | {r['search_s']:.1f} | {r['search_s'] / base:.2f} |"
        )
    print("\nper seed, validated inside the pool score's range (front sets):")
    for r in rows:
        print(f"  {r['scheme']}: " + ", ".join(f"seed {sd} {100 * w:.0f} % ({n})" for sd, n, w in r["per_seed"]))
    print("\nper seed, the largest forces:")
    for seed in seeds:
        print(f"  seed {seed}: {largest_forces(args.study, seed)}")
    if args.fronts:
        for r in rows:
            print(f"\n## {r['scheme']}\n")
            print(r["table"].round(3).to_string(index=False))
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
