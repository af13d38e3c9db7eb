"""Search wall time of a study on each storage against the same study in memory.

    python benchmarks/bench_storage.py [--study studies/default.yaml] [--trials N] [--kinds memory,journal,sqlite]

Runs the study's search through ``placement.pipeline.run_study`` (the command
line's path: the same engine, the same trials) once per storage kind, fresh,
in this order, with figures off, and prints per kind: the search's wall time,
its ratio to the in-memory run, and where the time goes:

``evaluation``
    The inner loop (sum of the evaluator's own ``timings.total`` over the
    evaluated trials: k-fold pool score and the validation fit).
``engine + sampler``
    The rest of the in-memory run: the sampler's proposals, the cache, optuna's
    bookkeeping.
``storage``
    Wall time beyond the in-memory run of the same trials.

Every kind runs the same seed, so the same trials: the counts printed must
agree.  The machine may be shared: run it twice and read the lower figures.

With the journal kind it then times, alternately in this process, the start-up check of
the written journal (``placement.storage.check_storage``'s replay) against optuna's own
load of it (``optuna.load_study`` and its trials), and prints their ratio; with
``--against CHECKOUT`` (e.g. a ``git worktree add /tmp/old <commit>``) also the check of
this checkout against that one's on the same journal, in alternating processes (best of
five calls each), and the median ratio of ``--pairs`` pairs.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run(study: Path, out: Path, storage: str, n_trials: int | None) -> dict[str, float]:
    """One fresh study on ``storage``: seconds of the search, evaluation seconds, counts."""
    from placement.config import load_config
    from placement.pipeline import run_study

    config = load_config(study).with_overrides(out=str(out), storage=storage, n_trials=n_trials)
    config = config.model_copy(update={"report": config.report.model_copy(update={"figures": False, "signals": False})})
    with contextlib.redirect_stderr(io.StringIO()):
        result = run_study(config, progress=False, fresh=True)
    trials = result.trials
    evaluated = trials[trials["duplicate_of"].isna() & (trials["config_key"].astype(str) != "")]
    eval_s = float(evaluated["eval_time_s"].fillna(0).sum()) if "eval_time_s" in evaluated.columns else float("nan")
    return {
        "search_s": result.timings["search"],
        "eval_s": eval_s,
        "n_trials": float(len(trials)),
        "n_evaluated": float(len(evaluated)),
        "mre_sum": float(trials["mre"].fillna(0).sum()),
    }


def check_against_load(journal: Path, study: Path, repeats: int = 5) -> str:
    """The start-up check's replay of ``journal`` against optuna's load of it, best of ``repeats`` each."""
    import optuna
    from optuna.storages.journal import JournalFileBackend

    from placement.config import load_config
    from placement.storage import check_storage, resolve

    spec = resolve(str(journal), results_dir=journal.parent)
    name = load_config(study).name
    check, load = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        check_storage(spec)
        check.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        optuna.load_study(study_name=name, storage=optuna.storages.JournalStorage(JournalFileBackend(str(journal)))).get_trials(deepcopy=False)
        load.append(time.perf_counter() - t0)
    size = journal.stat().st_size / 1e6
    return f"journal of {size:.1f} MB: start-up check {min(check):.2f} s, optuna's load {min(load):.2f} s, check / load {min(check) / min(load):.2f}"


_CHECK_SNIPPET = """
import sys, time
from pathlib import Path
from placement.storage import check_storage, resolve
journal = Path(sys.argv[1])
spec = resolve(str(journal), results_dir=journal.parent)
check_storage(spec)
best = float("inf")
for _ in range(5):
    t0 = time.perf_counter()
    check_storage(spec)
    best = min(best, time.perf_counter() - t0)
print(best)
"""


def check_pairs(journal: Path, against: Path, pairs: int) -> str:
    """This checkout's start-up check of ``journal`` against ``against``'s, in alternating processes."""
    import statistics
    import subprocess

    def seconds(checkout: Path) -> float:
        env = {**os.environ, "PYTHONPATH": str(checkout)}
        out = subprocess.run([sys.executable, "-c", _CHECK_SNIPPET, str(journal)], cwd=journal.parent, env=env, capture_output=True, text=True, check=True)
        return float(out.stdout.strip())

    ratios = []
    for _ in range(pairs):
        a, b = seconds(ROOT), seconds(against)
        ratios.append(a / b)
    return f"start-up check, this checkout / {against}: median {statistics.median(ratios):.3f} over {pairs} pairs (min {min(ratios):.3f}, max {max(ratios):.3f})"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=ROOT / "studies" / "default.yaml")
    ap.add_argument("--trials", type=int, default=None, help="override search.n_trials")
    ap.add_argument("--kinds", default="memory,journal,sqlite")
    ap.add_argument("--against", type=Path, default=None, help="another checkout whose start-up check to time against (journal kind)")
    ap.add_argument("--pairs", type=int, default=5, help="alternating pairs for --against (default 5)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")

    import optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    print(f"study {args.study.name}, cores {os.cpu_count()}, load average {os.getloadavg()[0]:.1f}")
    rows: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for kind in args.kinds.split(","):
            out = Path(tmp) / kind
            storage = {"memory": "memory", "journal": f"journal:///{out}/study.journal", "sqlite": f"sqlite:///{out}/study.db"}[kind]
            t0 = time.perf_counter()
            rows[kind] = run(args.study, out, storage, args.trials)
            rows[kind]["wall_s"] = time.perf_counter() - t0
        journal = Path(tmp) / "journal" / "study.journal"
        if journal.is_file():
            print(check_against_load(journal, args.study))
            if args.against is not None:
                print(check_pairs(journal, args.against, args.pairs))
    mem = rows.get("memory")
    print(f"{'storage':<9}{'trials':>7}{'evals':>7}{'search s':>10}{'÷ memory':>10}{'evaluation s':>14}{'engine+sampler s':>18}{'storage s':>11}")
    for kind, r in rows.items():
        ratio = r["search_s"] / mem["search_s"] if mem else float("nan")
        engine = (mem["search_s"] - mem["eval_s"]) if mem else float("nan")
        store = (r["search_s"] - mem["search_s"]) if mem else float("nan")
        print(f"{kind:<9}{r['n_trials']:>7.0f}{r['n_evaluated']:>7.0f}{r['search_s']:>10.1f}{ratio:>9.2f}x{r['eval_s']:>14.1f}{engine:>18.1f}{store:>11.1f}")
    if mem and any(r["mre_sum"] != mem["mre_sum"] or r["n_evaluated"] != mem["n_evaluated"] for r in rows.values()):
        print("note: the storages did not run the same trials (the seed should make them identical)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
