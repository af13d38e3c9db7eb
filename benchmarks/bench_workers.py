"""Trials per second of 2 workers against 1, on a journal file and on PostgreSQL.

    python benchmarks/bench_workers.py [--trials 40] [--postgres URL]

PostgreSQL: ``--postgres`` or ``PLACEMENT_TEST_POSTGRES_URL`` (a server URL whose
user may create databases; each measurement gets a fresh database, dropped
afterwards); without either the PostgreSQL rows are skipped.

Two study sizes: ``tiny`` (cheap trials, ~20 ms of evaluation, so storage
round trips dominate) and ``heavy`` (three positions more, 120 conditions and
3 repeated splits: evaluation dominates).  The speed-up is trials/s of 2
workers over trials/s of 1 worker measured in the same process, same storage
kind, same study; the search stage only (data, sensitivity and reports
excluded).  The machine's core count bounds it.  Every trial loop (the one
worker in process, each forked worker) runs BLAS with one thread
(``placement.search.workers``); ``--blas-threads`` sets the rest of the process.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import tempfile
import uuid
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def study(folder: Path, name: str, size: str, n_trials: int) -> Path:
    spec = yaml.safe_load((ROOT / "studies" / "tiny.yaml").read_text())
    spec["name"] = name
    spec["search"]["n_trials"] = n_trials
    spec["report"] = {"figures": False, "signals": False}
    if size == "heavy":
        spec["data"]["design"]["n"] = 120
        spec["evaluation"] = {"n_repeats": 3}
        spec["space"]["positions"] = ["sidewall_l", "shoulder_l", "crown", "shoulder_r", "sidewall_r"]
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@contextlib.contextmanager
def pg_database(server: str):
    import sqlalchemy as sa

    name = f"bench_{uuid.uuid4().hex[:10]}"
    admin = sa.create_engine(server, isolation_level="AUTOCOMMIT", poolclass=sa.pool.NullPool)
    with admin.connect() as c:
        c.execute(sa.text(f'CREATE DATABASE "{name}"'))
    try:
        yield f"{server.rsplit('/', 1)[0]}/{name}"
    finally:
        with admin.connect() as c:
            c.execute(sa.text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


def measure(path: Path, out: Path, workers: int, storage: str | None) -> tuple[float, int]:
    """(seconds of the search stage, trials run)."""
    from placement.config import load_config
    from placement.pipeline import run_study
    from placement.search import WorkerOptions

    config = load_config(path).with_overrides(out=str(out), storage=storage)
    with contextlib.redirect_stderr(io.StringIO()):
        result = run_study(config, workers=WorkerOptions(workers=workers), progress=False)
    return result.timings["search"], result.n_new


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--postgres", default=os.environ.get("PLACEMENT_TEST_POSTGRES_URL"))
    ap.add_argument("--sizes", default="tiny,heavy")
    ap.add_argument("--blas-threads", type=int, default=None, help="BLAS threads outside the trial loops (the loops themselves use 1)")
    ap.add_argument("--repeats", type=int, default=2, help="runs per cell; the best rate is kept (the machine is shared)")
    args = ap.parse_args()
    import warnings

    warnings.simplefilter("ignore")
    import optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    from threadpoolctl import threadpool_limits

    if args.blas_threads:
        threadpool_limits(args.blas_threads)
    print(f"cores: {os.cpu_count()}, load average {os.getloadavg()[0]:.1f}, trials per run: {args.trials}, best of {args.repeats}, sampler nsga2")
    print(f"{'study':<7} {'storage':<11} {'1 worker trials/s':>18} {'2 workers trials/s':>19} {'speed-up':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for size in args.sizes.split(","):
            for kind in ("journal", "postgresql"):
                if kind == "postgresql" and not args.postgres:
                    print(f"{size:<7} {kind:<11} {'(no server: --postgres URL)':>48}")
                    continue
                rates = [0.0, 0.0]
                for rep in range(args.repeats):  # interleaved, so load changes hit both
                    for i, workers in enumerate((1, 2)):
                        name = f"{size}_{kind}_{workers}_{rep}"
                        path = study(folder, name, size, args.trials)
                        out = folder / name
                        if kind == "journal":
                            secs, n = measure(path, out, workers, f"journal:///{out}/study.journal")
                        else:
                            with pg_database(args.postgres) as url:
                                secs, n = measure(path, out, workers, url)
                        rates[i] = max(rates[i], n / secs)
                print(f"{size:<7} {kind:<11} {rates[0]:>18.2f} {rates[1]:>19.2f} {rates[1] / rates[0]:>8.2f}×")
    return 0


if __name__ == "__main__":
    sys.exit(main())
