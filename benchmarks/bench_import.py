"""Long-CSV import against pandas.read_csv on the same file, in the same process.

Generates (once, cached under /tmp) a long CSV from the embedded tire model in the
documented format (docs/data-format.md): by default 200 conditions × 7 positions ×
9 responses × 256 samples, 3.2 M rows, about 167 MB.  Times ``pandas.read_csv``
alone (pyarrow engine when pyarrow is installed, and the C engine) against
``placement.data.read_long_csv``, best of ``--repeat``, and prints the ratios and
the peak memory of each (measured in a forked child, Python/numpy allocations by
tracemalloc and the child's peak resident set growth).

    python benchmarks/bench_import.py [--conditions 200] [--samples 256] [--repeat 3]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
import tracemalloc
import warnings
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from placement.data import read_long_csv
from placement.designs import extended_design
from placement.tire import TireModel


def generate(n_conditions: int, n_samples: int, folder: Path) -> tuple[Path, Path]:
    """The cached pair of long CSV files for this size (written once)."""
    signals = folder / f"placement_bench_signals_{n_conditions}x{n_samples}.csv"
    conditions = folder / f"placement_bench_conditions_{n_conditions}x{n_samples}.csv"
    if not (signals.is_file() and conditions.is_file()):
        t0 = time.perf_counter()
        s = TireModel().simulate(extended_design(n_conditions, seed=1), n_samples=n_samples, dtype=np.float64)
        tmp_s, tmp_c = signals.with_suffix(".tmp"), conditions.with_suffix(".tmp")
        s.to_long_csv(tmp_s, tmp_c)
        tmp_s.replace(signals)
        tmp_c.replace(conditions)
        print(f"generated {signals} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return signals, conditions


def pyarrow_available() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def best_of(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _status_kib(field: str) -> int:
    """A field of /proc/self/status in KiB (VmRSS now, VmHWM the peak)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    return 0


def _child(fn: Callable[[], object], queue: "mp.Queue[tuple[float, float]]") -> None:
    rss0 = _status_kib("VmRSS")
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    queue.put((peak / 2**20, (_status_kib("VmHWM") - rss0) / 2**10))


def peak_memory(fn: Callable[[], object]) -> tuple[float, float]:
    """(tracemalloc peak, resident-set peak growth) in MiB of ``fn`` run in a forked child.

    Run before anything large is allocated in the parent, so that the child starts small.
    tracemalloc sees numpy and Python allocations, not pyarrow's memory pool.
    """
    ctx = mp.get_context("fork")
    queue: "mp.Queue[tuple[float, float]]" = ctx.Queue()
    child = ctx.Process(target=_child, args=(fn, queue))
    child.start()
    result = queue.get()
    child.join()
    return result


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--conditions", type=int, default=200)
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--cache", type=Path, default=Path("/tmp"))
    args = p.parse_args(argv)
    signals, conditions = generate(args.conditions, args.samples, args.cache)
    size_mb = signals.stat().st_size / 1e6

    def ours() -> object:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return read_long_csv(signals, conditions, progress=False)

    readers: dict[str, Callable[[], object]] = {"pandas.read_csv (C engine)": lambda: pd.read_csv(signals)}
    if pyarrow_available():
        readers["pandas.read_csv (pyarrow engine)"] = lambda: pd.read_csv(signals, engine="pyarrow")
    readers["read_long_csv"] = ours
    memory = {name: peak_memory(fn) for name, fn in readers.items()}  # first: forked children start small
    times = {name: best_of(fn, args.repeat) for name, fn in readers.items()}
    final = ours()
    final_mib = final.values.nbytes / 2**20  # type: ignore[attr-defined]
    baseline = min(t for name, t in times.items() if name.startswith("pandas"))
    print(f"file {signals.name}: {size_mb:.0f} MB, {final.values.shape} float64 = {final_mib:.1f} MiB final array")  # type: ignore[attr-defined]
    print(f"{'reader':34s} {'best s':>7s} {'/ pandas':>9s} {'traced MiB':>11s} {'/ final':>8s} {'RSS+ MiB':>9s}")
    for name, t in times.items():
        traced, rss = memory[name]
        print(f"{name:34s} {t:7.2f} {t / baseline:9.2f} {traced:11.1f} {traced / final_mib:8.2f} {rss:9.1f}")
    print(f"(ratio against the fastest pandas reader here, {baseline:.2f} s; best of {args.repeat})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
