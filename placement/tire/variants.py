"""Tire variants of one production line: tolerances on the embedded model's parameters.

Moved here from :mod:`placement.robustness` (which re-exports these names) so that
the tire package, a bottom floor, owns every way of drawing another tire of the
line; :mod:`placement.tire.line` builds the per-condition tire line on top of it.

:class:`Tolerance`
    One relative tolerance, uniform or normal.
:data:`DEFAULT_SPREAD`
    The default tolerances of ``robustness.spread`` (study file).
:func:`draw_variants`, :func:`variant_model`, :func:`variant_signals`
    Whole-tire variants for the transfer error of :mod:`placement.robustness`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..errors import ConfigError

__all__ = ["Tolerance", "DEFAULT_SPREAD", "CONDITION_KEYS", "draw_variants", "variant_model", "variant_signals"]


@dataclass(frozen=True)
class Tolerance:
    """Tire-to-tire tolerance of one parameter, as a relative deviation from nominal.

    Parameters
    ----------
    distribution : {"uniform", "normal"}
    low, high : float
        Uniform bounds of the deviation (−0.05, 0.05 = ±5 %).
    sd : float
        Standard deviation of a normal deviation (0.03 = 3 %).
    """

    distribution: str = "uniform"
    low: float = 0.0
    high: float = 0.0
    sd: float = 0.0

    def draw(self, rng: np.random.Generator) -> float:
        """One relative deviation (dimensionless)."""
        if self.distribution == "normal":
            return float(rng.normal(0.0, self.sd)) if self.sd > 0 else 0.0
        return float(rng.uniform(self.low, self.high)) if self.high > self.low else float(self.low)

    def extremes(self) -> tuple[float, float]:
        """The range a deviation may take in practice (normal: ±4 sd)."""
        if self.distribution == "normal":
            return -4.0 * self.sd, 4.0 * self.sd
        return self.low, self.high


#: Default tolerances (relative deviations), tire to tire within one production line and
#: over its service life.  Stiffness and contact length ±5 % (typical uniformity
#: tolerances of passenger tires), the belt and sidewall parameters the model only assumes
#: ±10 %, tread wear up to 1 % of the outer radius (3.2 mm of the ≈ 8 mm tread), and an
#: inflation drift of up to 5 % below the stated pressure (a month without a top-up).
DEFAULT_SPREAD: dict[str, Tolerance] = {
    "radial_stiffness_N_per_m": Tolerance("uniform", -0.05, 0.05),
    "contact_length_m": Tolerance("uniform", -0.05, 0.05),
    "slip_stiffness_N": Tolerance("uniform", -0.05, 0.05),
    "cornering_stiffness_N_per_rad": Tolerance("uniform", -0.05, 0.05),
    "belt_bending_stiffness_Nm2": Tolerance("uniform", -0.10, 0.10),
    "sidewall_bulge_gain": Tolerance("uniform", -0.10, 0.10),
    "relaxation_length_m": Tolerance("uniform", -0.10, 0.10),
    "outer_radius_m": Tolerance("uniform", -0.01, 0.0),
    "pressure_MPa": Tolerance("uniform", -0.05, 0.0),
}

#: Spread keys that shift the operating conditions rather than the tire.
CONDITION_KEYS: tuple[str, ...] = ("pressure_MPa",)



def draw_variants(spread: Mapping[str, Tolerance], n: int, seed: int) -> list[dict[str, float]]:
    """``n`` sets of relative deviations, one per variant, from the ``tire_variants`` stream.

    Keys are drawn in sorted order, so adding a key changes the draws of the keys
    after it only.
    """
    rng = np.random.default_rng(np.random.SeedSequence(int(seed)))
    return [{k: spread[k].draw(rng) for k in sorted(spread)} for _ in range(int(n))]


def variant_model(deviations: Mapping[str, float], base: Any = None) -> Any:
    """The nominal :class:`~placement.tire.TireModel` with its parameters scaled by ``1 + deviation``.

    Keys of :data:`CONDITION_KEYS` are ignored here (they shift the conditions).

    Raises
    ------
    ConfigError
        A key that is not a float field of the model, or a variant the model refuses.
    """
    from .model import TireModel

    base = base if base is not None else TireModel()
    names = {f.name for f in dataclasses.fields(base) if f.type in ("float", float)}
    changes = {}
    for k, d in deviations.items():
        if k in CONDITION_KEYS:
            continue
        if k not in names:
            raise ConfigError(f"robustness.spread: {k!r} is not a TireModel parameter; choose from {sorted(names) + list(CONDITION_KEYS)}")
        changes[k] = float(getattr(base, k)) * (1.0 + float(d))
    try:
        return dataclasses.replace(base, **changes)
    except (ValueError, ConfigError) as exc:
        raise ConfigError(f"robustness.spread: a variant the tire model refuses ({str(exc).splitlines()[0]}); narrow the tolerance") from None


def variant_signals(signals: Any, rows: np.ndarray, deviations: Mapping[str, float], *, model: Any = None) -> Any:
    """``signals`` with the conditions ``rows`` simulated again on a variant tire.

    The other rows are kept as they are (the estimator's pool); the variant rows
    keep the nominal liner radius (what the car knows of its tire) and take the
    variant's true spin (a wheel-speed sensor measures it), forces and geometry.
    """
    tire = variant_model(deviations, model)
    conditions = signals.conditions.iloc[rows].reset_index(drop=True).copy()
    for k in CONDITION_KEYS:
        if k in deviations and k in conditions.columns:
            conditions[k] = conditions[k].to_numpy(dtype=float) * (1.0 + float(deviations[k]))
    sim = tire.simulate(conditions, n_samples=signals.n_samples, dtype=signals.values.dtype)
    values = np.array(signals.values, copy=True)
    values[rows] = sim.values
    forces = signals.forces.copy()
    forces.iloc[rows, :] = sim.forces.loc[:, list(forces.columns)].to_numpy()
    derived = signals.derived.copy()
    known = derived["liner_radius_m"].to_numpy(copy=True) if "liner_radius_m" in derived.columns else None
    derived.iloc[rows, :] = sim.derived.loc[:, list(derived.columns)].to_numpy()
    if known is not None:
        derived["liner_radius_m"] = known
    cond = signals.conditions.copy()
    cond.iloc[rows, :] = conditions.loc[:, list(cond.columns)].to_numpy()
    return dataclasses.replace(signals, values=values, forces=forces, derived=derived, conditions=cond)
