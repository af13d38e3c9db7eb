"""Nominal training against training across the tire line, on the default study.

Runs ``studies/default.yaml`` (in-memory storage, no figures) in one process, per seed:

1. ``data.tires: nominal`` (the one nominal tire, today's behaviour before issue 20) and
   ``data.tires`` as in the study file (each condition on its own tire of the line);
   for each: the front's validated errors and its ``keeps`` count (each study's own
   ``transfer_verdict``); on tires from twice the line's spread, how many front sets
   lose nothing measurable against an estimator trained on those tires themselves
   (``mre_transfer ≤ mre_transfer_matched_hi``, :func:`placement.robustness.matched_reference`
   on the line study's design, the same reference for both studies' sets), and how many
   stay inside their own validated interval (``mre_transfer ≤ mre_validation_hi``, the rule
   before); how many would stay inside it on fresh tires of the training line itself, and
   with only the production spread or only the leak doubled;
2. both fronts scored on held-out tires drawn from twice the line's spread (the
   stress test of a line study, :func:`placement.robustness.line_variants`, the same
   draws for both);
3. a cross-tire check: each study's best set per budget (≤50, ≤100, ≤200 €) trained on
   one half of the line's parameter space (wear < 0.5 and radial stiffness below
   nominal) and scored on the other half (wear ≥ 0.5, radial stiffness above nominal),
   against its validated error inside the training half;
4. two other tires as stand-ins for an independent tire model, each across its own
   line: 1, the embedded model with ``belt_tail_from_ring=False``, 50 tread pitches
   instead of 64 and an ISO 8608 class C road; 2, another construction (a stiffer,
   lower sidewall: other contact-length and stiffness laws, less sidewall bulge and
   roll, a slower belt tail, a flatter crown), 72 pitches, a class B–C road.  A search
   on each tire gives its best set per budget; each study's best set per budget is
   trained and validated on that tire and its excess error over the tire's own best is
   reported (%), and their mean, with each tire's own best sets validated on the
   embedded line; 3, a wider tread (wider belt and footprint, another
   footprint-width law, a shorter belt-tail wave), 60 pitches, a class A–B road;
5. with ``--constructions K``, an experiment: the training design spread over ``K``
   constructions of the embedded model (each condition on one of them, each across
   its own line; the structural laws of :data:`CONSTRUCTION_KNOBS` drawn uniformly
   within their stated relative ranges, which tire 2 sits near the edge of and tires
   1 and 3 lie outside), its best set per budget scored on the other tires.

Usage::

    PYTHONPATH=$PWD python benchmarks/bench_tire_line.py                 # seed 0, the study's trials
    PYTHONPATH=$PWD python benchmarks/bench_tire_line.py --seeds 0 1 2 --trials 300

Prints markdown tables.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import math
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from placement import pipeline as pl
from placement import robustness as rb
from placement.config import StudyConfig, load_config
from placement.data import concat
from placement.errors import PlacementWarning
from placement.evaluate import feature_indices
from placement.fitting import available_cores
from placement.seeds import study_seeds
from placement.tire import Disturbances, TireLine, TireModel, simulate_line
from placement.tire.variants import Tolerance

ROOT = Path(__file__).resolve().parents[1]
BUDGETS = (50.0, 100.0, 200.0)
#: Stand-ins for an independent tire, each a model and its disturbances: 1, another belt tail,
#: another tread pitch count, a rougher road; 2, another construction (stiffer, lower sidewall).
OTHERS: dict[str, tuple[TireModel, Disturbances]] = {
    "1": (TireModel(belt_tail_from_ring=False), Disturbances(pitch_count=50, road_gd_n0_m3=(128e-6, 512e-6))),
    "2": (
        TireModel(
            contact_length_load_exponent=0.55,
            contact_length_pressure_exponent=-0.30,
            radial_stiffness_pressure_exponent=0.70,
            roll_coefficient=0.22,
            shoulder_length_factor=0.8,
            shoulder_deflection_factor=0.75,
            sidewall_bulge_gain=0.30,
            sidewall_meridian_length_m=0.075,
            belt_tail_decay_per_m=9.0,
            crown_transverse_radius_m=0.35,
            relaxation_length_m=0.13,
        ),
        Disturbances(pitch_count=72, road_gd_n0_m3=(32e-6, 256e-6)),
    ),
    "3": (
        TireModel(
            tread_width_m=0.195,
            contact_width_m=0.182,
            contact_width_load_exponent=0.25,
            belt_width_m=0.18,
            belt_tail_wavenumber_per_m=18.0,
            smoothing_m=0.004,
            shoulder_radius_m=0.295,
        ),
        Disturbances(pitch_count=60, road_gd_n0_m3=(16e-6, 64e-6)),
    ),
}
#: Structural laws a spread over constructions varies (``--constructions``), relative half-ranges.
CONSTRUCTION_KNOBS: dict[str, float] = {
    "contact_length_load_exponent": 0.15,
    "contact_length_pressure_exponent": 0.30,
    "radial_stiffness_pressure_exponent": 0.25,
    "roll_coefficient": 0.35,
    "shoulder_length_factor": 0.10,
    "shoulder_deflection_factor": 0.15,
    "sidewall_bulge_gain": 0.35,
    "sidewall_meridian_length_m": 0.15,
    "belt_tail_decay_per_m": 0.35,
    "crown_transverse_radius_m": 0.30,
    "relaxation_length_m": 0.30,
}


def constructions(k: int, seed: int) -> list[TireModel]:
    """``k`` constructions of the embedded model, :data:`CONSTRUCTION_KNOBS` drawn uniformly."""
    r, base = np.random.default_rng(seed), TireModel()
    out = []
    for _ in range(k):
        kw = {n: getattr(base, n) * (1.0 + r.uniform(-h, h)) for n, h in CONSTRUCTION_KNOBS.items()}
        kw["shoulder_length_factor"] = min(kw["shoulder_length_factor"], 1.0)
        out.append(TireModel(**kw))
    return out


def configure(seed: int, trials: int | None, tires: Any, out: Path) -> StudyConfig:
    """The default study with ``seed``, ``trials``, in memory, without figures; ``tires`` None keeps the file's."""
    config = load_config(ROOT / "studies" / "default.yaml").with_overrides(n_trials=trials, seed=seed, storage="memory", out=str(out))
    report = config.report.model_copy(update={"figures": False, "signals": False})
    update: dict[str, Any] = {"report": report}
    if tires is not None:
        update["data"] = config.data.model_copy(update={"tires": tires})
    return config.model_copy(update=update)


@contextlib.contextmanager
def patched(signals: Any = None, model: Any = None):
    """run_study on given signals (and MDRM on a given model's nominal tire)."""
    old_load, old_model = pl.load_data, pl._model
    if signals is not None:
        pl.load_data = lambda config: (signals, f"benchmark signals, {len(signals)} conditions")
    if model is not None:
        pl._model = lambda: model
    try:
        yield
    finally:
        pl.load_data, pl._model = old_load, old_model


def make_evaluator(config: StudyConfig, signals: Any, model: Any = None) -> Any:
    """An evaluator like the study's on ``signals`` (MDRM indices on ``model``'s nominal tire)."""
    with patched(model=model), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        runs, _ = pl.sensitivity_runs(config)
        indices = feature_indices(None, config.distributions(), n_nodes=config.sensitivity.n_nodes, signals=runs, windows=config.features.windows)
        return pl.build_evaluator(config, signals, indices)


def run(config: StudyConfig, signals: Any, model: Any = None) -> tuple[pd.DataFrame, Any, float]:
    """The study's front (with its robustness columns), an evaluator like the study's, and the wall time."""
    t0 = time.perf_counter()
    with patched(signals, model), contextlib.redirect_stderr(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = pl.run_study(config, progress=False)
    wall = time.perf_counter() - t0
    return result.pareto, make_evaluator(config, signals, model), wall


def best_per_budget(front: pd.DataFrame) -> dict[float, pd.Series]:
    out = {}
    for b in BUDGETS:
        within = front[(front["cost"] <= b) & np.isfinite(front["mre_validation"].astype(float))]
        if len(within):
            out[b] = within.sort_values(["mre_validation", "cost"]).iloc[0]
    return out


def transfer_mean(evaluator: Any, keys: list[str], variants: list[Any]) -> dict[str, float]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        scores = rb.transfer(evaluator, [rb.set_from_key(k) for k in keys], variants, processes=available_cores())
    return {k: v["mre_transfer"] for k, v in scores.items()}


def halves(line: TireLine) -> tuple[TireLine, TireLine]:
    """The line cut in two: new tires softer than nominal radially, and worn ones stiffer."""
    t = line.spread["radial_stiffness_N_per_m"]
    low = TireLine(spread={**line.spread, "radial_stiffness_N_per_m": Tolerance("uniform", t.low, 0.0)}, wear=(line.wear[0], 0.5))
    high = TireLine(spread={**line.spread, "radial_stiffness_N_per_m": Tolerance("uniform", 0.0, t.high)}, wear=(0.5, line.wear[1]))
    return low, high


def one_seed(seed: int, trials: int | None, n_variants: int, tmp: Path, n_constructions: int = 0) -> dict[str, Any]:
    line_cfg = configure(seed, trials, None, tmp / f"line{seed}")
    nominal_cfg = configure(seed, trials, "nominal", tmp / f"nominal{seed}")
    line, dist = line_cfg.data.tire_line()
    conditions = pl.study_design(line_cfg)
    rng = lambda name: np.random.default_rng(np.random.SeedSequence([study_seeds(seed)["tire_line"], sum(map(ord, name))]))  # noqa: E731

    studies = {}
    for name, cfg in (("nominal", nominal_cfg), ("line", line_cfg)):
        signals, _ = pl.load_data(cfg)
        studies[name] = run(cfg, signals)
    # Held-out tires from twice the line's spread: the same draws for both studies' estimators.
    wide = rb.line_variants(line, dist.n_revolutions, n_variants, seed=study_seeds(seed)["tire_variants"] + 1)
    # Fresh tires of the training line itself (1x): what the validated interval claims to cover.
    same = [rb.LineVariant(line, Disturbances(n_revolutions=dist.n_revolutions), s) for s in np.random.SeedSequence(seed + 2000).spawn(n_variants)]
    # Which part of the widening costs the keeps: the production spread or the leak, each doubled alone.
    doubled = rb.widened_line(line)
    alone = {
        "spread": [rb.LineVariant(dataclasses.replace(line, spread=doubled.spread), v.disturbances, v.seed) for v in wide],
        "leak": [rb.LineVariant(dataclasses.replace(line, leak=doubled.leak), v.disturbances, v.seed) for v in wide],
    }
    # The cross-tire halves and the other tire, each across its line.
    low, high = halves(line)
    low_signals = simulate_line(conditions, low, dist, rng=rng("low"), n_samples=line_cfg.data.n_samples)
    low_eval = make_evaluator(line_cfg, low_signals)
    high_variants = [rb.LineVariant(high, dist, s) for s in np.random.SeedSequence(seed + 1000).spawn(n_variants)]
    others = {}
    for tag, (model, disturbances) in OTHERS.items():
        # Tire 1 keeps its stream name from before tire 2 was added, so its numbers stay as they were.
        signals = simulate_line(conditions, line, disturbances, rng=rng("other" if tag == "1" else f"other {tag}"), n_samples=line_cfg.data.n_samples, model=model)
        front, evaluator, _ = run(configure(seed, trials, None, tmp / f"other{tag}{seed}"), signals, model)
        others[tag] = (evaluator, best_per_budget(front))

    rows, budget_rows = [], []
    every = sorted({k for front, _, _ in studies.values() for k in front["config_key"]})
    stress = rb.stress_variant(line, dist.n_revolutions, study_seeds(seed)["stress_line"])
    matched = rb.matched_reference(studies["line"][1], [rb.set_from_key(k) for k in every], stress)
    for name, (front, evaluator, wall) in studies.items():
        keys = list(front["config_key"])
        held = transfer_mean(evaluator, keys, wide)
        fresh = transfer_mean(evaluator, keys, same)
        hi = front["mre_validation_hi"].to_numpy(dtype=float)
        kept = {part: int((np.array([v[k] for k in keys]) <= hi).sum()) for part, v in ((p, transfer_mean(evaluator, keys, vs)) for p, vs in alone.items())}
        # A nominal study's own rule asks its variant tires (whole tires of robustness.spread) for the
        # nominal tire's interval: how well each set learns such a tire when trained on it itself.
        learnable = math.nan
        if name == "nominal":
            tires = rb.draw_variants(nominal_cfg.robustness.tolerances(), 4, study_seeds(seed)["tire_variants"])
            refs = [evaluator.refit_on(rb.variant_signals(evaluator.signals, np.arange(len(evaluator.signals)), d)) for d in tires]
            own = front["mre_validation"].to_numpy(dtype=float)
            learnable = float(np.nanmedian([np.median([r.evaluate(rb.set_from_key(k)).metrics["mre_validation"] for r in refs]) / v for k, v in zip(keys, own)]))
        rows.append(
            {
                "seed": seed,
                "training": name,
                "front sets": len(front),
                "validated MRE % (min / median / max)": "{:.2f} / {:.2f} / {:.2f}".format(*np.nanpercentile(front["mre_validation"], [0, 50, 100])),
                "keeps": f"{int((front['transfer_verdict'] == 'keeps').sum())} / {len(front)}",
                "2x: within trained-on-2x interval": f"{sum(held[k] <= matched[k]['mre_transfer_matched_hi'] for k in keys)} / {len(front)}",
                "2x: within own validated interval": f"{int((np.array([held[k] for k in keys]) <= hi).sum())} / {len(front)}",
                "2x trained on 2x: within own validated interval": f"{int((np.array([matched[k]['mre_transfer_matched'] for k in keys]) <= hi).sum())} / {len(front)}",
                "2x / trained-on-2x (median)": float(np.nanmedian([held[k] / matched[k]["mre_transfer_matched"] for k in keys])),
                "would keep on 1x-spread fresh tires": f"{int((np.array([fresh[k] for k in keys]) <= hi).sum())} / {len(front)}",
                "keeps, 2x spread only / 2x leak only": f"{kept['spread']} / {kept['leak']}",
                "2x-spread tires, MRE % (median)": float(np.nanmedian([held[k] for k in keys])),
                "variant tire trained on itself / validated (median)": learnable,
                "wall s": wall,
            }
        )
        best = best_per_budget(front)
        halves_score = transfer_mean(low_eval, [r["config_key"] for r in best.values()], high_variants)
        for b, r in best.items():
            key = r["config_key"]
            own_half = float(low_eval.evaluate(rb.set_from_key(key)).metrics["mre_validation"])
            excess = {}
            for tag, (evaluator_o, best_o) in others.items():
                on_other = float(evaluator_o.evaluate(rb.set_from_key(key)).metrics["mre_validation"])
                ref = float(best_o[b]["mre_validation"]) if b in best_o else np.nan
                excess[tag] = (on_other, ref, 100.0 * (on_other / ref - 1.0))
            budget_rows.append(
                {
                    "seed": seed,
                    "training": name,
                    "budget €": f"≤{b:g}",
                    "set": f"{r['description']} ({r['cost']:g} €)",
                    "validated %": float(r["mre_validation"]),
                    "2x-spread tires %": held[key],
                    "trained on 2x %": matched[key]["mre_transfer_matched"],
                    "half A → A %": own_half,
                    "half A → B %": halves_score[key],
                    **{f"tire {t} %": v[0] for t, v in excess.items()},
                    **{f"tire {t}'s best %": v[1] for t, v in excess.items()},
                    **{f"excess {t} %": v[2] for t, v in excess.items()},
                    "excess %": float(np.mean([v[2] for v in excess.values()])),
                }
            )
    construction_rows = []
    if n_constructions:
        # Each condition on one of the constructions, each across its own line (no transfer: these tires have no one line to widen).
        assign = np.random.default_rng(seed + 77).integers(0, n_constructions, len(conditions))
        parts = []
        for j, model in enumerate(constructions(n_constructions, seed + 99)):
            idx = np.flatnonzero(assign == j)
            if idx.size:
                parts.append((f"c{j}", simulate_line(conditions.iloc[idx].reset_index(drop=True), line, dist, rng=rng(f"constr {j}"), n_samples=line_cfg.data.n_samples, model=model)))
        cfg = configure(seed, trials, None, tmp / f"constr{seed}")
        cfg = cfg.model_copy(update={"robustness": cfg.robustness.model_copy(update={"variants": 0})})
        front, _, _ = run(cfg, concat(parts))
        for b, r in best_per_budget(front).items():
            row = {"seed": seed, "training": f"{n_constructions} constructions", "budget €": f"≤{b:g}", "set": f"{r['description']} ({r['cost']:g} €)", "validated %": float(r["mre_validation"])}
            for tag, (evaluator_o, best_o) in others.items():
                on_other = float(evaluator_o.evaluate(rb.set_from_key(r["config_key"])).metrics["mre_validation"])
                row[f"excess {tag} %"] = 100.0 * (on_other / float(best_o[b]["mre_validation"]) - 1.0) if b in best_o else np.nan
            row["excess %"] = float(np.mean([row[f"excess {t} %"] for t in others]))
            construction_rows.append(row)
    # Each other tire's own best set per budget, and what the embedded line makes of it.
    line_eval = studies["line"][1]
    own_rows = [
        {
            "seed": seed,
            "tire": tag,
            "budget €": f"≤{b:g}",
            "its best set": f"{r['description']} ({r['cost']:g} €)",
            "validated there %": float(r["mre_validation"]),
            "validated on the line %": float(line_eval.evaluate(rb.set_from_key(r["config_key"])).metrics["mre_validation"]),
        }
        for tag, (_, best_o) in others.items()
        for b, r in best_o.items()
    ]
    return {"studies": pd.DataFrame(rows), "budgets": pd.DataFrame(budget_rows), "constructions": pd.DataFrame(construction_rows), "own": pd.DataFrame(own_rows)}


def markdown(frame: pd.DataFrame) -> str:
    cells = [[f"{v:.2f}" if isinstance(v, float) else str(v) for v in row] for row in frame.itertuples(index=False)]
    head = "| " + " | ".join(frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    return "\n".join([head, rule] + ["| " + " | ".join(r) + " |" for r in cells])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--trials", type=int, default=None, help="trials per search (default: the study file's)")
    parser.add_argument("--variants", type=int, default=8, help="draws of held-out tires per check")
    parser.add_argument("--constructions", type=int, default=0, help="also train across this many constructions (an experiment; 0: off)")
    args = parser.parse_args(argv)
    studies, budgets, built, own = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            t0 = time.perf_counter()
            out = one_seed(seed, args.trials, args.variants, Path(tmp), args.constructions)
            studies.append(out["studies"])
            budgets.append(out["budgets"])
            built.append(out["constructions"])
            own.append(out["own"])
            print(f"seed {seed}: {time.perf_counter() - t0:.0f} s", flush=True)
    print("\n## Fronts\n")
    print(markdown(pd.concat(studies, ignore_index=True)))
    print("\n## Best set per budget: held-out tires, the other half of the line, another tire\n")
    print(markdown(pd.concat(budgets, ignore_index=True)))
    if len(args.seeds) > 1:
        b = pd.concat(budgets, ignore_index=True)
        mean = b.groupby(["training", "budget €"], sort=False)[["validated %", "2x-spread tires %", "trained on 2x %", "half A → B %", *[f"excess {t} %" for t in OTHERS], "excess %"]].mean().reset_index()
        print("\n## Mean over seeds\n")
        print(markdown(mean))
    print("\n## Each other tire's own best set per budget, validated there and on the embedded line\n")
    print(markdown(pd.concat(own, ignore_index=True)))
    if args.constructions:
        c = pd.concat(built, ignore_index=True)
        print(f"\n## Trained across {args.constructions} constructions: best set per budget on the other tires\n")
        print(markdown(c))
        if len(args.seeds) > 1:
            cols = ["validated %", *[f"excess {t} %" for t in OTHERS], "excess %"]
            print("\n## Mean over seeds\n")
            print(markdown(c.groupby(["training", "budget €"], sort=False)[cols].mean().reset_index()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
