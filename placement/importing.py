"""Unit and convention checks of imported FE or rig data (see docs/data-format.md).

:func:`placement.data.read_long_csv` reads the long format and checks its
*structure* (columns, names, gaps, duplicates); this module checks what the
numbers *mean*: the units the column names promise, physical ranges, the angle
grid, and the sign conventions of ``placement``.  A mistake that cannot be a
real tire is a one-line :class:`~placement.errors.DataError` naming the file,
the column and the fix; something that was repaired or may be intended is a
named warning, a subclass of :class:`DataWarning`.

Errors (the import stops)
    unknown conditions column (with the closest valid name); load in kN
    (median ``load_N`` < 100); pressure in kPa (median ``pressure_MPa`` > 10);
    slip in per cent (``|slip_ratio|`` > 1.5); non-physical conditions (load
    <= 0, pressure <= 0, friction <= 0, speed < 0, ``|slip_angle_deg|`` > 90,
    ``Fz`` <= 0); angles outside [-180, 360] or a shift by 360 that collides
    with other angles; an angle grid spanning under 180 deg (radians?); a grid
    with no sample within +-10 deg of the contact centre; a condition whose
    every signal is zero; radial accelerations whose baseline far from the
    contact disagrees with Omega^2 R by more than a factor of 3 (g? outward
    axis?); strains above 1 in magnitude (per cent or micro-strain?);
    displacements above 0.1 m (mm?); forces whose sign disagrees with the slip
    on most conditions with clearly non-zero slip (sign convention?).

Warnings (the import goes on)
    :class:`RatedValueWarning` a conditions column is missing and takes the
    rated value; :class:`AngleShiftWarning` angles in (180, 360] were shifted by
    -360 deg; :class:`ZeroChannelWarning` a channel is zero in every condition;
    :class:`PressureUnitWarning` pressures between 1.5 and 10 "MPa" (bar?).
"""

from __future__ import annotations

import difflib
import os
import reprlib
import warnings
from typing import Iterable

import numpy as np
import pandas as pd

from .errors import DataError, PlacementWarning
from .names import (
    CONDITION_COLUMNS,
    DERIVED_COLUMNS,
    FORCES,
    NOMINAL_LINER_RADIUS_M,
    NOMINAL_ROLLING_RADIUS_M,
    RATED_CONDITIONS,
)

__all__ = [
    "CONDITIONS_TABLE_COLUMNS",
    "DataWarning",
    "RatedValueWarning",
    "AngleShiftWarning",
    "ZeroChannelWarning",
    "PressureUnitWarning",
    "check_condition_columns",
    "note_rated_values",
    "check_conditions",
    "check_force_signs",
    "normalise_angles",
    "check_angle_grid",
    "check_signals",
]

#: Every column a conditions table may carry; anything else is a typo until proven otherwise.
CONDITIONS_TABLE_COLUMNS: tuple[str, ...] = ("condition", *CONDITION_COLUMNS, *FORCES, *DERIVED_COLUMNS)

# Thresholds of the unit heuristics (docs/data-format.md explains each).
_MIN_MEDIAN_LOAD_N = 100.0  # a passenger tire below 100 N median load: the column is in kN
_MAX_MEDIAN_PRESSURE_MPA = 10.0  # above 10 "MPa": the column is in kPa (0.24 MPa = 240 kPa)
_MAX_BAR_LIKE_PRESSURE_MPA = 1.5  # between 1.5 and 10 "MPa": probably bar (2.4 bar = 0.24 MPa)
_MAX_SLIP_RATIO = 1.5  # |κ| above 1.5: per cent
_MAX_SLIP_ANGLE_DEG = 90.0
_PATCH_HALF_WINDOW_DEG = 10.0  # the patch spans about ±14° at rated load; a grid must sample it
_MIN_GRID_SPAN_DEG = 180.0
_RADIAN_SPAN = 2 * np.pi + 1e-6
_FAR_FROM_CONTACT_DEG = 135.0  # where A1 is the plain centripetal baseline Ω²R
_MIN_CHECKED_CENTRIPETAL = 30.0  # m/s²: below it (walking pace) gravity and noise dominate A1
_BASELINE_FACTOR = 3.0
_MAX_STRAIN = 1.0
_MAX_DISPLACEMENT_M = 0.1
_CLEAR_SLIP_RATIO = 0.01
_CLEAR_SLIP_ANGLE_DEG = 0.5
_MIN_SIGN_CONDITIONS = 3


class DataWarning(PlacementWarning):
    """An imported dataset was repaired or looks unusual; the message says what and where."""


class RatedValueWarning(DataWarning):
    """A conditions column is missing and every condition takes its rated value."""


class AngleShiftWarning(DataWarning):
    """Angles above 180° were shifted by −360° so that the contact centre is at 0."""


class ZeroChannelWarning(DataWarning):
    """A channel is exactly zero in every condition (not exported?) and carries no information."""


class PressureUnitWarning(DataWarning):
    """Pressures between 1.5 and 10 in ``pressure_MPa`` look like bar."""


_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 40
_REPR.maxlist = 6


def preview(value: object, limit: int = 40) -> str:
    """``repr(value)`` cut to about ``limit`` characters, for one-line messages.

    A column or channel name read from a file can be the whole header line of a
    file with the wrong separator; a message quotes it through this so that it
    stays one short line.
    """
    if isinstance(value, str):
        return repr(value) if len(value) <= limit else f"{value[:limit]!r}… ({len(value):,} characters)"
    text = _REPR.repr(value)
    if isinstance(value, (list, tuple, set)) and len(value) > _REPR.maxlist:
        text += f" ({len(value):,} items)"
    return text


# ------------------------------------------------------------------ conditions table
def _closest(name: str, valid: Iterable[str]) -> str | None:
    """The valid column a misspelt ``name`` most likely meant (case first, then edit distance)."""
    valid = list(valid)
    by_case = [v for v in valid if v.lower() == name.strip().lower()]
    if by_case:
        return by_case[0]
    close = difflib.get_close_matches(name, valid, n=1, cutoff=0.6)
    if not close:
        lowered = {v.lower(): v for v in valid}
        close = [lowered[c] for c in difflib.get_close_matches(name.lower(), list(lowered), n=1, cutoff=0.6)]
    return close[0] if close else None


def check_condition_columns(columns: Iterable[object], path: str | os.PathLike) -> None:
    """Reject a conditions-table column that ``placement`` does not know.

    A misspelt column (``Load_N``) would otherwise be ignored and its condition
    silently take the rated value.

    Raises
    ------
    DataError
        Names the first unknown column and the closest valid name.
    """
    for column in columns:
        name = str(column)
        if name in CONDITIONS_TABLE_COLUMNS:
            continue
        guess = _closest(name, CONDITIONS_TABLE_COLUMNS)
        hint = f"did you mean {guess}?" if guess else f"valid columns: {', '.join(CONDITIONS_TABLE_COLUMNS)}"
        raise DataError(f"{path}: unknown column {preview(name)}; {hint}")


def note_rated_values(columns: Iterable[object], path: str | os.PathLike) -> list[str]:
    """Warn which operating-condition columns are missing and take their rated value.

    Returns
    -------
    list of str
        The missing columns, in ``names.CONDITION_COLUMNS`` order (empty if none).
    """
    present = {str(c) for c in columns}
    missing = [c for c in CONDITION_COLUMNS if c not in present]
    if missing:
        filled = ", ".join(f"{c} = {RATED_CONDITIONS[c]:g}" for c in missing)
        warnings.warn(f"{path}: no column for {', '.join(missing)}; every condition takes the rated value ({filled})", RatedValueWarning, stacklevel=3)
    return missing


def _first_row(bad: np.ndarray) -> int:
    """1-based data row of the first True."""
    return int(np.flatnonzero(bad)[0]) + 1


def _require(cond: pd.DataFrame, column: str, ok: np.ndarray, rule: str, path: str | os.PathLike) -> None:
    if not ok.all():
        row = _first_row(~ok)
        value = cond[column].to_numpy()[row - 1]
        raise DataError(f"{path}: column {column!r} is {value:g} at data row {row}; {rule}")


def check_conditions(cond: pd.DataFrame, path: str | os.PathLike) -> None:
    """Physical ranges and units of the operating-condition columns present in ``cond``.

    Parameters
    ----------
    cond : DataFrame
        The conditions table as read (numeric columns, one row per condition).
    path : path-like
        The file, for the messages.

    Raises
    ------
    DataError
        A non-physical value (names the row) or a column in the wrong unit.
    """
    col = {c: cond[c].to_numpy(dtype=float) for c in cond.columns if c in (*CONDITION_COLUMNS, "Fz")}
    if "load_N" in col:
        _require(cond, "load_N", col["load_N"] > 0, "the load must be positive, in N", path)
        median = float(np.median(col["load_N"]))
        if median < _MIN_MEDIAN_LOAD_N:
            raise DataError(f"{path}: load_N looks like kN (median {median:g}); give the load in N (multiply by 1000)")
    if "Fz" in col:
        _require(cond, "Fz", col["Fz"] > 0, "Fz is the vertical load, positive, in N", path)
    if "pressure_MPa" in col:
        _require(cond, "pressure_MPa", col["pressure_MPa"] > 0, "the inflation pressure must be positive, in MPa", path)
        median = float(np.median(col["pressure_MPa"]))
        if median > _MAX_MEDIAN_PRESSURE_MPA:
            raise DataError(f"{path}: pressure_MPa looks like kPa (median {median:g}); give MPa (divide by 1000)")
        if median > _MAX_BAR_LIKE_PRESSURE_MPA:
            warnings.warn(f"{path}: pressure_MPa median {median:g} looks like bar (divide by 10 for MPa)", PressureUnitWarning, stacklevel=2)
    if "slip_ratio" in col:
        worst = float(np.max(np.abs(col["slip_ratio"])))
        if worst > _MAX_SLIP_RATIO:
            raise DataError(f"{path}: slip_ratio looks like per cent (|slip_ratio| up to {worst:g}); give a ratio (divide by 100)")
    if "slip_angle_deg" in col:
        _require(cond, "slip_angle_deg", np.abs(col["slip_angle_deg"]) <= _MAX_SLIP_ANGLE_DEG, "a slip angle is within ±90°", path)
    if "speed_kmh" in col:
        _require(cond, "speed_kmh", col["speed_kmh"] >= 0, "the speed must be >= 0 km/h (the rolling direction is fixed, see docs/data-format.md)", path)
    if "friction" in col:
        _require(cond, "friction", col["friction"] > 0, "the friction coefficient must be positive", path)


def _sign_disagreement(slip: np.ndarray, force: np.ndarray, clear: float) -> tuple[int, int]:
    """(disagreeing, counted) among conditions with ``|slip| > clear`` and a non-zero force."""
    counted = (np.abs(slip) > clear) & (force != 0)
    disagree = counted & (np.sign(slip) != np.sign(force))
    return int(disagree.sum()), int(counted.sum())


def check_force_signs(cond: pd.DataFrame, path: str | os.PathLike) -> None:
    """Fx must follow the sign of the slip ratio and Fy that of the slip angle.

    Only conditions whose slip is clearly non-zero (``|κ| > 0.01``, ``|α| > 0.5°``)
    count, and only a majority among at least three of them is an error: near
    zero slip, rolling resistance or ply-steer may legitimately flip a force.

    Raises
    ------
    DataError
        The sign convention of the file is the opposite of ``placement``'s.
    """
    for force, slip, clear, rule in (
        ("Fx", "slip_ratio", _CLEAR_SLIP_RATIO, "positive slip ratio is driving and gives Fx > 0"),
        ("Fy", "slip_angle_deg", _CLEAR_SLIP_ANGLE_DEG, "positive slip angle gives Fy > 0, toward the L side"),
    ):
        if force not in cond or slip not in cond:
            continue
        bad, counted = _sign_disagreement(cond[slip].to_numpy(dtype=float), cond[force].to_numpy(dtype=float), clear)
        if counted >= _MIN_SIGN_CONDITIONS and bad > counted / 2:
            raise DataError(
                f"{path}: {force} has the opposite sign of {slip} on {bad} of {counted} conditions with clear slip; "
                f"{rule} (docs/data-format.md): flip the sign of {force} or {slip}"
            )


# ------------------------------------------------------------------------ angle grid
def normalise_angles(angle_deg: np.ndarray, path: str | os.PathLike) -> np.ndarray:
    """Map a grid given on [0, 360) (or partly above 180°) to (−180, 180].

    Parameters
    ----------
    angle_deg : ndarray, shape (n_samples,)
        The distinct angles of the file, in degrees, any order.

    Returns
    -------
    ndarray, shape (n_samples,)
        The same angles in the same order, those above 180° less 360°.

    Raises
    ------
    DataError
        An angle outside [−180, 360], or a shift that would put two samples on
        the same wheel angle (e.g. both 0 and 360).
    """
    angle_deg = np.asarray(angle_deg, dtype=float)
    outside = (angle_deg < -180.0) | (angle_deg > 360.0)
    if outside.any():
        raise DataError(
            f"{path}: angle_deg {angle_deg[outside][0]:g} is outside [-180, 360]; give one revolution in degrees with the contact centre at 0"
        )
    above = angle_deg > 180.0
    if not above.any():
        return angle_deg
    shifted = np.where(above, angle_deg - 360.0, angle_deg)
    values, counts = np.unique(shifted, return_counts=True)
    if (counts > 1).any():
        clash = float(values[counts > 1][0])
        raise DataError(
            f"{path}: angle_deg has both {clash:g} and {clash + 360:g}, the same wheel angle; drop one of them (the grid covers one revolution once)"
        )
    warnings.warn(
        f"{path}: angle_deg runs to {float(angle_deg.max()):g}; the angles above 180 were shifted by -360 so that the entry is negative (contact centre at 0)",
        AngleShiftWarning,
        stacklevel=2,
    )
    return shifted


def check_angle_grid(angle_deg: np.ndarray, path: str | os.PathLike) -> None:
    """The grid must be in degrees and sample the contact patch.

    Raises
    ------
    DataError
        The grid spans under 180° (radians?), or has no sample within ±10° of the
        contact centre.
    """
    angle_deg = np.asarray(angle_deg, dtype=float)
    span = float(angle_deg.max() - angle_deg.min())
    if span < _MIN_GRID_SPAN_DEG:
        unit = "radians? " if span <= _RADIAN_SPAN else ""
        raise DataError(f"{path}: angle_deg spans only {span:.3g}; {unit}give the wheel angle in degrees over (most of) one revolution")
    if not (np.abs(angle_deg) <= _PATCH_HALF_WINDOW_DEG).any():
        raise DataError(
            f"{path}: no angle_deg within ±{_PATCH_HALF_WINDOW_DEG:g} of 0: the grid misses the contact patch; "
            "put the contact centre at 0 (entry negative) and sample it"
        )


# ------------------------------------------------------------------------ signals
def _check_zero(values: np.ndarray, positions: tuple[str, ...], responses: tuple[str, ...], keys: np.ndarray, path: str | os.PathLike) -> None:
    nonzero = values != 0
    per_condition = nonzero.any(axis=(1, 2, 3))
    if not per_condition.all():
        key = keys[int(np.flatnonzero(~per_condition)[0])]
        raise DataError(f"{path}: every signal of condition {key} is zero; a failed run or export? drop the condition or export its signals")
    zero = ~nonzero.any(axis=(0, 3))
    if zero.any():
        names = [f"{positions[p]} {responses[r]}" for p, r in np.argwhere(zero)]
        warnings.warn(
            f"{path}: {', '.join(names)} {'is' if len(names) == 1 else 'are'} zero in every condition (not exported?); no feature can use it",
            ZeroChannelWarning,
            stacklevel=3,
        )


def _check_baseline(
    values: np.ndarray, angle_deg: np.ndarray, positions: tuple[str, ...], responses: tuple[str, ...], speed_kmh: np.ndarray, path: str | os.PathLike
) -> None:
    if "A1" not in responses:
        return
    far = np.abs(angle_deg) > _FAR_FROM_CONTACT_DEG
    # The nominal geometry the features use; a factor-3 check needs no more than V / R_e.
    omega = np.asarray(speed_kmh, dtype=float) / 3.6 / NOMINAL_ROLLING_RADIUS_M
    expected = omega**2 * NOMINAL_LINER_RADIUS_M
    rows = expected >= _MIN_CHECKED_CENTRIPETAL
    if not far.any() or not rows.any():
        return
    a1 = values[:, :, responses.index("A1")][:, :, far][rows]  # (n_rows, n_positions, n_far); a small copy
    baseline = np.median(a1, axis=2)
    ratio = np.median(baseline / expected[rows, None], axis=0)  # one ratio per position
    off = (ratio > _BASELINE_FACTOR) | (ratio < 1 / _BASELINE_FACTOR)
    if not off.any():
        return
    p = int(np.flatnonzero(off)[0])
    r = float(ratio[p])
    if 1 / 30 < r < 1 / 5:
        fix = "accelerations look like g: give m/s² (multiply by 9.81)"
    elif r < -1 / _BASELINE_FACTOR:
        fix = "axis 1 points outward in this file: placement's radial axis points toward the wheel axis (baseline +Ω²R), flip the sign of A1"
    else:
        fix = "check that A* are in m/s² and speed_kmh in km/h"
    raise DataError(
        f"{path}: {positions[p]} A1 far from the contact (|angle| > {_FAR_FROM_CONTACT_DEG:g}°) is {r:.3g} × Ω²R (expected about 1, "
        f"Ω from speed_kmh and the nominal rolling radius, R the nominal liner radius); {fix}"
    )


def _check_magnitude(values: np.ndarray, positions: tuple[str, ...], responses: tuple[str, ...], path: str | os.PathLike) -> None:
    for prefix, limit, fix in (
        ("LE", _MAX_STRAIN, "per cent or micro-strain? give logarithmic strain (1000 µε = 0.001)"),
        ("U", _MAX_DISPLACEMENT_M, "mm? give metres"),
    ):
        chosen = [i for i, r in enumerate(responses) if r.startswith(prefix)]
        if not chosen:
            continue
        # max and -min of views: no temporary the size of the signals
        peak = np.stack([np.maximum(values[:, :, i].max(axis=(0, 2)), -values[:, :, i].min(axis=(0, 2))) for i in chosen], axis=1)
        over = peak > limit  # (n_positions, n_chosen)
        if over.any():
            p, i = np.argwhere(over)[0]
            raise DataError(
                f"{path}: {positions[p]} {responses[chosen[i]]} reaches {float(peak[p, i]):.4g}, above {limit:g} in magnitude; {fix}"
            )


def check_signals(
    values: np.ndarray,
    angle_deg: np.ndarray,
    positions: tuple[str, ...],
    responses: tuple[str, ...],
    speed_kmh: np.ndarray,
    keys: np.ndarray,
    path: str | os.PathLike,
) -> None:
    """Units and plausibility of the assembled signals.

    Parameters
    ----------
    values : ndarray, shape (n_conditions, n_positions, n_responses, n_samples)
        Signals in the file's units (should be m/s², log strain, m).
    angle_deg : ndarray, shape (n_samples,)
        The (normalised) angle grid in degrees.
    positions, responses : tuple of str
        Names along axes 1 and 2.
    speed_kmh : ndarray, shape (n_conditions,)
        Speed per condition (rated where the file has none), km/h.
    keys : ndarray, shape (n_conditions,)
        The file's condition keys, for the messages.
    path : path-like
        The signals file, for the messages.

    Raises
    ------
    DataError
        A condition with every signal zero; an A1 baseline off Ω²R by more than a
        factor of 3; a strain above 1 or a displacement above 0.1 m.
    """
    _check_zero(values, positions, responses, keys, path)
    _check_magnitude(values, positions, responses, path)
    _check_baseline(values, angle_deg, positions, responses, speed_kmh, path)
