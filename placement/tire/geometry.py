"""Geometry of the embedded 205/55 R16 and validation of operating conditions.

Frames and signs (used by every module of :mod:`placement.tire`)
----------------------------------------------------------------
*Wheel frame* (ISO 8855 orientation, translating with the hub, not rotating):
``x`` forward, ``y`` to the left (toward the ``_l`` positions), ``z`` up.  The
contact centre is straight below the hub.  The tire rolls forward, so a liner
point travels backward through the contact patch.

*Angle* ``τ``: the angle a material point would have on the undeformed, rigidly
rotating tire, measured from the contact centre, increasing with time
(``τ = Ωt``); the entry to the patch is at ``τ < 0``.  The undeformed position of
a point at radius ``r`` is ``r·(−sin τ, −cos τ)`` in ``(x, z)``.

*Local response axes* of a liner point (right-handed):

1. radial, pointing from the liner toward the wheel axis (into the air cavity at
   the crown).  With this sign the centripetal acceleration reads ``+Ω²R``, as the
   paper's signals and the intelligent-tire literature show it, and ``U1`` is the
   inward deflection (``U1 = δ`` at the contact centre of the crown).
2. circumferential, tangent to the liner, pointing *against* the point's travel:
   forward (``+x``, the direction of a driving ``Fx``) at the contact centre.
3. lateral, ``+y``: toward the left (``_l``) side.  A positive slip angle gives a
   lateral force toward ``+y``.

All responses are those of the liner point the sensor is bonded to (on the
belt, ``bending_offset_m`` inside the belt's neutral line; :mod:`.responses`).
Accelerations are that point's inertial acceleration projected on the axes of
the *deformed* liner (the tangent of the point's path), because a glued sensor
turns with the surface it sits on.  Displacements ``U*`` are the difference
between the same point's deformed and undeformed rigidly rotating position,
projected on the undeformed axes at ``τ``.

Transverse positions
--------------------
Each position is a point of the inner liner's meridian.  ``fraction`` is its
place along the carcass from the bead toward the crown as PHYSICS.md gives it;
``radius_m`` and ``half_width_m`` place it in the meridian of a 205/55 R16 on a
6.5J rim (bead seat 203.2 mm, section height 112.75 mm, section width 205 mm,
liner about 13 mm inside the tread surface and 5 mm inside the sidewall surface;
read off the paper's Figure 3 cross-section, accurate to a few mm).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pandas as pd

from ..errors import DataError
from ..names import CONDITION_COLUMNS, POSITIONS, RATED_CONDITIONS, SIDE

__all__ = [
    "PositionGeometry",
    "POSITION_GEOMETRY",
    "CONDITION_LIMITS",
    "as_conditions",
    "angle_grid",
]


@dataclass(frozen=True)
class PositionGeometry:
    """Where one transverse position sits and how it follows the belt.

    Attributes
    ----------
    name : str
        Position name (``names.POSITIONS``).
    side : int
        −1 left, 0 crown, +1 right.
    fraction : float
        Place along the carcass from bead (0) to crown (1), PHYSICS.md.
    radius_m : float
        Undeformed liner radius from the wheel axis, m.
    half_width_m : float
        Undeformed lateral distance from the mid-plane, m.
    blend : float
        Share of the belt edge's radial, circumferential and lateral motion the
        point follows (0 rim, 1 belt).  The sidewall is an inextensible meridian
        between bead and belt edge that shortens uniformly, so the share is the
        point's place between the bead clamp (fraction 0.05) and the belt edge
        (fraction 0.90).
    bulge : float
        Meridional shape of the sidewall bulge at the point, ``sin(π·blend)`` on the
        free sidewall, 0 on the belt.
    bending_offset_m : float
        Distance from the liner surface to the neutral surface of the structure
        it is bonded to (belt package at crown and shoulders, carcass ply in the
        sidewall), m; the lever of bending strain, and on the belt the offset of
        the sensor's material point from the belt's neutral line (whose
        undeformed radius is ``radius_m + bending_offset_m``).
    """

    name: str
    side: int
    fraction: float
    radius_m: float
    half_width_m: float
    blend: float
    bulge: float
    bending_offset_m: float


def _position(name: str, fraction: float, radius_m: float, half_width_m: float, bending_offset_m: float) -> PositionGeometry:
    bead, edge = 0.05, 0.90
    blend = float(np.clip((fraction - bead) / (edge - bead), 0.0, 1.0))
    bulge = float(np.sin(np.pi * blend)) if blend < 1.0 else 0.0
    return PositionGeometry(name, SIDE[name], fraction, radius_m, half_width_m, blend, bulge, bending_offset_m)


#: The 7 liner positions, left to right (see the module docstring for sources).
POSITION_GEOMETRY: tuple[PositionGeometry, ...] = tuple(
    _position(name, *spec)
    for name, spec in (
        ("rim_l", (0.15, 0.230, 0.083, 0.0030)),
        ("sidewall_l", (0.55, 0.262, 0.095, 0.0015)),
        ("shoulder_l", (0.95, 0.298, 0.066, 0.0050)),
        ("crown", (1.00, 0.3035, 0.000, 0.0040)),
        ("shoulder_r", (0.95, 0.298, 0.066, 0.0050)),
        ("sidewall_r", (0.55, 0.262, 0.095, 0.0015)),
        ("rim_r", (0.15, 0.230, 0.083, 0.0030)),
    )
)
assert tuple(p.name for p in POSITION_GEOMETRY) == POSITIONS

#: Accepted range of each condition column: (low, high, low inclusive, high inclusive).
#: Slip ratio κ > −1 keeps σx = κ/(1+κ) finite; the quasi-static carcass assumption
#: holds well below the standing-wave speed (≈ 250 km/h for a passenger tire).
CONDITION_LIMITS: dict[str, tuple[float, float, bool, bool]] = {
    "slip_ratio": (-0.9, 1.0, True, True),
    "slip_angle_deg": (-30.0, 30.0, True, True),
    "load_N": (0.0, 15000.0, False, True),
    "pressure_MPa": (0.1, 0.5, True, True),
    "speed_kmh": (0.0, 250.0, False, True),
    "friction": (0.0, 2.0, False, True),
}


def _interval(low: float, high: float, low_in: bool, high_in: bool) -> str:
    return f"{'[' if low_in else '('}{low:g}, {high:g}{']' if high_in else ')'}"


def as_conditions(conditions: pd.DataFrame | Mapping[str, object]) -> pd.DataFrame:
    """Validate operating conditions and fill missing columns with the rated values.

    Parameters
    ----------
    conditions : DataFrame or mapping
        Columns (or keys) among ``names.CONDITION_COLUMNS``; values are arrays of
        one common length or scalars (broadcast).  Missing columns take
        ``names.RATED_CONDITIONS``.

    Returns
    -------
    DataFrame, shape (n_conditions, 6)
        float64 columns in ``CONDITION_COLUMNS`` order, index 0 … n−1.  The
        caller's object is not modified.

    Raises
    ------
    DataError
        Unknown column, non-numeric, non-finite or out-of-range value; the
        message names the column and the first bad row.
    """
    if isinstance(conditions, pd.DataFrame):
        items = {str(k): conditions[k].to_numpy() for k in conditions.columns}
    elif isinstance(conditions, Mapping):
        items = {str(k): np.asarray(v) for k, v in conditions.items()}
    else:
        raise DataError(f"conditions: expected a DataFrame or a mapping of columns, got {type(conditions).__name__}")
    unknown = [k for k in items if k not in CONDITION_COLUMNS]
    if unknown:
        raise DataError(f"conditions: unknown column {unknown[0]!r}; valid columns are {list(CONDITION_COLUMNS)}")
    lengths = {k: v.size for k, v in items.items() if v.ndim > 0}
    for k, v in items.items():
        if v.ndim > 1:
            raise DataError(f"conditions.{k}: expected a scalar or a 1-D column, got shape {v.shape}")
    n = max(lengths.values()) if lengths else 1
    bad_len = [k for k, m in lengths.items() if m != n]
    if bad_len:
        raise DataError(f"conditions.{bad_len[0]}: {lengths[bad_len[0]]} rows, other columns have {n}")
    out: dict[str, np.ndarray] = {}
    for col in CONDITION_COLUMNS:
        raw = items.get(col, np.asarray(RATED_CONDITIONS[col]))
        try:
            values = np.broadcast_to(np.asarray(raw, dtype=float), (n,)).copy()
        except (TypeError, ValueError):
            numeric = pd.to_numeric(pd.Series(np.broadcast_to(raw, (n,))), errors="coerce").to_numpy(dtype=float)
            row = int(np.flatnonzero(np.isnan(numeric))[0])
            raise DataError(f"conditions.{col}: row {row} is {np.broadcast_to(raw, (n,))[row]!r}, not a number") from None
        low, high, low_in, high_in = CONDITION_LIMITS[col]
        ok = np.isfinite(values) & ((values >= low) if low_in else (values > low)) & ((values <= high) if high_in else (values < high))
        if not ok.all():
            row = int(np.flatnonzero(~ok)[0])
            raise DataError(f"conditions.{col}: row {row} is {values[row]:g}, must be in {_interval(low, high, low_in, high_in)}")
        out[col] = values
    return pd.DataFrame(out, columns=list(CONDITION_COLUMNS))


def angle_grid(n_samples: int) -> np.ndarray:
    """The angle grid ``τ_k = −π + 2πk/N``, shape (n_samples,), rad."""
    return -np.pi + 2.0 * np.pi * np.arange(n_samples) / n_samples
