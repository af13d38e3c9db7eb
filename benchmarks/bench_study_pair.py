"""A study's wall time on this checkout against another checkout, in alternating pairs.

Runs ``python -m placement.run STUDY --fresh`` in this checkout (A) and in ``--against``
(B, e.g. a ``git worktree add /tmp/old <commit>``) one after the other, A B A B …, each a
whole process with its own results folder, and prints each pair's wall-time ratio A/B and
their median.  The machines here are shared and their speed drifts; a ratio taken within
one pair is what carries, not the absolute seconds.

Usage::

    git worktree add /tmp/old <commit>
    python benchmarks/bench_study_pair.py --against /tmp/old --pairs 3 studies/default.yaml
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def wall_s(checkout: Path, study: str, out: Path) -> float:
    """Seconds one fresh study takes as a whole process run from ``checkout``."""
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "placement.run", study, "--fresh", "--no-progress", "--quiet", "--out", str(out)],
        cwd=checkout,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study", help="study file, relative to each checkout (e.g. studies/default.yaml)")
    parser.add_argument("--against", required=True, type=Path, help="the other checkout (B)")
    parser.add_argument("--pairs", type=int, default=3)
    args = parser.parse_args(argv)
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.pairs):
            # Each pair puts the other checkout first every other time, so a drift within a
            # pair favours neither.
            order = [("A", ROOT), ("B", args.against)] if i % 2 == 0 else [("B", args.against), ("A", ROOT)]
            times = {name: wall_s(where, args.study, Path(tmp) / f"{name}{i}") for name, where in order}
            ratios.append(times["A"] / times["B"])
            print(f"pair {i + 1}: A {times['A']:.1f} s, B {times['B']:.1f} s, A/B {ratios[-1]:.3f}", flush=True)
    print(f"median A/B over {len(ratios)} pairs: {statistics.median(ratios):.3f} (min {min(ratios):.3f}, max {max(ratios):.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
