"""The :class:`Signals` container, dataset files, and import of external FE or rig data.

A :class:`Signals` holds, for ``n`` operating conditions, every channel (position ×
response) over one revolution, sampled on a common angle grid ``τ = Ωt`` with the
contact centre at ``τ = 0`` and the entry to the contact patch at ``τ < 0``, plus
the true forces and the per-condition derived quantities (contact half-length,
deflection, wheel spin).  It is what the embedded tire model returns and what a
user's own export is turned into.

Dataset files (``save`` / :func:`load_dataset`) are NumPy ``.npz`` archives read
with ``allow_pickle=False``: plain arrays and one JSON string, nothing executable.

External data (:func:`read_long_csv`) comes in a *long* format that any FE
post-processor or rig logger can write:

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

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np
import pandas as pd

from .errors import DataError
from .names import (
    CONDITION_COLUMNS,
    DERIVED_COLUMNS,
    FORCES,
    POSITIONS,
    RATED_CONDITIONS,
    RESPONSE_UNITS,
    RESPONSES,
)

__all__ = ["Signals", "load_dataset", "read_long_csv", "read_csv_table", "default_file_mode", "FORMAT_VERSION"]

#: Version tag written into dataset files; bumped on an incompatible change.
FORMAT_VERSION = 1

# Unloaded outer radius and liner radius of the embedded 205/55 R16 (PHYSICS.md);
# used only to fill derived quantities an external dataset does not carry.
_R0_M = 0.3165
_RB_M = 0.3035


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
    """

    values: np.ndarray
    angle: np.ndarray
    conditions: pd.DataFrame
    forces: pd.DataFrame
    derived: pd.DataFrame
    positions: tuple[str, ...] = POSITIONS
    responses: tuple[str, ...] = RESPONSES
    meta: dict = field(default_factory=dict)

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


def load_dataset(path: str | os.PathLike) -> Signals:
    """Read a dataset written by :meth:`Signals.save`.

    Raises
    ------
    DataError
        The file is missing, unreadable, not a ``placement`` dataset, or has a
        NaN or infinite signal value.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such dataset file; write one with Signals.save() or import CSV with read_long_csv()")
    try:
        with np.load(path, allow_pickle=False) as archive:
            header = json.loads(str(archive["header"]))
            if header.get("format") != "placement.signals":
                raise DataError(f"{path}: not a placement dataset (no 'placement.signals' header)")
            if header.get("version") != FORMAT_VERSION:
                raise DataError(f"{path}: dataset format version {header.get('version')}, this placement reads {FORMAT_VERSION}")
            values = archive["values"]
            # A NaN sample would silently turn into undefined features downstream; the
            # file is user input, so name where it is (read_long_csv does the same).
            bad = ~np.isfinite(values)
            if values.ndim == 4 and bad.any():
                row, ip, ir, _ = np.argwhere(bad)[0]
                positions, responses = archive["positions"], archive["responses"]
                raise DataError(
                    f"{path}: signal {positions[ip]} {responses[ir]} has a NaN or infinite value at condition row {row} "
                    f"({int(bad.sum())} in all); fill or drop those conditions before Signals.save()"
                )
            return Signals(
                values=values,
                angle=archive["angle"],
                conditions=pd.DataFrame(archive["conditions"], columns=list(CONDITION_COLUMNS)),
                forces=pd.DataFrame(archive["forces"], columns=list(FORCES)),
                derived=pd.DataFrame(archive["derived"], columns=list(DERIVED_COLUMNS)),
                positions=tuple(str(p) for p in archive["positions"]),
                responses=tuple(str(r) for r in archive["responses"]),
                meta=header.get("meta", {}),
            )
    except DataError:
        raise
    except (OSError, ValueError, KeyError) as exc:
        raise DataError(f"{path}: unreadable dataset ({exc.__class__.__name__}: {exc}); write it with Signals.save()") from None


def _fmt(value: object) -> str:
    """A condition key as the user wrote it (numpy scalars without their type)."""
    return str(value.item() if isinstance(value, np.generic) else value)


def read_csv_table(path: str | os.PathLike, required: Iterable[str], *, hint: str = "") -> pd.DataFrame:
    """Read a CSV file that must exist and carry the ``required`` columns.

    Raises
    ------
    DataError
        One line naming the file: missing (with ``hint`` appended), unreadable, or
        short of columns.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file{'; ' + hint if hint else ''}")
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise DataError(f"{path}: unreadable CSV ({exc})") from None
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise DataError(f"{path}: missing columns {missing}")
    return frame


def read_long_csv(signals_csv: str | os.PathLike, conditions_csv: str | os.PathLike) -> Signals:
    """Import external FE or rig data in the long format (see the module docstring).

    Raises
    ------
    DataError
        One line naming the file and the problem: missing columns or channels,
        duplicate rows, NaN or non-numeric values, unknown positions or responses,
        conditions without signals (or the reverse), angle grids that differ.
    """
    sig = read_csv_table(signals_csv, ["condition", "position", "response", "angle_deg", "value"])
    cond = read_csv_table(conditions_csv, ["condition", "Fx", "Fy"])
    for frame, path, cols in (
        (sig, signals_csv, ["angle_deg", "value"]),
        (cond, conditions_csv, [c for c in cond.columns if c != "condition"]),
    ):
        for col in cols:
            numeric = pd.to_numeric(frame[col], errors="coerce")
            bad = numeric.isna() | ~np.isfinite(numeric.to_numpy(dtype=float, na_value=np.nan))
            if bad.any():
                row = int(np.flatnonzero(bad.to_numpy())[0])
                raise DataError(f"{path}: column {col!r} has a missing or non-numeric value at data row {row + 1}")
            frame[col] = numeric.astype(float)
    for col, vocab in (("position", POSITIONS), ("response", RESPONSES)):
        unknown = sorted(set(sig[col].astype(str)) - set(vocab))
        if unknown:
            raise DataError(f"{signals_csv}: unknown {col} names {unknown}; valid: {list(vocab)}")
    sig["position"] = sig["position"].astype(str)
    sig["response"] = sig["response"].astype(str)
    key = ["condition", "position", "response", "angle_deg"]
    dup = sig.duplicated(key)
    if dup.any():
        row = sig.loc[dup].iloc[0]
        raise DataError(
            f"{signals_csv}: duplicate row for condition {_fmt(row['condition'])}, {row['position']} {row['response']} at {row['angle_deg']}°"
        )
    if cond["condition"].duplicated().any():
        raise DataError(f"{conditions_csv}: duplicate condition {_fmt(cond.loc[cond['condition'].duplicated(), 'condition'].iloc[0])}")
    known = set(cond["condition"])
    orphans = sorted(set(sig["condition"]) - known, key=str)
    if orphans:
        raise DataError(f"{signals_csv}: condition {_fmt(orphans[0])} is not in {conditions_csv}")
    silent = [c for c in cond["condition"] if c not in set(sig["condition"])]
    if silent:
        raise DataError(f"{conditions_csv}: condition {_fmt(silent[0])} has no rows in {signals_csv}")

    positions = tuple(p for p in POSITIONS if p in set(sig["position"]))
    responses = tuple(r for r in RESPONSES if r in set(sig["response"]))
    angles = np.sort(sig["angle_deg"].unique())
    conds = list(cond["condition"])
    expected = len(conds) * len(positions) * len(responses) * len(angles)
    if len(sig) != expected:
        counts = sig.groupby(["condition", "position", "response"]).size()
        full = pd.MultiIndex.from_product([conds, positions, responses], names=["condition", "position", "response"])
        counts = counts.reindex(full, fill_value=0)
        gap = counts[counts != len(angles)].index[0]
        raise DataError(
            f"{signals_csv}: missing channel or angles for condition {_fmt(gap[0])}, {gap[1]} {gap[2]} "
            f"(every condition needs every channel on the same {len(angles)}-angle grid)"
        )
    ci = pd.Index(conds).get_indexer(sig["condition"])
    pi = pd.Index(positions).get_indexer(sig["position"])
    ri = pd.Index(responses).get_indexer(sig["response"])
    ki = np.searchsorted(angles, sig["angle_deg"].to_numpy())
    values = np.empty((len(conds), len(positions), len(responses), len(angles)))
    values[ci, pi, ri, ki] = sig["value"].to_numpy()

    conditions = pd.DataFrame({c: cond[c] if c in cond else RATED_CONDITIONS[c] for c in CONDITION_COLUMNS})
    forces = pd.DataFrame({"Fx": cond["Fx"], "Fy": cond["Fy"], "Fz": cond["Fz"] if "Fz" in cond else conditions["load_N"]})
    # Derived quantities: the export's own where given, else what the car knows.  An
    # unknown deflection, rolling radius or contact length (oracles) stays NaN; the
    # spin follows from the wheel speed with the nominal rolling radius, never from a
    # true deflection (placement.features.measurable_geometry, the same rule).
    nan = np.full(len(conds), np.nan)
    given = {c: cond[c].to_numpy(dtype=float) for c in DERIVED_COLUMNS if c in cond}
    derived = pd.DataFrame({c: given.get(c, nan) for c in DERIVED_COLUMNS})
    from .features import measurable_geometry  # local: keeps this module free of scipy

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
