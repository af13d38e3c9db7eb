"""The paper's Models 1–3 (Table 4) through the inner loop, beside its Table 5.

Usage::

    python benchmarks/paper_models.py [--repeats 10] [--samples 512] [--extended-n 200]

Prints, as markdown (for the README), the test MRE of the longitudinal and lateral
force for each model and each variant.  A variant is: the training design; which
characteristic values are candidates (``paper features``: the paper's h0…h5, S,
S1, S2 as in its Table 4 input counts; ``all features``: every value
``placement.features`` extracts, including sub-area extremes and Ω²R-normalised
ones); the selection (``none``: every candidate of the chosen curves, which is
what the paper fed its networks; ``mdrm``: S_i ≥ 0.6 for the force's driving
input, indices from the paper's GSA scheme, Table 3: slip ratio U(0, 10 %), slip
angle U(0, 8°), 5 Gauss nodes, rated conditions); the RBF spread (``0.85``: the
paper's ``newrb`` literally, goal 1e-5 on the raw targets as MATLAB has no output
scaling; ``auto``: chosen by leave-one-out from a grid); and ``clean`` curves (as
from FE) or ``measured`` ones (the sensors' noise, range and rate).

Every number is *validated*: 20 % of the conditions are held out once (the
evaluator's validation block, its own noise stream), each network is trained on
the other 80 % (the paper's split sizes) and scored once on the held-out block,
with a 95 % bootstrap interval over its conditions; the search's own score (5-fold
cross-validation inside the 80 %) is printed beside it in the long table.  Samples
whose true force is below 5 % of the largest training force are left out of the
MRE (in the paper design half the samples have exactly zero longitudinal or
lateral force).  ``--oracle`` adds, once, the study-default variant with windows
cut at the simulator's true contact length (what that leak was worth).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np
import pandas as pd

from placement.designs import extended_design, paper_design
from placement.errors import PlacementWarning
from placement.paper import PAPER_FEATURE_KINDS, PAPER_MODELS, PAPER_TABLE5_MRE_PCT
from placement.evaluate import (
    Evaluator,
    EvaluatorSettings,
    feature_indices,
)
from placement.sensitivity import Uniform
from placement.sensors import default_catalog
from placement.tire import TireModel

#: The paper's GSA inputs (Table 3 / conditions.csv): uniform slip ratio 0–10 %, slip angle 0–8°.
PAPER_GSA_INPUTS = {"slip_ratio": Uniform(0.0, 0.10), "slip_angle_deg": Uniform(0.0, 8.0)}


def variants(repeats: int, *, oracle: bool = False) -> list[tuple[str, str, EvaluatorSettings]]:
    """(label, design name, settings) of every group of rows of the table."""
    # The paper's newrb: spread 0.85, goal 1e-5 on the raw targets (MATLAB has no output scaling).
    lit = {"method": "newrb", "spread": 0.85, "goal": 1e-5, "scale_targets": False}
    auto = {"method": "newrb", "spread": "auto", "goal": 1e-5}
    common = {"n_repeats": repeats, "seed": 0, "validation_fraction": 0.2, "split": "kfold", "n_folds": 5}
    paper_values = {"feature_kinds": PAPER_FEATURE_KINDS}

    def s(**kw) -> EvaluatorSettings:
        return EvaluatorSettings(**common, **kw)

    out = [
        ("paper design, paper features, none, spread 0.85, clean", "paper", s(selection="none", estimator=lit, noise=False, **paper_values)),
        ("paper design, paper features, none, spread auto, clean", "paper", s(selection="none", estimator=auto, noise=False, **paper_values)),
        ("paper design, all features, none, spread 0.85, clean", "paper", s(selection="none", estimator=lit, noise=False)),
        ("paper design, all features, none, spread auto, clean", "paper", s(selection="none", estimator=auto, noise=False)),
        ("paper design, all features, mdrm, spread 0.85, clean", "paper", s(selection="mdrm", estimator=lit, noise=False)),
        ("paper design, all features, mdrm, spread auto, clean", "paper", s(selection="mdrm", estimator=auto, noise=False)),
        ("paper design, all features, none, spread auto, measured", "paper", s(selection="none", estimator=auto, noise=True)),
        ("paper design, all features, mdrm, spread auto, measured", "paper", s(selection="mdrm", estimator=auto, noise=True)),
        ("extended design, all features, none, spread auto, measured", "extended", s(selection="none", estimator=auto, noise=True)),
        ("extended design, all features, mdrm, spread auto, measured", "extended", s(selection="mdrm", estimator=auto, noise=True)),
        # The study default network (exact RBF, ridge by leave-one-out): what the search scores with.
        ("paper design, all features, mdrm, study default, measured", "paper", s(selection="mdrm", estimator={}, noise=True)),
        ("extended design, all features, none, study default, measured", "extended", s(selection="none", estimator={}, noise=True)),
        ("extended design, all features, mdrm, study default, measured", "extended", s(selection="mdrm", estimator={}, noise=True)),
    ]
    if oracle:
        out.append(
            (
                "ORACLE: extended design, all features, mdrm, study default, measured, true contact length",
                "extended",
                s(selection="mdrm", estimator={}, noise=True, windows="oracle"),
            )
        )
    return out


def run(*, repeats: int = 1, n_samples: int = 512, extended_n: int = 200, oracle: bool = False) -> pd.DataFrame:
    """One row per (variant, model): paper and our MRE in per cent, feature counts, warnings."""
    model = TireModel()
    catalog = default_catalog()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)  # counted by the evaluator; undefined indices are NaN
        indices = {
            w: feature_indices(model, PAPER_GSA_INPUTS, n_nodes=5, n_samples=n_samples, windows=w)
            for w in (("estimated", "oracle") if oracle else ("estimated",))
        }
    data = {
        "paper": model.simulate(paper_design(100), n_samples=n_samples),
        "extended": model.simulate(extended_design(extended_n, seed=0), n_samples=n_samples),
    }
    rows = []
    for label, design, settings in variants(repeats, oracle=oracle):
        w = settings.windows
        ev = Evaluator(data[design], catalog, settings, indices=indices[w])
        for name, sensor_set in PAPER_MODELS.items():
            t0 = time.perf_counter()
            r = ev.evaluate(sensor_set)
            rows.append(
                {
                    "variant": label,
                    "model": name,
                    "paper_Fx_pct": PAPER_TABLE5_MRE_PCT[name]["Fx"],
                    "paper_Fy_pct": PAPER_TABLE5_MRE_PCT[name]["Fy"],
                    "ours_Fx_pct": r.metrics["mre_validation_Fx"],
                    "ours_Fy_pct": r.metrics["mre_validation_Fy"],
                    "ours_Fx_lo": r.metrics["mre_validation_Fx_lo"],
                    "ours_Fx_hi": r.metrics["mre_validation_Fx_hi"],
                    "ours_Fy_lo": r.metrics["mre_validation_Fy_lo"],
                    "ours_Fy_hi": r.metrics["mre_validation_Fy_hi"],
                    "pool_Fx_pct": r.metrics["mre_Fx"],
                    "pool_Fy_pct": r.metrics["mre_Fy"],
                    "n_features_Fx": int(r.metrics["n_features_Fx"]),
                    "n_features_Fy": int(r.metrics["n_features_Fy"]),
                    "fallback": ",".join(t for t, f in r.fallback.items() if f) or "-",
                    "r2_Fx": r.metrics["r2_Fx"],
                    "r2_Fy": r.metrics["r2_Fy"],
                    "seconds": time.perf_counter() - t0,
                }
            )
    return pd.DataFrame(rows)


def ordering(table: pd.DataFrame) -> pd.DataFrame:
    """Per variant and force, whether Model 3 < Model 2 < Model 1 holds."""
    out = []
    for variant, group in table.groupby("variant", sort=False):
        g = group.set_index("model")
        row = {"variant": variant}
        for f in ("Fx", "Fy"):
            v = g[f"ours_{f}_pct"]
            row[f"3<2<1 {f}"] = bool(v["Model 3"] < v["Model 2"] < v["Model 1"])
        mean = (g["ours_Fx_pct"] + g["ours_Fy_pct"]) / 2
        row["3<2<1 mean"] = bool(mean["Model 3"] < mean["Model 2"] < mean["Model 1"])
        out.append(row)
    return pd.DataFrame(out)


def to_compact_markdown(table: pd.DataFrame) -> str:
    """One row per variant: Fx / Fy MRE of Models 1-3, the paper's row first."""
    models = list(PAPER_MODELS)
    head = "| variant | " + " | ".join(f"{m} Fx / Fy %" for m in models) + " |"
    lines = [head, "|---|" + "---:|" * len(models)]
    paper = " | ".join(f"{PAPER_TABLE5_MRE_PCT[m]['Fx']:.2f} / {PAPER_TABLE5_MRE_PCT[m]['Fy']:.2f}" for m in models)
    lines.append(f"| **paper, Table 5** (FE data, one split) | {paper} |")
    for variant, group in table.groupby("variant", sort=False):
        g = group.set_index("model")
        cells = " | ".join(f"{_ci(g.loc[m], 'Fx')} / {_ci(g.loc[m], 'Fy')}" for m in models)
        lines.append(f"| {variant} | {cells} |")
    return "\n".join(lines)


def _ci(row: pd.Series, force: str) -> str:
    """``1.23 (0.90–1.61)``: validated MRE and its 95 % interval."""
    return f"{row[f'ours_{force}_pct']:.2f} ({row[f'ours_{force}_lo']:.2f}–{row[f'ours_{force}_hi']:.2f})"


def to_markdown(table: pd.DataFrame) -> str:
    """The long table: paper beside ours, validated with interval, and the search's own score."""
    lines = [
        "| variant | model | paper Fx % | validated Fx % (95 % CI) | pool Fx % | paper Fy % | validated Fy % (95 % CI) | pool Fy % | features Fx/Fy | fallback |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for _, r in table.iterrows():
        lines.append(
            f"| {r.variant} | {r.model} | {r.paper_Fx_pct:.2f} | {_ci(r, 'Fx')} | {r.pool_Fx_pct:.2f} | {r.paper_Fy_pct:.2f} | "
            f"{_ci(r, 'Fy')} | {r.pool_Fy_pct:.2f} | {r.n_features_Fx}/{r.n_features_Fy} | {r.fallback} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1, help="repeats of the pool's 5-fold split (default 1)")
    parser.add_argument("--oracle", action="store_true", help="add the oracle-windows variant once, for comparison")
    parser.add_argument("--samples", type=int, default=512, help="samples per revolution (default 512)")
    parser.add_argument("--extended-n", type=int, default=200, help="size of the extended design (default 200)")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    table = run(repeats=args.repeats, n_samples=args.samples, extended_n=args.extended_n, oracle=args.oracle)
    print(to_compact_markdown(table))
    print()
    print(to_markdown(table))
    print()
    order = ordering(table)
    print("| variant | 3<2<1 Fx | 3<2<1 Fy | 3<2<1 mean |")
    print("|---|---|---|---|")
    for r in order.itertuples(index=False):
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} |")
    print(
        f"\n(validated: trained on 80 % of the conditions, scored on a 20 % block held out once, 95 % bootstrap "
        f"interval over its conditions; pool = the search's own 5-fold score; {args.samples} samples/rev; "
        f"{time.perf_counter() - t0:.1f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
