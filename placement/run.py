"""Command line: ``python -m placement.run study.yaml`` (also the ``placement`` script).

Exit status: 0 done; 2 a user error (bad study file, dataset, storage URL, a stored
study that does not match, a results folder placement must not or cannot write),
reported in one line on stderr and with nothing written; 1 a fault of the machine
during the run (disk full, an I/O error), also one line; 3 the study finished
but its front is empty (no feasible set; the reports say why), one line; 130
interrupted, 143 terminated by SIGTERM (the study storage keeps every finished
trial, and the same command resumes it).
``--debug`` adds tracebacks.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
from pathlib import Path
import time
from typing import Any, Sequence

from .errors import PlacementError

__all__ = ["main", "console", "build_parser"]

#: Exit status of a study that finished with an empty front (no feasible set): no answer.
EMPTY_FRONT = 3

#: Longest error line printed: a message may quote user input, and stderr is for people.
_MAX_LINE = 500


def _one_line(exc: BaseException) -> str:
    """The first line of an error message, cut to ``_MAX_LINE`` characters."""
    text = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
    return text if len(text) <= _MAX_LINE else text[:_MAX_LINE] + "…"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="placement",
        description="Search sensor placements for an intelligent tire: cost against force-estimation error.",
        epilog="Study-file keys: docs/study-file.md.  Ready studies: studies/paper.yaml, studies/default.yaml, studies/nominal.yaml, studies/power.yaml.",
    )
    p.add_argument("study", help="the study file (YAML)")
    p.add_argument("--n-trials", type=int, default=None, metavar="N", help="total trials of the study (overrides search.n_trials)")
    p.add_argument("--seed", type=int, default=None, help="study seed (overrides seed; a stored study needs the same one)")
    p.add_argument("--storage", default=None, metavar="URL", help="optuna storage: a journal file, sqlite:///file.db, a SQLAlchemy URL, or 'memory' (default: study.journal in the results folder)")
    p.add_argument("--out", default=None, metavar="DIR", help="results folder (default results/<name>)")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="worker processes on this machine sharing the study (default 1)")
    p.add_argument("--report-only", action="store_true", help="run no trial: write the reports of the stored study (e.g. a shared --storage postgresql+psycopg2://…)")
    p.add_argument("--heartbeat", type=int, default=None, metavar="S", help="seconds between heartbeats of workers on a database server (default 20; a trial is stale after 3)")
    p.add_argument("--design-only", action="store_true", help="write the FE or rig runs the study needs (placement design) and stop")
    p.add_argument("--fresh", action="store_true", help="delete a stored study of the same name and start over (default: resume it)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--quiet", action="store_true", help="print only the final table")
    p.add_argument("--debug", action="store_true", help="tracebacks for errors; optuna's own log messages")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (see the module docstring)."""
    parser = build_parser()
    args = parser.parse_args(list(argv) if argv is not None else None)
    import optuna

    optuna.logging.set_verbosity(logging.INFO if args.debug else logging.ERROR)

    def say(msg: str) -> None:
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    for stream in (sys.stdout, sys.stderr):
        # A terminal or pipe that cannot show € or × (PYTHONIOENCODING=ascii) gets '?' instead of a traceback.
        with contextlib.suppress(AttributeError, ValueError, OSError):
            stream.reconfigure(errors="replace")  # type: ignore[union-attr]
    t0 = time.perf_counter()
    from .lifeline import exit_status, parent_signals

    try:
        with parent_signals():  # SIGTERM stops the run as Ctrl-C does (status 143)
            return _run(args, say, t0)
    except KeyboardInterrupt as exc:
        status = exit_status(exc)
        how = "terminated (SIGTERM)" if status == 143 else "interrupted"
        print(
            f"\nplacement: {how}; finished trials are kept in the study storage, run the same command again to resume",
            file=sys.stderr,
        )
        return status


def _run(args: argparse.Namespace, say: Any, t0: float) -> int:
    """:func:`main` after the arguments: run the study and print its answer; returns the exit status."""
    try:
        from .config import config_warnings, load_config
        from .outputs import check_results_dir
        from .pipeline import run_study
        from .report.summary import front_text
        from .search import WorkerOptions
        from .storage import DEFAULT_HEARTBEAT_S, resolve

        if args.design_only:
            from .cli import run_design

            return run_design(args.study, args.out and str(Path(args.out) / "runs"))
        try:
            with open(args.study, "rb"):
                pass
        except PermissionError as exc:  # the user's file, not the machine's fault
            raise PlacementError(f"{args.study}: cannot read the study file ({exc.strerror or exc}); check the path and its permissions") from None
        except OSError:
            pass  # a missing file, a folder: load_config names them
        config = load_config(args.study).with_overrides(n_trials=args.n_trials, seed=args.seed, out=args.out, storage=args.storage)
        # Before the storage is resolved: an unwritable folder is reported as such, not
        # as a storage that cannot be opened, and before any simulation runs.
        check_results_dir(config.results_dir(), study=config.name, fresh=args.fresh)
        for warning in config_warnings(config):
            print(f"placement: warning: {warning}", file=sys.stderr, flush=True)
        say(f"study {config.name}: {config.search.n_trials} trials, sampler {config.search.sampler}, results in {config.results_dir()}")
        options = WorkerOptions(workers=args.workers, heartbeat_interval=DEFAULT_HEARTBEAT_S if args.heartbeat is None else args.heartbeat)
        spec = resolve(config.search.storage, results_dir=config.results_dir(), workers=1 if args.report_only else args.workers)
        result = run_study(
            config,
            storage=spec,
            workers=options,
            report_only=args.report_only,
            fresh=args.fresh,
            progress=not (args.no_progress or args.quiet),
            debug=args.debug,
            log=say,
        )
    except PlacementError as exc:
        if args.debug:
            raise
        print(f"placement: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:
        # The machine failed the run (disk full, I/O error, a folder removed under it):
        # not the user's input, but still one line; --debug shows where.
        if args.debug:
            raise
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"placement: error: the machine failed the run: {exc.strerror or _one_line(exc)}{where}; --debug shows the traceback", file=sys.stderr)
        return 1
    print(f"\nPareto front of {config.name} ({len(result.pareto)} configurations, {result.n_finished} trials, {time.perf_counter() - t0:.0f} s):")
    if result.population:
        print(f"numbers for {result.population}")
    print(front_text(result.pareto, targets=config.targets))
    print(f"\nreports: {result.out_dir}/summary.md")
    if result.dashboard:
        print(f"dashboard: {result.dashboard}")
    for note in result.notes + (result.storage_notes if args.quiet else []):
        print(f"note: {note}", file=sys.stderr)
    if len(result.pareto) == 0:
        # Finished, but with no answer: not a success a script may take for one.
        from .report.summary import infeasibility_reasons

        reasons = infeasibility_reasons(result.trials, budget=config.search.budget, max_mre=config.search.max_mre)
        why = reasons[0] if reasons else "no trial gave a feasible set"
        print(
            f"placement: error: the front is empty ({why}); the trials are kept and {result.out_dir}/summary.md says why; "
            "loosen the study's constraints or widen search.space, then run again",
            file=sys.stderr,
        )
        return EMPTY_FRONT
    return 0


def console() -> None:
    """Entry point of the ``placement`` console script (``placement import ...`` goes to :mod:`.cli`)."""
    from .cli import SUBCOMMANDS

    if sys.argv[1:2] and sys.argv[1] in SUBCOMMANDS:
        from .cli import main as subcommand

        sys.exit(subcommand(sys.argv[1:]))
    sys.exit(main())


if __name__ == "__main__":
    sys.exit(main())
