"""Long-CSV import against pandas.read_csv on the same file, in the same process.

Generates (once, cached under /tmp) a long CSV from the embedded tire model in the
documented format (docs/data-format.md), by default 200 conditions × 7 positions ×
9 responses × 256 samples, 3.2 M rows, in one of two shapes:

``model``
    what :meth:`Signals.to_long_csv` writes: columns ``condition, position,
    response, angle_deg, value``, rows in that order, ``%.17g`` numbers (167 MB).
``fe``
    what an FE post-processor writes: columns and rows in the order ``condition,
    response, position, angle_deg``, ``position`` and ``response`` as plain
    strings, ``%.7g`` numbers (116 MB).

Times ``pandas.read_csv`` alone (C engine, and pyarrow when installed) against
``placement.data.read_long_csv`` on the same file: the median of ``--repeat``
rounds in which the readers take turns going first, warm (after one call of
each, as a long-running Python session meets it) and cold (the first call in a
fresh interpreter, as ``placement import`` meets it: the ratio then includes
whatever the import loads on its first call), and the whole ``placement import``
command (interpreter start, imports, parsing, checks and writing the dataset)
against the warm ``pandas.read_csv`` of this process and against a process that
only imports pandas and reads the file.  Prints the ratios against the C
engine and the peak memory of each (measured in a forked child, Python/numpy
allocations by tracemalloc and the child's peak resident set growth).

    python benchmarks/bench_import.py [--shape fe|model|both] [--conditions 200] [--samples 256] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import statistics
import subprocess
import sys
import time
import tracemalloc
import warnings
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

import placement
from placement.data import read_long_csv
from placement.designs import extended_design
from placement.tire import TireModel

SHAPES: tuple[str, ...] = ("fe", "model")


def fe_long_frame(signals: "object") -> pd.DataFrame:
    """The long table in an FE post-processor's order: condition, response, position, angle.

    Parameters
    ----------
    signals : placement.data.Signals
        The simulated conditions.

    Returns
    -------
    DataFrame
        Columns ``condition, response, position, angle_deg, value`` (plain strings for
        the names), one row per cell, the angle varying fastest.
    """
    values = signals.values  # type: ignore[attr-defined]
    n, n_pos, n_resp, n_samp = values.shape
    cond, ir, ip, ik = np.meshgrid(np.arange(n), np.arange(n_resp), np.arange(n_pos), np.arange(n_samp), indexing="ij")
    return pd.DataFrame(
        {
            "condition": cond.ravel(),
            "response": np.asarray(signals.responses, dtype=object)[ir.ravel()],  # type: ignore[attr-defined]
            "position": np.asarray(signals.positions, dtype=object)[ip.ravel()],  # type: ignore[attr-defined]
            "angle_deg": signals.angle_deg[ik.ravel()],  # type: ignore[attr-defined]
            "value": values.transpose(0, 2, 1, 3).ravel(),
        }
    )


def generate(n_conditions: int, n_samples: int, folder: Path, shape: str = "model") -> tuple[Path, Path]:
    """The cached pair of long CSV files for this size and shape (written once)."""
    tag = "" if shape == "model" else f"{shape}_"
    signals = folder / f"placement_bench_{tag}signals_{n_conditions}x{n_samples}.csv"
    conditions = folder / f"placement_bench_{tag}conditions_{n_conditions}x{n_samples}.csv"
    if not (signals.is_file() and conditions.is_file()):
        folder.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        s = TireModel().simulate(extended_design(n_conditions, seed=1), n_samples=n_samples, dtype=np.float64)
        tmp_s, tmp_c = signals.with_suffix(".tmp"), conditions.with_suffix(".tmp")
        if shape == "fe":
            fe_long_frame(s).to_csv(tmp_s, index=False, float_format="%.7g")
            table = pd.concat([s.conditions, s.forces, s.derived], axis=1)
            table.insert(0, "condition", np.arange(len(s)))
            table.to_csv(tmp_c, index=False, float_format="%.17g")
        else:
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


def alternating_medians(readers: dict[str, Callable[[], object]], repeat: int) -> dict[str, float]:
    """Median wall time (s) of each reader over ``repeat`` rounds, the first reader rotating.

    One untimed call of each first, so that every timed call is warm (imports done,
    file in the page cache); taking turns spreads the drift of a shared machine
    over all readers alike.
    """
    names = list(readers)
    for fn in readers.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in names}
    for r in range(repeat):
        for name in names[r % len(names) :] + names[: r % len(names)]:
            t0 = time.perf_counter()
            readers[name]()
            times[name].append(time.perf_counter() - t0)
    return {name: statistics.median(t) for name, t in times.items()}


_COLD = """
import json, sys, time, warnings
import pandas as pd
from placement.data import read_long_csv
signals, conditions, ours_first = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
def ours():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        read_long_csv(signals, conditions, progress=False)
times = {}
for name in (["ours", "pandas"] if ours_first else ["pandas", "ours"]):
    t0 = time.perf_counter()
    ours() if name == "ours" else pd.read_csv(signals)
    times[name] = time.perf_counter() - t0
print(json.dumps(times))
"""


def cold_ratio(signals: Path, conditions: Path, repeat: int) -> tuple[float, float, float]:
    """(median first-call s of read_long_csv, median s of pandas.read_csv, median ratio), each in a fresh interpreter.

    Both readers run in the same fresh process, which goes first alternating
    between rounds; the package is imported as ``placement import`` imports it.
    """
    root = str(Path(placement.__file__).resolve().parents[1])  # the same package as this process
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    ours, pandas_, ratios = [], [], []
    for r in range(repeat):
        out = subprocess.run(
            [sys.executable, "-c", _COLD, str(signals), str(conditions), str(r % 2)], capture_output=True, text=True, env=env, cwd=root, check=True
        ).stdout  # cwd: `python -c` puts the working folder first on sys.path
        t = json.loads(out.strip().splitlines()[-1])
        ours.append(t["ours"])
        pandas_.append(t["pandas"])
        ratios.append(t["ours"] / t["pandas"])
    return statistics.median(ours), statistics.median(pandas_), statistics.median(ratios)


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


def command_seconds(signals: Path, conditions: Path, repeat: int, folder: Path) -> tuple[float, float]:
    """Median wall times (s) of two whole processes, taking turns: ``placement import`` and a bare ``pandas.read_csv``.

    The command runs from interpreter start to the dataset written; the pandas
    process imports pandas and reads the file, the least any Python import of it
    costs.
    """
    root = str(Path(placement.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    out = folder / "placement_bench_import.npz"
    command = [sys.executable, "-m", "placement.cli", "import", str(signals), str(conditions), "-o", str(out), "--no-progress"]
    bare = [sys.executable, "-c", f"import pandas; pandas.read_csv({str(signals)!r})"]
    times: dict[int, list[float]] = {0: [], 1: []}
    for r in range(repeat):
        for which in (0, 1) if r % 2 == 0 else (1, 0):
            t0 = time.perf_counter()
            subprocess.run(command if which == 0 else bare, capture_output=True, env=env, cwd=root, check=True)
            times[which].append(time.perf_counter() - t0)
    out.unlink(missing_ok=True)
    return statistics.median(times[0]), statistics.median(times[1])


def bench_shape(shape: str, args: argparse.Namespace) -> None:
    """Print the table of one file shape."""
    signals, conditions = generate(args.conditions, args.samples, args.cache, shape)
    size_mb = signals.stat().st_size / 1e6

    def ours() -> object:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return read_long_csv(signals, conditions, progress=False)

    c_engine = "pandas.read_csv (C engine)"
    readers: dict[str, Callable[[], object]] = {c_engine: lambda: pd.read_csv(signals)}
    if pyarrow_available():
        readers["pandas.read_csv (pyarrow engine)"] = lambda: pd.read_csv(signals, engine="pyarrow")
    readers["read_long_csv"] = ours
    memory = {name: peak_memory(fn) for name, fn in readers.items()}  # first: forked children start small
    cold_ours, cold_pandas, cold = cold_ratio(signals, conditions, args.repeat)
    command, bare = command_seconds(signals, conditions, args.repeat, args.cache)
    times = alternating_medians(readers, args.repeat)
    final = ours()
    final_mib = final.values.nbytes / 2**20  # type: ignore[attr-defined]
    baseline = times[c_engine]
    print(f"shape {shape}, file {signals.name}: {size_mb:.0f} MB, {final.values.shape} float64 = {final_mib:.1f} MiB final array")  # type: ignore[attr-defined]
    print(f"{'reader':34s} {'median s':>8s} {'/ C eng.':>9s} {'traced MiB':>11s} {'/ final':>8s} {'RSS+ MiB':>9s}")
    for name, t in times.items():
        traced, rss = memory[name]
        print(f"{name:34s} {t:8.2f} {t / baseline:9.2f} {traced:11.1f} {traced / final_mib:8.2f} {rss:9.1f}")
    print(f"{'read_long_csv, first call (cold)':34s} {cold_ours:8.2f} {cold:9.2f}   (pandas.read_csv in the same fresh process: {cold_pandas:.2f} s)")
    print(
        f"{'placement import (whole command)':34s} {command:8.2f} {command / baseline:9.2f}   (its own process, interpreter start to dataset written; "
        f"{command / bare:.2f} × a process that imports pandas and calls read_csv, {bare:.2f} s)"
    )
    print(f"(ratios against pandas.read_csv, C engine, in this process; median of {args.repeat} alternating rounds; cold: median of {args.repeat} fresh interpreters)")
    print()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--shape", choices=[*SHAPES, "both"], default="both", help="file shape (see the module docstring)")
    p.add_argument("--conditions", type=int, default=200)
    p.add_argument("--samples", type=int, default=256)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--cache", type=Path, default=Path("/tmp"))
    args = p.parse_args(argv)
    for shape in SHAPES if args.shape == "both" else (args.shape,):
        bench_shape(shape, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
