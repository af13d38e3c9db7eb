"""Subcommands of the ``placement`` script that are not a study run.

``placement design study.yaml [-o DIR]`` (also ``python -m placement.run
study.yaml --design-only``) writes the runs the study needs from your own FE
model or rig: ``mdrm_runs.csv`` (the Gauss-node runs of ``sensitivity.inputs``),
``training_runs.csv`` (the training design) and the templates of the two tables
the import reads (:mod:`placement.runs`).  Default folder: ``runs/`` inside the
study's results folder.

``placement import signals.csv conditions.csv -o my_tire.npz`` (also
``python -m placement.cli import ...``) reads FE or rig exports in the long
format (docs/data-format.md), checks structure, units and sign conventions, and
writes a dataset a study reads with ``data: {source: dataset, path: ...}``.

Exit status: 0 written; 2 a user error (bad or mistaken input, unwritable
output), reported in one line on stderr with nothing written (the dataset is
written to a temporary file and renamed).  ``--debug`` adds tracebacks.
Warnings (a column filled with its rated value, angles shifted by 360°, a
channel that is zero everywhere) are printed as ``note:`` lines.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Sequence

import pandas as pd

from .data import read_long_csv
from .errors import PlacementError, PlacementWarning
from .outputs import check_out_path, prepare_results_dir

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

#: First arguments of the ``placement`` script that this module handles.
SUBCOMMANDS: tuple[str, ...] = ("import", "design")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``placement import``."""
    p = argparse.ArgumentParser(prog="placement", description="Subcommands of placement (a study runs with `placement study.yaml`).")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    imp = sub.add_parser(
        "import",
        help="import FE or rig exports (long CSV) into a dataset file",
        description="Read signals and conditions in the long CSV format, check them and write a .npz dataset.",
        epilog="Format, units, axes and sign conventions: docs/data-format.md.",
    )
    imp.add_argument("signals", help="signals CSV: condition,position,response,angle_deg,value (.gz read directly)")
    imp.add_argument("conditions", help="conditions CSV: condition, operating conditions, Fx, Fy (and optional columns)")
    imp.add_argument("-o", "--output", required=True, metavar="PATH", help="dataset to write (.npz added if missing)")
    imp.add_argument("--no-checks", action="store_true", help="skip the unit and convention checks (the structure is always checked)")
    imp.add_argument("--no-progress", action="store_true", help="no progress bar")
    imp.add_argument("--debug", action="store_true", help="tracebacks for errors")
    des = sub.add_parser(
        "design",
        help="write the FE or rig runs a study needs (MDRM nodes, training design) and the import templates",
        description="Write mdrm_runs.csv, training_runs.csv and the long-format templates for a study file.",
        epilog="Then: run them, export in the long format, `placement import`, and point the study at the datasets.",
    )
    des.add_argument("study", help="the study file (YAML)")
    des.add_argument("-o", "--output", default=None, metavar="DIR", help="folder to write (default: <results folder>/runs)")
    des.add_argument("--debug", action="store_true", help="tracebacks for errors")
    return p


def run_design(study: str, output: str | None = None) -> int:
    """Write the run tables of ``study`` (see :mod:`placement.runs`); prints what was written."""
    # The study's own data and runs are not needed to list the runs to make.
    # The study file's schema and the designs load scipy.stats and scikit-learn (about 1.3 s);
    # only this subcommand needs them, so ``placement import`` does not pay for them.
    from .config import load_config
    from .runs import write_run_tables

    config = load_config(study, check_data=False)
    if output is None:
        prepare_results_dir(config.results_dir())
        folder = config.results_dir() / "runs"
    else:
        check_out_path(output, "--output")
        folder = Path(output)
    try:
        paths = write_run_tables(config, folder)
    except OSError as exc:
        raise _WriteError(f"{folder}: cannot write the run tables ({exc.strerror or exc})") from None
    mdrm = sum(1 for _ in open(paths[0], encoding="utf-8")) - 1
    train = sum(1 for _ in open(paths[1], encoding="utf-8")) - 1
    print(f"wrote {folder}: {mdrm} MDRM runs (mdrm_runs.csv), {train} training runs (training_runs.csv), import templates")
    return 0


def _first_line(exc: BaseException) -> str:
    text = str(exc)
    return text.splitlines()[0] if text else exc.__class__.__name__


def _run_import(args: argparse.Namespace) -> int:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlacementWarning)
        signals = read_long_csv(args.signals, args.conditions, checks=not args.no_checks, progress=False if args.no_progress else None)
    for note in caught:
        if issubclass(note.category, PlacementWarning):
            print(f"placement import: note: {str(note.message).splitlines()[0]}", file=sys.stderr)
        else:
            warnings.showwarning(note.message, note.category, note.filename, note.lineno)
    for note in _optional_column_notes(args.conditions):
        print(f"placement import: note: {note}", file=sys.stderr)
    try:
        path = signals.save(args.output)
    except OSError as exc:
        raise _WriteError(f"{args.output}: cannot write the dataset ({exc.strerror or exc})") from None
    print(
        f"wrote {path}: {len(signals)} conditions, {len(signals.positions)} positions × {len(signals.responses)} responses, "
        f"{signals.n_samples} samples per revolution"
    )
    return 0


#: What an optional conditions column changes when it is absent (docs/data-format.md).
_OPTIONAL_NOTES: dict[str, str] = {
    "spin_rad_s": "no spin_rad_s: the wheel spin is taken from speed_kmh and slip_ratio with the nominal rolling radius "
    "(sensor noise levels and the Ω²R-normalised features use it)",
    "contact_half_length_m": "no contact_half_length_m: not needed (features cut their windows from each curve's own contact "
    "edges); only the labelled oracle mode (features: {windows: oracle}) reads it, and the sensitivity map then uses the rated length",
}


def _optional_column_notes(conditions_csv: str) -> list[str]:
    """A note per optional conditions column the export lacks, saying what that changes."""
    try:
        header = set(pd.read_csv(conditions_csv, nrows=0).columns)
    except (OSError, ValueError):
        return []  # the import itself has read the file; nothing to add
    return [text for column, text in _OPTIONAL_NOTES.items() if column not in header]


class _WriteError(PlacementError):
    """The output file cannot be written (a user error: wrong folder, no permission)."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run a subcommand; returns the exit status (see the module docstring)."""
    args = build_parser().parse_args(list(argv) if argv is not None else None)
    try:
        if args.command == "design":
            return run_design(args.study, args.output)
        return _run_import(args)
    except PlacementError as exc:
        if args.debug:
            raise
        print(f"placement {args.command}: error: {_first_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\nplacement {args.command}: interrupted; nothing written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
