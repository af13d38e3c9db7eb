"""The :class:`Signals` container, dataset files, and import of external FE or rig data.

A :class:`Signals` holds, for ``n`` operating conditions, every channel (position ×
response) over one revolution, sampled on a common angle grid ``τ = Ωt`` with the
contact centre at ``τ = 0`` and the entry to the contact patch at ``τ < 0``, plus
the true forces and the per-condition derived quantities (contact half-length,
deflection, wheel spin).  It is what the embedded tire model returns and what a
user's own export is turned into.

Dataset files (``save`` / :func:`load_dataset`) are NumPy ``.npz`` archives read
with ``allow_pickle=False``: plain arrays and one JSON string, nothing executable.

External data (:func:`read_long_csv`, or ``placement import`` on the command line)
comes in a *long* format that any FE post-processor or rig logger can write; the
full description, with axes, signs and the checks, is docs/data-format.md.  Both
tables are comma-separated with decimal points:

``signals.csv``
    one row per condition, position, response and angle::

        condition,position,response,angle_deg,value
        0,crown,A1,-180.0,1187.3
        ...

    ``angle_deg`` is the wheel angle in degrees with the contact centre at 0 and
    the entry side negative, on one grid shared by every channel and condition.
    ``value`` is in SI units (m/s² for ``A*``, log strain for ``LE*``, m for ``U*``).
    Any subset of the 7 positions × 9 responses may be given, but every condition
    must carry every channel that any condition carries.

``conditions.csv``
    one row per condition: ``condition`` (the key used in ``signals.csv``), the
    operating-condition columns (``slip_ratio, slip_angle_deg, load_N,
    pressure_MPa, speed_kmh, friction``; missing ones take the rated values) and
    the measured forces ``Fx, Fy, Fz`` in N (``Fz`` defaults to ``load_N``).
    Optional derived columns: ``contact_half_length_m``, ``deflection_m``,
    ``rolling_radius_m``, ``liner_radius_m``, ``spin_rad_s``.  Without
    ``spin_rad_s`` the spin is ``V (1 + κ) / R_e`` with the nominal rolling radius
    ``names.NOMINAL_ROLLING_RADIUS_M`` (never a true deflection); without
    ``liner_radius_m``, ``names.NOMINAL_LINER_RADIUS_M``; unknown lengths stay NaN.
"""

from __future__ import annotations

import csv
import gzip
import json
import os
import re
import sys
import tempfile
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator, Mapping

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from . import importing
from .errors import DataError
from .measurable import measurable_geometry
from .names import (
    CONDITION_COLUMNS,
    DERIVED_COLUMNS,
    FORCES,
    NOMINAL_LINER_RADIUS_M,
    NOMINAL_ROLLING_RADIUS_M,
    POSITIONS,
    RATED_CONDITIONS,
    RESPONSE_UNITS,
    RESPONSES,
)

__all__ = ["Signals", "load_dataset", "load_datasets", "concat", "tire_groups", "read_long_csv", "read_csv_table", "default_file_mode", "FORMAT_VERSION"]

#: Version tag written into dataset files; bumped on an incompatible change.
FORMAT_VERSION = 1

def _frame(obj: pd.DataFrame | Mapping[str, Iterable[float]], columns: Iterable[str], what: str, n: int) -> pd.DataFrame:
    frame = pd.DataFrame(obj).reset_index(drop=True)
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise DataError(f"Signals.{what}: missing columns {missing}")
    frame = frame.loc[:, list(columns)].astype(float)
    if len(frame) != n:
        raise DataError(f"Signals.{what}: {len(frame)} rows for {n} conditions")
    return frame


@dataclass(frozen=True, eq=False)
class Signals:
    """Inner-liner responses over one revolution for a set of operating conditions.

    Parameters
    ----------
    values : ndarray, shape (n_conditions, n_positions, n_responses, n_samples)
        Response values in SI units (m/s², log strain, m); float32 or float64.
    angle : ndarray, shape (n_samples,)
        Wheel angle τ in rad, increasing, contact centre at 0, entry at τ < 0.
    conditions : DataFrame
        One row per condition with the columns of ``names.CONDITION_COLUMNS``.
    forces : DataFrame
        True ``Fx, Fy, Fz`` in N, one row per condition.
    derived : DataFrame
        ``contact_half_length_m, deflection_m, spin_rad_s, rolling_radius_m,
        liner_radius_m`` per condition (NaN where unknown).
    positions, responses : tuple of str
        Names along axes 1 and 2 (a subset of the vocabulary, in vocabulary order).
    meta : dict
        Free-form provenance (source, model parameters); JSON-serialisable.
    tires : ndarray of str, shape (n_conditions,), optional
        The tire each condition was simulated or measured on (labels; ``None``: one
        unnamed tire).  ``placement.tire.simulate_line`` sets it.
    """

    values: np.ndarray
    angle: np.ndarray
    conditions: pd.DataFrame
    forces: pd.DataFrame
    derived: pd.DataFrame
    positions: tuple[str, ...] = POSITIONS
    responses: tuple[str, ...] = RESPONSES
    meta: dict = field(default_factory=dict)
    tires: np.ndarray | None = None

    def __post_init__(self) -> None:
        values = np.asarray(self.values)
        if values.ndim != 4:
            raise DataError(f"Signals.values: expected 4 axes [condition, position, response, sample], got shape {values.shape}")
        n, n_pos, n_resp, n_samp = values.shape
        positions = tuple(self.positions)
        responses = tuple(self.responses)
        unknown = [p for p in positions if p not in POSITIONS] + [r for r in responses if r not in RESPONSES]
        if unknown:
            raise DataError(f"Signals: unknown names {unknown}; positions are {list(POSITIONS)}, responses {list(RESPONSES)}")
        if (n_pos, n_resp) != (len(positions), len(responses)):
            raise DataError(f"Signals.values: shape {values.shape} does not match {len(positions)} positions × {len(responses)} responses")
        angle = np.asarray(self.angle, dtype=float)
        if angle.shape != (n_samp,) or (n_samp > 1 and np.any(np.diff(angle) <= 0)):
            raise DataError(f"Signals.angle: expected {n_samp} increasing angles in rad")
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "angle", angle)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "responses", responses)
        object.__setattr__(self, "conditions", _frame(self.conditions, CONDITION_COLUMNS, "conditions", n))
        object.__setattr__(self, "forces", _frame(self.forces, FORCES, "forces", n))
        object.__setattr__(self, "derived", _frame(self.derived, DERIVED_COLUMNS, "derived", n))
        if self.tires is not None:
            tires = np.asarray(self.tires).astype(str)
            if tires.shape != (n,):
                raise DataError(f"Signals.tires: expected one tire label per condition ({n}), got shape {tires.shape}")
            object.__setattr__(self, "tires", tires)

    # ------------------------------------------------------------------ shape
    def __len__(self) -> int:
        return self.values.shape[0]

    @property
    def n_samples(self) -> int:
        """Samples per revolution."""
        return self.values.shape[3]

    @property
    def channels(self) -> list[tuple[str, str]]:
        """All (position, response) pairs in storage order."""
        return [(p, r) for p in self.positions for r in self.responses]

    @property
    def angle_deg(self) -> np.ndarray:
        """Wheel angle in degrees, shape (n_samples,)."""
        return np.degrees(self.angle)

    def arc_mm(self, condition: int | None = None) -> np.ndarray:
        """Arc length along the liner in mm, ``τ · R_liner``.

        Returns shape (n_samples,) for one condition, else (n_conditions, n_samples).
        """
        radius = self.derived["liner_radius_m"].to_numpy()
        arc = 1e3 * radius[:, None] * self.angle[None, :]
        return arc if condition is None else arc[condition]

    # -------------------------------------------------------------- selection
    def _index(self, names: tuple[str, ...], wanted: str | Iterable[str] | None, what: str) -> list[int] | int:
        if wanted is None:
            return list(range(len(names)))
        if isinstance(wanted, str):
            if wanted not in names:
                raise DataError(f"Signals: unknown {what} {wanted!r}; available: {list(names)}")
            return names.index(wanted)
        return [self._index(names, w, what) for w in wanted]  # type: ignore[misc]

    def sel(
        self,
        position: str | Iterable[str] | None = None,
        response: str | Iterable[str] | None = None,
    ) -> np.ndarray:
        """Values of the named channels.

        A single name drops that axis, a list keeps it: ``sel("crown", "A1")``
        has shape (n_conditions, n_samples), ``sel(["crown"], ["A1", "U2"])``
        shape (n_conditions, 1, 2, n_samples).
        """
        ip = self._index(self.positions, position, "position")
        ir = self._index(self.responses, response, "response")
        out = self.values[:, ip]
        if isinstance(ip, int):
            return out[:, ir]
        return out[:, :, ir]

    def channel(self, position: str, response: str) -> np.ndarray:
        """One channel, shape (n_conditions, n_samples)."""
        return self.sel(position, response)

    def subset(self, rows: Iterable[int] | np.ndarray) -> "Signals":
        """The signals of the given condition rows (integer indices or a boolean mask)."""
        idx = np.asarray(rows)
        if idx.dtype == bool:
            idx = np.flatnonzero(idx)
        return Signals(
            values=self.values[idx],
            angle=self.angle,
            conditions=self.conditions.iloc[idx].reset_index(drop=True),
            forces=self.forces.iloc[idx].reset_index(drop=True),
            derived=self.derived.iloc[idx].reset_index(drop=True),
            positions=self.positions,
            responses=self.responses,
            meta=dict(self.meta),
            tires=None if self.tires is None else self.tires[idx],
        )

    def to_long(self) -> pd.DataFrame:
        """Tidy view: one row per condition, position, response and angle.

        Columns ``condition, position, response, angle_deg, value`` (plus
        ``unit``), the same format :func:`read_long_csv` reads.
        """
        n, n_pos, n_resp, n_samp = self.values.shape
        cond, ip, ir, ik = np.meshgrid(np.arange(n), np.arange(n_pos), np.arange(n_resp), np.arange(n_samp), indexing="ij")
        resp = np.asarray(self.responses)[ir.ravel()]
        return pd.DataFrame(
            {
                "condition": cond.ravel(),
                "position": pd.Categorical(np.asarray(self.positions)[ip.ravel()], categories=list(self.positions)),
                "response": pd.Categorical(resp, categories=list(self.responses)),
                "angle_deg": self.angle_deg[ik.ravel()],
                "value": self.values.ravel(),
                "unit": pd.Categorical([RESPONSE_UNITS[r] for r in resp]),
            }
        )

    def to_long_csv(self, signals_csv: str | os.PathLike, conditions_csv: str | os.PathLike) -> None:
        """Write the long format that :func:`read_long_csv` reads back."""
        self.to_long().drop(columns="unit").to_csv(signals_csv, index=False, float_format="%.17g")
        table = pd.concat([self.conditions, self.forces, self.derived], axis=1)
        table.insert(0, "condition", np.arange(len(self)))
        table.to_csv(conditions_csv, index=False, float_format="%.17g")

    # -------------------------------------------------------------------- I/O
    def save(self, path: str | os.PathLike) -> Path:
        """Write the dataset to ``path`` (``.npz``), atomically; returns the path.

        Round-trips exactly through :func:`load_dataset` (dtypes preserved, no pickle).
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(path.suffix + ".npz") if path.suffix else path.with_suffix(".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {
            "values": self.values,
            "angle": self.angle,
            "conditions": self.conditions.to_numpy(dtype=float),
            "forces": self.forces.to_numpy(dtype=float),
            "derived": self.derived.to_numpy(dtype=float),
            "positions": np.asarray(self.positions, dtype=str),
            "responses": np.asarray(self.responses, dtype=str),
            "header": np.asarray(json.dumps({"format": "placement.signals", "version": FORMAT_VERSION, "meta": self.meta})),
        }
        if self.tires is not None:
            arrays["tires"] = np.asarray(self.tires, dtype=str)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".npz")
        os.close(fd)
        try:
            np.savez(tmp, **arrays)
            os.chmod(tmp, default_file_mode())  # mkstemp makes 0600; a dataset is shared like any file
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path


def default_file_mode() -> int:
    """The mode a plain ``open(path, "w")`` would give a new file under the current umask."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


#: Arrays of a dataset archive, written by :meth:`Signals.save`.
_DATASET_ARRAYS: tuple[str, ...] = ("header", "values", "angle", "conditions", "forces", "derived", "positions", "responses")
#: Arrays a dataset may carry (files written before they existed load without them).
_OPTIONAL_ARRAYS: tuple[str, ...] = ("tires",)

# Errors the readers of numpy, zipfile, gzip and pandas raise on a damaged or foreign
# file; each becomes one DataError line naming the file.
_FILE_ERRORS: tuple[type[BaseException], ...] = (
    OSError,
    ValueError,
    KeyError,
    EOFError,
    zipfile.BadZipFile,
    zlib.error,
    csv.Error,
    UnicodeError,
    MemoryError,
    OverflowError,
    IndexError,
    TypeError,
)


def _one_line(exc: BaseException) -> str:
    """An exception as one short line (pandas and numpy messages may span several)."""
    text = str(exc).strip().splitlines()
    line = text[0].strip() if text else ""
    if "allow_pickle" in line or "pickle" in line.lower():
        # numpy's advice to set allow_pickle is the wrong fix for a dataset: never run pickles
        return "holds pickled Python objects, which placement never loads"
    return f"{exc.__class__.__name__}: {line}" if line else exc.__class__.__name__


def _dataset_error(path: Path, what: str) -> DataError:
    return DataError(f"{path}: {what}; write datasets with Signals.save() or `placement import`")


def _check_array(path: Path, name: str, array: np.ndarray, *, kind: str, ndim: int, width: int | None = None) -> None:
    """A dataset array must have the dtype kind (``"f"`` real float, ``"U"`` text) and shape Signals.save writes."""
    if array.dtype.kind != kind or (kind == "f" and array.dtype.itemsize not in (4, 8)):
        want = "real float32 or float64" if kind == "f" else "text"
        raise _dataset_error(path, f"array {name!r} has dtype {array.dtype}, expected {want}")
    if array.ndim != ndim or (width is not None and array.shape[1] != width):
        want = f"{ndim} axes" + (f" with {width} columns" if width is not None else "")
        raise _dataset_error(path, f"array {name!r} has shape {array.shape}, expected {want}")


def _check_finite(path: Path, name: str, table: np.ndarray, columns: tuple[str, ...], *, allow_nan: bool = False) -> None:
    bad = np.isinf(table) if allow_nan else ~np.isfinite(table)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        what = "an infinite" if allow_nan else "a NaN or infinite"
        raise _dataset_error(path, f"{name} column {columns[col]} has {what} value at condition row {row}")


def _read_archive(path: Path) -> dict[str, np.ndarray]:
    """Every array of a dataset archive, read without pickles; DataError for anything else."""
    if path.stat().st_size == 0:
        raise _dataset_error(path, "unreadable dataset (empty file)")
    try:
        archive = np.load(path, allow_pickle=False)
    except _FILE_ERRORS as exc:
        # numpy falls back to unpickling any file without the zip or .npy magic: its
        # "allow_pickle" advice means "not a NumPy file", never "unpickle it"
        reason = _one_line(exc)
        reason = "not a NumPy .npz archive" if "pickle" in reason else reason
        raise _dataset_error(path, f"unreadable dataset ({reason})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise _dataset_error(path, "unreadable dataset (a single NumPy array, not a .npz archive)")
    with archive:
        if "header" not in archive.files:
            raise _dataset_error(path, "not a placement dataset (no 'placement.signals' header)")
        missing = [name for name in _DATASET_ARRAYS if name not in archive.files]
        if missing:
            raise _dataset_error(path, f"not a complete placement dataset (missing arrays {missing})")
        try:
            names = _DATASET_ARRAYS + tuple(a for a in _OPTIONAL_ARRAYS if a in archive.files)
            return {name: archive[name] for name in names}
        except _FILE_ERRORS as exc:
            raise _dataset_error(path, f"unreadable dataset (damaged or truncated: {_one_line(exc)})") from None


def _read_header(path: Path, header: np.ndarray) -> dict:
    if header.dtype.kind != "U" or header.ndim != 0:
        raise _dataset_error(path, "not a placement dataset (the header is not a text string)")
    try:
        parsed = json.loads(str(header))
    except ValueError:
        parsed = None
    if not isinstance(parsed, dict) or parsed.get("format") != "placement.signals":
        raise _dataset_error(path, "not a placement dataset (no 'placement.signals' header)")
    if parsed.get("version") != FORMAT_VERSION:
        raise DataError(f"{path}: dataset format version {parsed.get('version')}, this placement reads {FORMAT_VERSION}")
    meta = parsed.get("meta", {})
    return meta if isinstance(meta, dict) else {"meta": meta}


def load_dataset(path: str | os.PathLike) -> Signals:
    """Read a dataset written by :meth:`Signals.save`.

    Raises
    ------
    DataError
        One line naming the file: missing, empty, truncated or damaged, not a
        ``placement`` dataset (foreign archive, a bare array, pickled objects,
        missing arrays), arrays of the wrong dtype (complex, integer, text) or
        shape, a NaN or infinite signal, angle, condition or force.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such dataset file; write one with Signals.save() or import CSV with read_long_csv()")
    arrays = _read_archive(path)
    meta = _read_header(path, arrays["header"])
    values = arrays["values"]
    _check_array(path, "values", values, kind="f", ndim=4)
    _check_array(path, "angle", arrays["angle"], kind="f", ndim=1)
    for name, columns in (("conditions", CONDITION_COLUMNS), ("forces", FORCES), ("derived", DERIVED_COLUMNS)):
        _check_array(path, name, arrays[name], kind="f", ndim=2, width=len(columns))
    for name in ("positions", "responses") + (("tires",) if "tires" in arrays else ()):
        _check_array(path, name, arrays[name], kind="U", ndim=1)
    positions, responses = arrays["positions"], arrays["responses"]
    # A NaN sample would silently turn into undefined features downstream; the
    # file is user input, so name where it is (read_long_csv does the same).
    bad = ~np.isfinite(values)
    if bad.any():
        row, ip, ir, _ = np.argwhere(bad)[0]
        where = f"{positions[ip]} {responses[ir]}" if ip < len(positions) and ir < len(responses) else f"[{ip}, {ir}]"
        raise DataError(
            f"{path}: signal {where} has a NaN or infinite value at condition row {row} "
            f"({int(bad.sum())} in all); fill or drop those conditions before Signals.save()"
        )
    if not np.isfinite(arrays["angle"]).all():
        raise _dataset_error(path, "the angle grid has a NaN or infinite value")
    _check_finite(path, "conditions", arrays["conditions"], CONDITION_COLUMNS)
    _check_finite(path, "forces", arrays["forces"], FORCES)
    _check_finite(path, "derived", arrays["derived"], DERIVED_COLUMNS, allow_nan=True)  # unknown lengths are NaN
    try:
        return Signals(
            values=values,
            angle=arrays["angle"],
            conditions=pd.DataFrame(arrays["conditions"], columns=list(CONDITION_COLUMNS)),
            forces=pd.DataFrame(arrays["forces"], columns=list(FORCES)),
            derived=pd.DataFrame(arrays["derived"], columns=list(DERIVED_COLUMNS)),
            positions=tuple(str(p) for p in positions),
            responses=tuple(str(r) for r in responses),
            meta=meta,
            tires=arrays.get("tires"),
        )
    except DataError as exc:
        raise DataError(f"{path}: {exc}") from None


def _difference(a: Signals, b: Signals) -> str | None:
    """How two tires' datasets differ in what a study must share (None: stackable); dtype never counts."""
    if a.n_samples != b.n_samples:
        return f"has a {b.n_samples}-angle grid, {{a}} {a.n_samples}"
    if not np.allclose(a.angle, b.angle, rtol=0.0, atol=1e-9):
        k = int(np.argmax(np.abs(a.angle - b.angle)))
        return f"has other angles than {{a}} (sample {k}: {np.degrees(b.angle[k]):.6g}° against {np.degrees(a.angle[k]):.6g}°)"
    for what, x, y in (("position", a.positions, b.positions), ("response", a.responses, b.responses)):
        if set(x) != set(y):
            extra, lacking = sorted(set(y) - set(x)), sorted(set(x) - set(y))
            return f"lacks {what}s {lacking} that {{a}} has" if lacking else f"has {what}s {extra} that {{a}} lacks"
        if x != y:
            return f"lists its {what}s in another order than {{a}} ({list(y)} against {list(x)})"
    return None


def concat(parts: Iterable[tuple[str, Signals]]) -> Signals:
    """One :class:`Signals` of several tires' datasets, each condition labelled with its tire.

    Parameters
    ----------
    parts : iterable of (label, Signals)
        One entry per tire or construction, e.g. ``("tire_a", signals_a)``.  A part
        that carries its own ``tires`` labels keeps them as ``"<label>/<own label>"``.

    Returns
    -------
    Signals
        The parts' conditions in the given order; ``tires`` set for every condition;
        ``values`` float64 when the parts' dtypes differ; ``meta`` ``{"tires": {label: meta}}``.

    Raises
    ------
    DataError
        No part, duplicate labels, or parts whose angle grids, positions or responses
        differ (one line naming both labels and the difference).
    """
    parts = list(parts)
    if not parts:
        raise DataError("concat: no datasets to stack")
    labels = [str(label) for label, _ in parts]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise DataError(f"concat: tire {dup[0]!r} given twice; give every tire's file its own name")
    first_label, first = labels[0], parts[0][1]
    for label, sig in zip(labels[1:], [p for _, p in parts[1:]]):
        diff = _difference(first, sig)
        if diff is not None:
            raise DataError(f"{label} {diff.format(a=first_label)}; export every tire with the same channels on the same grid")
    tires = np.concatenate(
        [np.full(len(sig), label) if sig.tires is None else np.char.add(f"{label}/", sig.tires.astype(str)) for label, (_, sig) in zip(labels, parts)]
    )
    dtype = np.result_type(*[sig.values.dtype for _, sig in parts])
    return Signals(
        values=np.concatenate([np.asarray(sig.values, dtype=dtype) for _, sig in parts]),
        angle=first.angle,
        conditions=pd.concat([sig.conditions for _, sig in parts], ignore_index=True),
        forces=pd.concat([sig.forces for _, sig in parts], ignore_index=True),
        derived=pd.concat([sig.derived for _, sig in parts], ignore_index=True),
        positions=first.positions,
        responses=first.responses,
        meta={"tires": {label: dict(sig.meta) for label, (_, sig) in zip(labels, parts)}},
        tires=tires,
    )


def load_datasets(paths: str | os.PathLike | Iterable[str | os.PathLike]) -> Signals:
    """Read one dataset, or several (one file per tire) stacked into one labelled :class:`Signals`.

    Parameters
    ----------
    paths : path or list of paths
        A single path is :func:`load_dataset`.  A list: each file is one tire,
        labelled by its stem (``tire_a.npz`` → ``tire_a``); see :func:`concat`.

    Raises
    ------
    DataError
        One line naming the file: what :func:`load_dataset` refuses, two files with
        the same stem, or two tires whose grids or channels differ (naming both).
    """
    if isinstance(paths, (str, os.PathLike)):
        return load_dataset(paths)
    files = [Path(p) for p in paths]
    if not files:
        raise DataError("no dataset files given (an empty list); give one dataset file per tire")
    stems = [f.stem for f in files]
    for i, stem in enumerate(stems):
        if stem in stems[:i]:
            raise DataError(f"{files[i]} and {files[stems.index(stem)]} have the same name {stem!r}, which labels the tire; rename one")
    loaded = [(f, load_dataset(f)) for f in files]
    first_file, first = loaded[0]
    for f, sig in loaded[1:]:
        diff = _difference(first, sig)
        if diff is not None:
            raise DataError(f"{f.name} {diff.format(a=first_file.name)}; export every tire with the same channels on the same grid")
    return concat([(f.stem, sig) for f, sig in loaded])


def tire_groups(signals: Signals) -> np.ndarray | None:
    """Per-condition tire labels when they group conditions, else None.

    None without labels, with one tire, and when every condition is its own tire
    (the simulated line): those keep the condition split.
    """
    if signals.tires is None:
        return None
    n_tires = len(np.unique(signals.tires))
    return signals.tires if 1 < n_tires < len(signals) else None


def _fmt(value: object) -> str:
    """A condition key as the user wrote it (numpy scalars without their type), a long one cut short."""
    text = str(value.item() if isinstance(value, np.generic) else value)
    return text if len(text) <= 40 else importing.preview(text)


# How much of a file the separator check reads: the header and the first data rows.
_SNIFF_BYTES = 1 << 16
_SNIFF_ROWS = 20
_SEPARATORS = {";": "semicolon", "\t": "tab"}
_COMMA_FIX = "export it with commas between columns and decimal points in numbers (0.24, not 0,24)"


def _sniff_lines(path: Path) -> list[str]:
    """The first lines of a CSV file as text ([] if it cannot be read here: pandas then says why)."""
    suffix = path.suffix.lower()
    if suffix in {".bz2", ".zip", ".xz", ".zst", ".tar", ".tgz"}:
        return []
    try:
        with (gzip.open(path, "rb") if suffix == ".gz" else open(path, "rb")) as f:
            head = f.read(_SNIFF_BYTES)
    except (OSError, EOFError, zlib.error):
        return []
    lines = head.decode("utf-8", errors="replace").lstrip("\ufeff").splitlines()
    # the last line may be cut by the byte limit
    return lines[:-1] if len(head) == _SNIFF_BYTES and len(lines) > 1 else lines


def _check_dialect(path: Path) -> None:
    """Reject a CSV file written with another separator or decimal commas, in one line.

    A spreadsheet in a comma-decimal locale writes ``condition;slip_ratio;…`` and
    ``0,24``: pandas then reads one column named after the whole header line (or
    rows with more fields than the header), and the message that follows would
    name that column instead of the cause.

    Raises
    ------
    DataError
        The header holds more semicolons or tabs than commas, or a data row among
        the first few has more fields than the header and a decimal comma.
    """
    lines = _sniff_lines(path)
    if not lines:
        return
    header = lines[0]
    for sep, name in _SEPARATORS.items():
        if header.count(sep) > header.count(","):
            raise DataError(f"{path}: looks {name}-separated (header {importing.preview(header)}); {_COMMA_FIX}")
    try:
        rows = list(csv.reader(lines[: _SNIFF_ROWS + 1]))
    except csv.Error:
        return
    if not rows:
        return
    width = len(rows[0])
    for number, (line, row) in enumerate(zip(lines[1:], rows[1:]), start=1):
        if len(row) > width and _DECIMAL_COMMA.search(line):
            raise DataError(f"{path}: data row {number} has {len(row)} fields for {width} columns: decimal commas?; {_COMMA_FIX}")


def _read_csv(path: Path, **kwargs: object) -> pd.DataFrame:
    """``pandas.read_csv`` with every parser failure as one DataError line naming the file."""
    _check_dialect(path)
    try:
        return pd.read_csv(path, **kwargs)
    except pd.errors.EmptyDataError:
        raise DataError(f"{path}: empty file; expected a CSV header line and data rows") from None
    except _FILE_ERRORS as exc:
        raise DataError(f"{path}: unreadable CSV ({_one_line(exc)})") from None


def read_csv_table(path: str | os.PathLike, required: Iterable[str], *, hint: str = "", min_rows: int = 0) -> pd.DataFrame:
    """Read a CSV file that must exist and carry the ``required`` columns.

    Parameters
    ----------
    path : path-like
        The file (``.gz`` and the other compressions pandas infers are read directly).
    required : iterable of str
        Columns that must be present.
    hint : str, keyword-only
        Appended to the message when the file does not exist.
    min_rows : int, keyword-only
        Fewest data rows accepted (a header-only file has 0).

    Raises
    ------
    DataError
        One line naming the file: missing (with ``hint`` appended), empty,
        unreadable, short of columns or of rows.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file{'; ' + hint if hint else ''}")
    frame = _read_csv(path)
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise DataError(f"{path}: missing columns {missing}")
    if len(frame) < min_rows:
        raise DataError(f"{path}: {len(frame)} data rows, expected at least {min_rows} (a header without data?)")
    return frame


# ------------------------------------------------------------------ long CSV import
_SIGNAL_COLUMNS: tuple[str, ...] = ("condition", "position", "response", "angle_deg", "value")

# Rows per parsed chunk: large enough that pandas' per-call overhead vanishes,
# small enough that a chunk and its index temporaries (≈ 15 MB) stay well below
# the final array of a long file (peak ≈ 1.5× the final array on 124 MB of CSV).
_CHUNK_ROWS = 1 << 17

# Files from this size on show a progress bar by default.
_PROGRESS_MIN_BYTES = 32 << 20

# A number with a decimal comma as a comma-separated parser splits it: "1187,3".
_DECIMAL_COMMA = re.compile(r"(?<![\w.])-?\d+,\d+")
_DECIMAL_NUMBER = re.compile(r"[-+]?\d*,\d+(?:[eE][-+]?\d+)?")

_POSITION_CODE = {p: i for i, p in enumerate(POSITIONS)}
_RESPONSE_CODE = {r: i for i, r in enumerate(RESPONSES)}


def _numeric(column: pd.Series, path: Path, name: str, first_row: int) -> np.ndarray:
    """A chunk's column as finite float64, or a DataError naming the first bad data row."""
    if column.dtype.kind in "fiu":
        numbers = column.to_numpy(dtype=float)
    else:
        numbers = pd.to_numeric(column, errors="coerce").to_numpy(dtype=float, na_value=np.nan)
    bad = ~np.isfinite(numbers)
    if bad.any():
        at = int(np.flatnonzero(bad)[0])
        row = first_row + at + 1
        raw = column.iloc[at]
        if isinstance(raw, str) and _DECIMAL_NUMBER.fullmatch(raw.strip()):
            raise DataError(f"{path}: column {name!r} is {importing.preview(raw)} at data row {row}, a decimal comma; {_COMMA_FIX}")
        raise DataError(f"{path}: column {name!r} has a missing or non-numeric value at data row {row}")
    return numbers


def _codes(column: pd.Series, vocab: Mapping[str, int], path: Path, name: str, first_row: int) -> np.ndarray:
    """Vocabulary indices of a categorical chunk column; DataError for unknown or missing names."""
    if not isinstance(column.dtype, pd.CategoricalDtype):
        column = column.astype("category")
    codes = column.cat.codes.to_numpy()
    if (codes < 0).any():
        row = first_row + int(np.flatnonzero(codes < 0)[0]) + 1
        raise DataError(f"{path}: column {name!r} has a missing value at data row {row}")
    categories = [str(c) for c in column.cat.categories]
    lookup = np.array([vocab.get(c, -1) for c in categories], dtype=np.intp)
    unknown = sorted(c for c, code in zip(categories, lookup) if code < 0)
    if unknown:
        raise DataError(f"{path}: unknown {name} names {importing.preview(unknown)}; valid: {list(vocab)}")
    return lookup[codes]


class _GridBuilder:
    """Scatters the rows of a long CSV, chunk by chunk, into one dense array.

    The array is ``[condition, channel slot, angle slot]``: channels and angles
    get slots in the order they first appear and are sorted once at the end, so
    a file in any row order is read in one pass, in time linear in its rows, and
    in memory about the final array plus one byte per cell (the seen mask) plus
    one chunk.  Every row is checked as it is placed: unknown condition, a cell
    already filled (duplicate).
    """

    def __init__(self, keys: pd.Index, signals_csv: Path, conditions_csv: Path) -> None:
        self.keys = keys
        self.signals_csv = signals_csv
        self.conditions_csv = conditions_csv
        n = len(keys)
        self.slot_of = np.full((len(POSITIONS), len(RESPONSES)), -1, dtype=np.intp)
        self.slots: list[tuple[int, int]] = []
        self.angles = np.empty(0)
        self.angle_index = pd.Index(self.angles)
        self.values = np.empty((n, 0, 0))
        self.seen = np.zeros((n, 0, 0), dtype=bool)
        self.n_seen = 0
        self.rows = 0
        self.has_rows = np.zeros(n, dtype=bool)

    # ---------------------------------------------------------------- per chunk
    def add(self, chunk: pd.DataFrame) -> None:
        """Place one parsed chunk (columns of :data:`_SIGNAL_COLUMNS`)."""
        path, first = self.signals_csv, self.rows
        raw = chunk["condition"]
        if raw.isna().any():
            row = first + int(np.flatnonzero(raw.isna().to_numpy())[0]) + 1
            raise DataError(f"{path}: column 'condition' has a missing value at data row {row}")
        ci = self.keys.get_indexer(raw)
        if (ci < 0).any():
            raise DataError(f"{path}: condition {_fmt(raw.iloc[int(np.flatnonzero(ci < 0)[0])])} is not in {self.conditions_csv}")
        angle = _numeric(chunk["angle_deg"], path, "angle_deg", first)
        value = _numeric(chunk["value"], path, "value", first)
        pi = _codes(chunk["position"], _POSITION_CODE, path, "position", first)
        ri = _codes(chunk["response"], _RESPONSE_CODE, path, "response", first)
        slot = self._slots(pi, ri)
        ki = self._angle_slots(angle)
        self._grow()
        _, n_slots, n_angles = self.values.shape
        flat = (ci * n_slots + slot) * n_angles + ki
        seen = self.seen.reshape(-1)
        before = seen[flat]
        seen[flat] = True
        n_seen = int(np.count_nonzero(seen))
        if before.any() or n_seen != self.n_seen + len(flat):
            self._raise_duplicate(chunk, flat, before)
        self.n_seen = n_seen
        self.values.reshape(-1)[flat] = value
        self.has_rows[ci] = True
        self.rows += len(flat)

    def _slots(self, pi: np.ndarray, ri: np.ndarray) -> np.ndarray:
        slot = self.slot_of[pi, ri]
        if (slot < 0).any():
            for code in np.unique(pi[slot < 0] * len(RESPONSES) + ri[slot < 0]):
                self.slot_of[divmod(int(code), len(RESPONSES))] = len(self.slots)
                self.slots.append(divmod(int(code), len(RESPONSES)))
            slot = self.slot_of[pi, ri]
        return slot

    def _angle_slots(self, angle: np.ndarray) -> np.ndarray:
        ki = self.angle_index.get_indexer(angle)
        if (ki < 0).any():
            self.angles = np.concatenate([self.angles, pd.unique(angle[ki < 0])])
            self.angle_index = pd.Index(self.angles)
            ki = self.angle_index.get_indexer(angle)
        return ki

    def _grow(self) -> None:
        """Make room for new channel or angle slots (1.5× on an axis that grows again: amortised linear)."""
        n, cap_s, cap_k = self.values.shape
        need_s, need_k = len(self.slots), len(self.angles)
        if need_s <= cap_s and need_k <= cap_k:
            return
        new_s = cap_s if need_s <= cap_s else (need_s if cap_s == 0 else max(need_s, cap_s * 3 // 2))
        new_k = cap_k if need_k <= cap_k else (need_k if cap_k == 0 else max(need_k, cap_k * 3 // 2))
        values = np.empty((n, new_s, new_k))
        seen = np.zeros((n, new_s, new_k), dtype=bool)
        values[:, :cap_s, :cap_k] = self.values
        seen[:, :cap_s, :cap_k] = self.seen
        self.values, self.seen = values, seen

    def _raise_duplicate(self, chunk: pd.DataFrame, flat: np.ndarray, before: np.ndarray) -> None:
        dup = before | pd.Series(flat).duplicated().to_numpy()
        row = chunk.iloc[int(np.flatnonzero(dup)[0])]
        raise DataError(
            f"{self.signals_csv}: duplicate row for condition {_fmt(row['condition'])}, {row['position']} {row['response']} at {_fmt(row['angle_deg'])}°"
        )

    # ------------------------------------------------------------------ the end
    def finish(self, normalise: bool) -> tuple[np.ndarray, tuple[str, ...], tuple[str, ...], np.ndarray]:
        """The dense signals, in vocabulary and angle order.

        Parameters
        ----------
        normalise : bool
            Map angles above 180° to (−180, 180] (:func:`importing.normalise_angles`).

        Returns
        -------
        values : ndarray, shape (n_conditions, n_positions, n_responses, n_samples)
        positions, responses : tuple of str
        angle_deg : ndarray, shape (n_samples,), increasing
        """
        if self.rows == 0:
            raise DataError(f"{self.signals_csv}: a header but no data rows; expected one row per condition, position, response and angle")
        silent = np.flatnonzero(~self.has_rows)
        if silent.size:
            raise DataError(f"{self.conditions_csv}: condition {_fmt(self.keys[silent[0]])} has no rows in {self.signals_csv}")
        used_p = sorted({p for p, _ in self.slots})
        used_r = sorted({r for _, r in self.slots})
        n, n_s, n_k = len(self.keys), len(self.slots), len(self.angles)
        # The file is complete when every slot of every condition has every angle and
        # every channel of the product of positions and responses has a slot.
        if self.n_seen != n * n_s * n_k or n_s != len(used_p) * len(used_r):
            self._raise_incomplete(used_p, used_r)
        self.seen = np.zeros((0, 0, 0), dtype=bool)  # free the mask before any copy below
        angle_deg = importing.normalise_angles(self.angles, self.signals_csv) if normalise else self.angles
        order_k = np.argsort(angle_deg, kind="stable")
        order_s = np.array([self.slot_of[p, r] for p in used_p for r in used_r], dtype=np.intp)
        values = self._reorder(order_s, order_k)
        positions = tuple(POSITIONS[p] for p in used_p)
        responses = tuple(RESPONSES[r] for r in used_r)
        return values.reshape(n, len(positions), len(responses), n_k), positions, responses, angle_deg[order_k]

    def _raise_incomplete(self, used_p: list[int], used_r: list[int]) -> None:
        """Name the first channel, in condition and vocabulary order, off the grid most channels share.

        The union of the file's angles is no grid: a condition exported with its
        angles rounded differently doubles it.  The reference is the set of angles
        most (condition, channel) pairs carry, and the message says how the first
        pair that differs from it differs (missing rows, a few angles missing,
        angles shifted by how much and where).
        """
        path = self.signals_csv
        n, n_s, n_k = len(self.keys), len(self.slots), len(self.angles)
        n_channels = f"{len(used_p)} positions × {len(used_r)} responses"
        order_k = np.argsort(self.angles, kind="stable")
        seen = self.seen[:, :n_s, :n_k][:, :, order_k]  # angles ascending
        angles = self.angles[order_k]
        packed = np.packbits(seen.reshape(n * n_s, n_k), axis=1)
        _, first, inverse, counts = np.unique(packed, axis=0, return_index=True, return_inverse=True, return_counts=True)
        inverse = inverse.reshape(n, n_s)
        common = int(np.lexsort((first, -counts))[0])  # the most frequent set of angles, the earliest on a tie
        ref_c, ref_s = divmod(int(first[common]), n_s)
        ref = seen[ref_c, ref_s]
        grid = angles[ref]
        size = f"same {grid.size}-angle grid"
        for c in range(n):
            for p in used_p:
                for r in used_r:
                    channel = f"{POSITIONS[p]} {RESPONSES[r]}"
                    s = int(self.slot_of[p, r])
                    if s < 0 or not seen[c, s].any():
                        who = "no condition has" if s < 0 else f"condition {_fmt(self.keys[c])} has no"
                        raise DataError(
                            f"{path}: {who} rows for {channel}; every condition needs every channel "
                            f"of the file ({n_channels}, the product of the positions and responses present) on the {size}"
                        )
                    if inverse[c, s] == common:
                        continue
                    mask = seen[c, s]
                    whole = bool((inverse[c] == inverse[c, s]).all())  # every channel of the condition on these angles
                    what = f"condition {_fmt(self.keys[c])}'s angles" if whole else f"condition {_fmt(self.keys[c])}'s {channel} angles"
                    other = f"condition {_fmt(self.keys[ref_c])}'s" if whole else f"the other channels' (condition {_fmt(self.keys[ref_c])}'s grid)"
                    if not (mask & ~ref).any():
                        gone = angles[ref & ~mask]
                        more = f" and {gone.size - 1} more" if gone.size > 1 else ""
                        raise DataError(
                            f"{path}: condition {_fmt(self.keys[c])}, {channel} has {int(mask.sum())} of the {grid.size} angles of the grid "
                            f"(missing {float(gone[0])!r}°{more}); every condition needs every channel on the {size}"
                        )
                    mine = angles[mask]
                    if mine.size == grid.size:
                        gap = np.abs(mine - grid)
                        k = int(np.argmax(gap))
                        raise DataError(
                            f"{path}: {what} differ from {other} by up to {_deg(float(gap[k]))}° at angle index {k} of the {grid.size}-angle grid "
                            f"({float(mine[k])!r} against {float(grid[k])!r}); every condition needs every channel on the {size}: "
                            "export the same angle values (same rounding) for every condition"
                        )
                    stray = angles[mask & ~ref]
                    near = float(np.min(np.abs(grid - stray[0]))) if grid.size else float("nan")
                    raise DataError(
                        f"{path}: {what} ({mine.size}) are not {other} {grid.size}: {float(stray[0])!r}° is {_deg(near)}° off the nearest angle of the grid; "
                        f"every condition needs every channel on the {size}"
                    )
        raise DataError(f"{path}: missing channels or angles; every condition needs every channel on the {size}")  # not reached

    def _reorder(self, order_s: np.ndarray, order_k: np.ndarray) -> np.ndarray:
        """Slots into vocabulary order and angles ascending, a block of conditions at a time (no second full array)."""
        values = self.values
        n, cap_s, cap_k = values.shape
        if not (np.array_equal(order_s, np.arange(cap_s)) and np.array_equal(order_k, np.arange(cap_k))):
            if (len(order_s), len(order_k)) != (cap_s, cap_k):
                values = np.ascontiguousarray(values[:, : len(self.slots), : len(self.angles)])
                self.values = values
            block = max(1, _CHUNK_ROWS // max(1, values[0].size))
            for start in range(0, n, block):
                part = values[start : start + block]
                part[...] = part[:, order_s][:, :, order_k]
        self.values = np.empty((0, 0, 0))
        return values


def _deg(value: float) -> str:
    """An angle difference in degrees for a message: 1e-9, 0.0625, 1.41."""
    return f"{value:.3g}".replace("e-0", "e-").replace("e+0", "e+")


def _signal_chunks(path: Path, *, progress: bool | None) -> Iterator[pd.DataFrame]:
    """Parse the signals file in chunks of :data:`_CHUNK_ROWS` rows, with a byte progress bar.

    A ``.gz`` file is decompressed on the fly (the bar follows the compressed
    bytes); other compressions pandas infers are read by pandas itself.
    """
    size = path.stat().st_size
    show = progress if progress is not None else size >= _PROGRESS_MIN_BYTES
    compressed = path.suffix.lower() in {".bz2", ".zip", ".xz", ".zst", ".tar", ".tgz"}
    with open(path, "rb") as raw:
        source: object = path if compressed else gzip.GzipFile(fileobj=raw) if path.suffix.lower() == ".gz" else raw
        with tqdm(total=size, unit="B", unit_scale=True, desc=f"reading {path.name}", file=sys.stderr, disable=not show, leave=False) as bar:
            try:
                reader = pd.read_csv(
                    source,  # type: ignore[call-overload]
                    usecols=list(_SIGNAL_COLUMNS),
                    dtype={"position": "category", "response": "category"},
                    chunksize=_CHUNK_ROWS,
                    compression="infer" if compressed else None,
                )
                with reader:
                    for chunk in reader:
                        bar.update(raw.tell() - bar.n)
                        yield chunk
            except DataError:
                raise
            except pd.errors.EmptyDataError:
                raise DataError(f"{path}: empty file; expected a CSV header line and data rows") from None
            except _FILE_ERRORS as exc:
                raise DataError(f"{path}: unreadable CSV ({_one_line(exc)})") from None


def _read_conditions(path: Path, *, checks: bool) -> pd.DataFrame:
    """The conditions table: known columns only, numeric, unique keys, plausible units."""
    if not path.is_file():
        raise DataError(f"{path}: no such file")
    cond = _read_csv(path)
    importing.check_condition_columns(cond.columns, path)
    missing = [c for c in ("condition", "Fx", "Fy") if c not in cond.columns]
    if missing:
        raise DataError(f"{path}: missing columns {missing}")
    if cond.empty:
        raise DataError(f"{path}: a header but no data rows; expected one row per condition")
    for col in [c for c in cond.columns if c != "condition"]:
        cond[col] = _numeric(cond[col], path, col, 0)
    if cond["condition"].isna().any():
        raise DataError(f"{path}: column 'condition' has a missing value at data row {_first_na_row(cond['condition'])}")
    if cond["condition"].duplicated().any():
        raise DataError(f"{path}: duplicate condition {_fmt(cond.loc[cond['condition'].duplicated(), 'condition'].iloc[0])}")
    if checks:
        importing.check_conditions(cond, path)
        importing.check_force_signs(cond, path)
    return cond


def _first_na_row(column: pd.Series) -> int:
    return int(np.flatnonzero(column.isna().to_numpy())[0]) + 1


def read_long_csv(
    signals_csv: str | os.PathLike,
    conditions_csv: str | os.PathLike,
    *,
    checks: bool = True,
    progress: bool | None = None,
) -> Signals:
    """Import external FE or rig data in the long format (docs/data-format.md).

    One pass over the signals file, in time linear in its rows and memory about
    the final array (plus one byte per cell and one parsed chunk).

    Parameters
    ----------
    signals_csv, conditions_csv : path-like
        The two tables (a ``.gz`` signals file is read directly).
    checks : bool, keyword-only
        Unit and convention checks (:mod:`placement.importing`): load in kN,
        pressure in kPa, slip in per cent, angles in radians or on [0, 360),
        accelerations in g, strains in per cent, displacements in mm, force
        signs.  False skips them (the structure is always checked).
    progress : bool or None, keyword-only
        Progress bar on stderr; None shows it for files of 32 MiB and more.

    Warns
    -----
    importing.RatedValueWarning
        A condition column is missing: every condition takes the rated value.
    importing.AngleShiftWarning, importing.ZeroChannelWarning, importing.PressureUnitWarning
        See :mod:`placement.importing`.

    Raises
    ------
    DataError
        One line naming the file and the problem: missing, empty or unreadable
        files, a file separated by semicolons or tabs or with decimal commas,
        unknown or missing columns, missing channels or angles (naming the
        condition off the grid most channels share, and how it differs),
        duplicate rows, NaN or non-numeric values, unknown positions or
        responses, conditions without signals (or the reverse), and the unit
        and convention mistakes listed in :mod:`placement.importing`.
    """
    signals_csv, conditions_csv = Path(signals_csv), Path(conditions_csv)
    if not signals_csv.is_file():
        raise DataError(f"{signals_csv}: no such file")
    cond = _read_conditions(conditions_csv, checks=checks)
    importing.note_rated_values(cond.columns, conditions_csv)
    header = _read_csv(signals_csv, nrows=0)
    missing = [c for c in _SIGNAL_COLUMNS if c not in header.columns]
    if missing:
        raise DataError(f"{signals_csv}: missing columns {missing}")
    grid = _GridBuilder(pd.Index(cond["condition"]), signals_csv, conditions_csv)
    for chunk in _signal_chunks(signals_csv, progress=progress):
        grid.add(chunk)
    values, positions, responses, angles = grid.finish(normalise=checks)
    conds = list(cond["condition"])
    if checks:
        importing.check_angle_grid(angles, signals_csv)
        speed = cond["speed_kmh"].to_numpy() if "speed_kmh" in cond else np.full(len(conds), RATED_CONDITIONS["speed_kmh"])
        importing.check_signals(values, angles, positions, responses, speed, cond["condition"].to_numpy(), signals_csv)

    conditions = pd.DataFrame({c: cond[c] if c in cond else RATED_CONDITIONS[c] for c in CONDITION_COLUMNS})
    forces = pd.DataFrame({"Fx": cond["Fx"], "Fy": cond["Fy"], "Fz": cond["Fz"] if "Fz" in cond else conditions["load_N"]})
    # Derived quantities: the export's own where given, else what the car knows.  An
    # unknown deflection, rolling radius or contact length (oracles) stays NaN; the
    # spin follows from the wheel speed with the nominal rolling radius, never from a
    # true deflection (placement.features.measurable_geometry, the same rule).
    nan = np.full(len(conds), np.nan)
    given = {c: cond[c].to_numpy(dtype=float) for c in DERIVED_COLUMNS if c in cond}
    derived = pd.DataFrame({c: given.get(c, nan) for c in DERIVED_COLUMNS})
    derived[["spin_rad_s", "liner_radius_m"]] = measurable_geometry(derived, conditions)[["spin_rad_s", "liner_radius_m"]].to_numpy()
    return Signals(
        values=values,
        angle=np.radians(angles),
        conditions=conditions,
        forces=forces,
        derived=derived,
        positions=positions,
        responses=responses,
        meta={"source": "read_long_csv", "signals_csv": str(signals_csv), "conditions_csv": str(conditions_csv)},
    )
