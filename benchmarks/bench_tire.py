"""Speed and memory of the embedded tire model.

Prints conditions per second for the full 7 × 9 bank at 512 samples (best of
``--repeats``), with ratios against two baselines measured in the same process
(absolute times drift on the shared machine):

* ``forces``: the brush-model forces alone for the same conditions;
* ``rfft``: one ``numpy.fft.rfft`` of a float32 array the size of the output
  bank (n × 63 × 512), i.e. the cost of touching the output once spectrally;

plus ``TireModel(threads=2)`` (two chunks at a time; numpy releases the GIL),
the tire line (``simulate_line`` with its defaults: each condition on its own
tire, every disturbance on, the mean of 8 revolutions; and ``simulate_tires``,
the per-condition tires without disturbances), each timed against
``simulate`` in alternation in the same process (best CPU time of
``--repeats`` pairs, ratio = conditions/s of the row over those of simulate),
and the peak traced memory (``tracemalloc``; numpy reports its buffers to it)
and peak RSS for ``--n-memory`` conditions, against the size of the returned
float32 array.

``--against PATH`` adds an A/B against another checkout of the package (e.g.
``/work/main``, loaded under another name in the same process): both models
simulate the same conditions in alternation and the best CPU time of each
gives the ratio, which survives a busy machine better than wall-clock times
from two runs.

Run: ``python benchmarks/bench_tire.py`` (about a minute), or
``python benchmarks/bench_tire.py --n 500 --n-memory 0`` for a quick look, or
``python benchmarks/bench_tire.py --n 400 --n-memory 0 --against /work/main``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import os
import sys
import resource
import time
import tracemalloc
from pathlib import Path
from typing import Callable

import numpy as np

from placement.names import POSITIONS, RESPONSES
from placement.tire import Disturbances, TireLine, TireModel, simulate_line


def conditions(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Random conditions over the training ranges of the paper (slip up to 25 %, 15°)."""
    return {
        "slip_ratio": rng.uniform(-0.25, 0.25, n),
        "slip_angle_deg": rng.uniform(-15.0, 15.0, n),
        "load_N": rng.uniform(2000.0, 8000.0, n),
        "pressure_MPa": rng.uniform(0.18, 0.30, n),
        "speed_kmh": rng.uniform(20.0, 120.0, n),
        "friction": rng.uniform(0.4, 1.1, n),
    }


def load_checkout(root: str, name: str = "placement_baseline") -> type:
    """``TireModel`` of another checkout's ``placement`` package, imported as ``name``.

    The package uses relative imports only, so it loads beside this one.
    """
    package = Path(root) / "placement"
    spec = importlib.util.spec_from_file_location(name, package / "__init__.py", submodule_search_locations=[str(package)])
    if spec is None or spec.loader is None:
        raise SystemExit(f"--against: no placement package under {root}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return importlib.import_module(f"{name}.tire").TireModel


def interleaved_cpu(fns: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Best process CPU time of each function, run in alternation, s."""
    best = {k: float("inf") for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t = time.process_time()
            fn()
            best[k] = min(best[k], time.process_time() - t)
    return best


def best_of(repeats: int, fn) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=2000, help="conditions per timed batch")
    parser.add_argument("--n-samples", type=int, default=512)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--n-memory", type=int, default=10_000, help="conditions for the memory run (0 skips it)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--against", default=None, help="another checkout (folder holding placement/) for a same-process A/B")
    parser.add_argument("--ab-repeats", type=int, default=20, help="alternations of the A/B")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    model = TireModel()
    cond = conditions(args.n, rng)
    model.simulate({k: v[:10] for k, v in cond.items()}, n_samples=args.n_samples)  # warm-up

    t_sim = best_of(args.repeats, lambda: model.simulate(cond, n_samples=args.n_samples))
    threaded = TireModel(threads=2)
    t_thr = best_of(args.repeats, lambda: threaded.simulate(cond, n_samples=args.n_samples))
    t_forces = best_of(args.repeats, lambda: model.forces(cond))
    bank = np.random.default_rng(1).standard_normal((args.n, len(POSITIONS) * len(RESPONSES), args.n_samples)).astype(np.float32)
    t_fft = best_of(args.repeats, lambda: np.fft.rfft(bank, axis=-1))
    del bank

    print(f"TireModel.simulate: {args.n} conditions × 7 positions × 9 responses × {args.n_samples} samples, best of {args.repeats}")
    print(f"{'what':<40}{'seconds':>10}{'conditions/s':>15}{'ratio to simulate':>20}")
    rows = (
        ("simulate (full bank, float32)", t_sim),
        ("simulate, threads=2", t_thr),
        ("baseline: forces only", t_forces),
        ("baseline: rfft of an output-size array", t_fft),
    )
    for name, t in rows:
        print(f"{name:<40}{t:>10.3f}{args.n / t:>15.0f}{t / t_sim:>20.3f}")
    print(f"simulate / rfft-of-output = {t_sim / t_fft:.2f}  (target 2,000 conditions/s on an idle 2-core machine)")

    # The tire line against simulate, in alternation (the machine is shared: ratios, not times).
    line_best = interleaved_cpu(
        {
            "simulate": lambda: model.simulate(cond, n_samples=args.n_samples),
            "simulate_line": lambda: simulate_line(cond, rng=np.random.default_rng(args.seed), n_samples=args.n_samples, model=model),
            "simulate_tires": lambda: simulate_line(
                cond, TireLine(), Disturbances.off(), rng=np.random.default_rng(args.seed), n_samples=args.n_samples, model=model
            ),
        },
        args.repeats,
    )
    print(f"\ntire line vs simulate (best CPU time of {args.repeats} alternations, {args.n} conditions)")
    print(f"{'what':<40}{'cpu s':>10}{'conditions/s':>15}{'ratio to simulate':>20}")
    for name, label in (
        ("simulate", "simulate (one nominal tire)"),
        ("simulate_tires", "line tires, no disturbances"),
        ("simulate_line", "simulate_line (defaults)"),
    ):
        t = line_best[name]
        print(f"{label:<40}{t:>10.3f}{args.n / t:>15.0f}{line_best['simulate'] / t:>20.3f}")
    with open("/proc/loadavg") if os.path.exists("/proc/loadavg") else contextlib.nullcontext(None) as f:
        if f is not None:
            print(f"load average (1, 5, 15 min): {' '.join(f.read().split()[:3])}  (the machine is shared: compare ratios)")

    if args.against:
        baseline = load_checkout(args.against)()
        baseline.simulate({k: v[:10] for k, v in cond.items()}, n_samples=args.n_samples)
        best = interleaved_cpu(
            {
                "baseline": lambda: baseline.simulate(cond, n_samples=args.n_samples),
                "this": lambda: model.simulate(cond, n_samples=args.n_samples),
            },
            args.ab_repeats,
        )
        print(f"\nA/B against {args.against} (best CPU time of {args.ab_repeats} alternations, {args.n} conditions)")
        for k, t in best.items():
            print(f"{k:<40}{t:>10.3f}{args.n / t:>15.0f}")
        print(f"this / baseline conditions/s = {best['baseline'] / best['this']:.3f}")

    if args.n_memory > 0:
        cond = conditions(args.n_memory, rng)
        tracemalloc.start()
        t = time.perf_counter()
        signals = model.simulate(cond, n_samples=args.n_samples)
        elapsed = time.perf_counter() - t
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        output = signals.values.nbytes
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
        print(f"\nmemory, {args.n_memory} conditions ({elapsed:.1f} s under tracemalloc)")
        print(f"{'returned values (float32)':<34}{output / 2**30:>10.3f} GiB")
        print(f"{'peak traced allocation':<34}{peak / 2**30:>10.3f} GiB   ({peak / output:.3f} × output; limit 2 GiB)")
        print(f"{'peak RSS of the process':<34}{rss / 2**30:>10.3f} GiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
