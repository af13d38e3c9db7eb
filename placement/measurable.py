"""What a car knows of its wheel's geometry: spin and liner radius per condition.

The one rule every feature and import uses (DESIGN.md, "What the estimator may
know"): the spin a wheel-speed sensor measures, else ``V (1 + κ) / R_e`` with
the nominal rolling radius, and the nominal liner radius where none is given;
never a true deflection.  It needs numpy and pandas only, so that an import of
an FE export does not load scipy.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .errors import DataError
from .names import NOMINAL_LINER_RADIUS_M, NOMINAL_ROLLING_RADIUS_M

__all__ = ["measurable_geometry"]


def measurable_geometry(derived: pd.DataFrame, conditions: pd.DataFrame) -> pd.DataFrame:
    """Spin and liner radius per condition, from what a car measures or knows.

    Parameters
    ----------
    derived : DataFrame
        :attr:`placement.data.Signals.derived`; only ``spin_rad_s`` (a wheel-speed
        sensor measures Ω) and ``liner_radius_m`` (nominal geometry) are read,
        either may be absent or NaN.
    conditions : DataFrame
        The operating conditions, same rows; ``speed_kmh`` and ``slip_ratio`` give
        Ω where ``spin_rad_s`` is unknown.

    Returns
    -------
    DataFrame, columns ``spin_rad_s`` (rad/s), ``liner_radius_m`` (m)
        Where the spin is unknown it is ``V (1 + κ) / R_e`` with the nominal rolling
        radius :data:`~placement.names.NOMINAL_ROLLING_RADIUS_M` (an FE or rig
        export's wheel speed includes the slip), never a true deflection; where the
        liner radius is unknown, :data:`~placement.names.NOMINAL_LINER_RADIUS_M`.
        NaN spin only where speed or slip ratio is unknown too.
    """
    n = len(conditions)
    if len(derived) != n:
        raise DataError(f"measurable_geometry: derived has {len(derived)} rows for {n} conditions")

    def column(frame: pd.DataFrame, name: str) -> np.ndarray:
        if name not in frame.columns:
            return np.full(n, np.nan)
        return frame[name].to_numpy(dtype=np.float64, na_value=np.nan)

    spin = column(derived, "spin_rad_s")
    from_speed = column(conditions, "speed_kmh") / 3.6 * (1.0 + column(conditions, "slip_ratio")) / NOMINAL_ROLLING_RADIUS_M
    spin = np.where(np.isfinite(spin), spin, from_speed)
    radius = column(derived, "liner_radius_m")
    radius = np.where(np.isfinite(radius) & (radius > 0), radius, NOMINAL_LINER_RADIUS_M)
    return pd.DataFrame({"spin_rad_s": spin, "liner_radius_m": radius})
