"""The default study's front with and without the one-lost constraint, and its transfer errors.

Runs ``--study`` (default ``studies/default.yaml``: extended design, Fx/Fy/Fz, eight tire variants) twice
with ``--trials`` trials each (in-memory storage, no figures):

1. as it is: the cost–error front, and per front set its update rate, validated
   error after losing one sensor, and the transfer error to the tire variants;
2. with ``search.max_mre_one_lost`` (``--max-lost``, %): only sets whose fallbacks
   keep the error below it are feasible.

Usage::

    PYTHONPATH=$PWD python benchmarks/bench_robustness.py --trials 150 --max-lost 10
    PYTHONPATH=$PWD python benchmarks/bench_robustness.py --study studies/nominal.yaml --trials 120 --max-lost 5

Prints two markdown tables (and the wall time of each run).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import tempfile
import time
from pathlib import Path

import pandas as pd

from placement.config import load_config
from placement.pipeline import run_study

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = {
    "short_name": "set",
    "cost": "cost €",
    "mre_validation": "MRE %",
    "update_hz": "update Hz",
    "mre_one_lost": "one lost %",
    "mre_one_lost_mean": "one lost mean %",
    "mre_transfer": "other tire %",
    "mre_transfer_worst": "other tire worst %",
    "transfer_verdict": "verdict",
    "description": "sensors",
}


def _run(study: Path, trials: int, out: Path, max_lost: float | None) -> tuple[pd.DataFrame, float]:
    config = load_config(study).with_overrides(n_trials=trials, storage="memory", out=str(out))
    search = config.search.model_copy(update={"max_mre_one_lost": max_lost})
    report = config.report.model_copy(update={"figures": False, "signals": False})
    config = config.model_copy(update={"search": search, "report": report})
    t0 = time.perf_counter()
    with contextlib.redirect_stderr(io.StringIO()):
        result = run_study(config, progress=False)
    return result.pareto, time.perf_counter() - t0


def _table(front: pd.DataFrame) -> str:
    frame = front.loc[:, [c for c in COLUMNS if c in front.columns]].rename(columns=COLUMNS)
    cells = [[f"{v:.2f}" if isinstance(v, float) else str(v) for v in row] for row in frame.itertuples(index=False)]
    lines = ["| " + " | ".join(frame.columns) + " |", "|" + "---|" * len(frame.columns)]
    return "\n".join(lines + ["| " + " | ".join(c) + " |" for c in cells])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=ROOT / "studies" / "default.yaml", help="the study file (default studies/default.yaml)")
    parser.add_argument("--trials", type=int, default=150, help="trials per run (default 150)")
    parser.add_argument("--max-lost", type=float, default=10.0, help="search.max_mre_one_lost of the second run, %% (default 10)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        for label, limit in (("without a one-lost constraint", None), (f"with search.max_mre_one_lost: {args.max_lost:g}", args.max_lost)):
            front, seconds = _run(args.study, args.trials, Path(tmp) / ("c" if limit else "o"), limit)
            print(f"\n### {args.study.name}, {args.trials} trials, {label} ({seconds:.0f} s)\n")
            print(_table(front))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
