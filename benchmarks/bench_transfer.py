"""The cost of a line study's matched reference against the transfer it judges, in one process.

Runs ``studies/default.yaml`` in memory (``--trials`` trials, no figures) for its front and
baselines, then times alternately, ``--repeats`` times, on an evaluator like the study's:

* ``transfer``: :func:`placement.robustness.transfer` on the study's eight stress-test
  draws (validation tires from twice the line's spread), in as many processes as the study uses;
* ``matched``: :func:`placement.robustness.matched_reference`, the whole design simulated
  again on tires of twice the spread and every set selected, fitted and validated on it.

Prints each figure's seconds and the median ratio matched / transfer (the machines here are
shared; a ratio taken in one process is what carries).

Usage::

    PYTHONPATH=$PWD python benchmarks/bench_transfer.py --trials 600 --repeats 3
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_tire_line as line_bench  # noqa: E402

from placement import pipeline as pl  # noqa: E402
from placement import robustness as rb  # noqa: E402
from placement.errors import PlacementWarning  # noqa: E402
from placement.fitting import available_cores  # noqa: E402
from placement.seeds import study_seeds  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=600, help="trials of the study whose sets are timed (default 600)")
    parser.add_argument("--repeats", type=int, default=3, help="alternating repeats (default 3)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        config = line_bench.configure(0, args.trials, None, Path(tmp) / "study")
        signals, _ = pl.load_data(config)
        front, evaluator, _ = line_bench.run(config, signals)
        baselines = list(config.baseline_sets().values())
    sets = {s.key: s for s in [rb.set_from_key(k) for k in front["config_key"]] + list(baselines)}
    line, dist = config.data.tire_line()
    seeds = study_seeds(config.seed)
    times: dict[str, list[float]] = {"transfer": [], "matched": []}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlacementWarning)
        for s in sets.values():
            evaluator.evaluate(s)  # the study has scored them already
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            variants = rb.line_variants(line, dist.n_revolutions, config.robustness.variants, seeds["tire_variants"])
            rb.transfer(evaluator, sets.values(), variants, processes=available_cores())
            times["transfer"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            rb.matched_reference(evaluator, sets.values(), rb.stress_variant(line, dist.n_revolutions, seeds["stress_line"]))
            times["matched"].append(time.perf_counter() - t0)
    ratio = np.median(np.array(times["matched"]) / np.array(times["transfer"]))
    print(f"{len(sets)} sets, {config.robustness.variants} transfer draws, {available_cores()} processes")
    for k, v in times.items():
        print(f"{k}: {' '.join(f'{x:.2f}' for x in v)} s")
    print(f"median ratio matched / transfer: {ratio:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
