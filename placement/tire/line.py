"""The tire line and the road: each condition on its own tire, with the disturbances one tire leaves out.

:class:`TireLine`
    What differs from tire to tire of one production line and over its service
    life: production scatter (:data:`LINE_SPREAD`), tread wear, inflation (leak,
    gas law, the TPMS reading the estimator is told) and temperature.
    ``TireLine.draw(n, rng)`` gives one tire per condition.
:class:`Disturbances`
    The tread pattern's block impacts, the road texture under the patch, the
    revolution-to-revolution scatter, the sensor's mounting, gain, offset and
    temperature drift; the curves are the mean of ``n_revolutions`` passages.
:func:`simulate_line`
    ``conditions`` → :class:`~placement.data.Signals`, each condition on its own
    tire (:meth:`TireModel.simulate_tires`, vectorised), the disturbances
    applied, the tire labels in ``Signals.tires`` and the draws in
    ``Signals.meta["tire_line"]`` (:func:`line_draws` reads them back).

Every magnitude, its source and what the model leaves out: docs/physics.md.
One :class:`numpy.random.Generator` is passed in; it spawns one child stream
per part (line, pitch, road, scatter, sensor), so switching a disturbance off
leaves every other part's draws unchanged.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
import pandas as pd
import scipy.fft as sfft

from ..data import Signals
from ..errors import ConfigError
from ..names import RESPONSES
from .geometry import POSITION_GEOMETRY, as_conditions
from .model import PER_CONDITION_KEYS, TireModel
from .variants import DEFAULT_SPREAD, Tolerance

__all__ = [
    "LINE_SPREAD",
    "REFERENCE_TEMPERATURE_C",
    "ISO8608_N0",
    "TireLine",
    "Disturbances",
    "simulate_line",
    "line_draws",
    "pitch_sequence",
    "pitch_train",
    "road_profile",
    "revolution_factor",
    "rotation_matrices",
]

#: Reference temperature of the nominal tire, °C (the stated pressure is set cold there).
REFERENCE_TEMPERATURE_C: float = 25.0

#: ISO 8608 reference spatial frequency n0, cycles/m.
ISO8608_N0: float = 0.1

#: Production scatter of the line: :data:`~.variants.DEFAULT_SPREAD` without its wear
#: (``outer_radius_m``) and inflation (``pressure_MPa``) keys, which the line models
#: physically (:class:`TireLine` ``wear`` and ``leak``).
LINE_SPREAD: dict[str, Tolerance] = {k: t for k, t in DEFAULT_SPREAD.items() if k in PER_CONDITION_KEYS and k != "outer_radius_m"}

#: Rubber-dominated share of each stiffness (× the rubber's −1 %/K), docs/physics.md §1.4.
RUBBER_SHARE: dict[str, float] = {
    "slip_stiffness_N": 0.5,
    "cornering_stiffness_N_per_rad": 0.5,
    "belt_bending_stiffness_Nm2": 0.3,
    "radial_stiffness_N_per_m": 0.15,
}

_RESPONSE_INDEX = {r: i for i, r in enumerate(RESPONSES)}
_BLEND = np.array([p.blend for p in POSITION_GEOMETRY])
_Z = np.array([p.bending_offset_m for p in POSITION_GEOMETRY])
_ON_BELT = _BLEND >= 1.0
_V_REF_KMH = 70.0  # speed of the stated pitch-impact amplitude


def _pair(owner: str, name: str, value: Any, low: float = -math.inf, high: float = math.inf) -> tuple[float, float]:
    """A (low, high) range of floats within [low, high], or ConfigError naming the key."""
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"{owner}.{name}: must be a (low, high) pair of numbers, got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and low <= a <= b <= high):
        raise ConfigError(f"{owner}.{name}: must satisfy {low:g} <= low <= high <= {high:g}, got ({a:g}, {b:g})")
    return a, b


def _number(owner: str, name: str, value: Any, *, minimum: float = 0.0, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value):
        raise ConfigError(f"{owner}.{name}: must be a finite number, got {value!r}")
    if value < minimum or (strict and value == minimum):
        raise ConfigError(f"{owner}.{name}: must be {'>' if strict else '>='} {minimum:g}, got {value!r}")
    return float(value)


def _draw(tol: Tolerance, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` relative deviations of one tolerance; always consumes the same draws."""
    if tol.distribution == "normal":
        return rng.normal(0.0, 1.0, n) * tol.sd
    return tol.low + (tol.high - tol.low) * rng.random(n)


# ============================================================== the tire line
@dataclass(frozen=True)
class TireLine:
    """Tires of one production line over their service life, one per condition.

    Parameters
    ----------
    spread : mapping of str to Tolerance
        Production scatter, relative, per parameter of :data:`.model.PER_CONDITION_KEYS`
        (default :data:`LINE_SPREAD`: ±5 % stiffnesses and contact length, ±10 % the
        assumed belt and sidewall parameters).
    wear : (float, float)
        Uniform range of the worn fraction of the usable tread (0 new, 1 at the legal
        minimum), default (0, 1).
    tread_depth_new_mm, tread_depth_min_mm : float
        8 mm new, 1.6 mm legal minimum (EU Directive 89/459/EEC): the outer radius
        loses up to 6.4 mm.
    wear_radial_stiffness : float
        Relative radial stiffness gain at full wear (0.07; 5–10 % measured).
    wear_tread_compliance_share : float
        Share of the brush compliance in the tread blocks when new (0.2, assumed):
        slip and cornering stiffness rise by ``1/(1 − share·w·(1 − d_min/d_new)) − 1``.
    wear_belt_bending : float
        Relative belt bending stiffness change at full wear (−0.032: the tread layer's
        share of EI, 80 % of it worn away).
    temperature_C : (float, float)
        Uniform range of the tire's temperature, °C (10–60).
    reference_temperature_C : float
        Temperature of the nominal tire (25 °C).
    rubber_modulus_per_K : float
        Relative change of the rubber modulus per kelvin (−0.01), applied with
        :data:`RUBBER_SHARE` to the rubber-dominated stiffnesses.
    leak : (float, float)
        Uniform range of the relative inflation loss (−0.05, 0): 1–2 % per month.
    pressure_follows_temperature : bool
        The air follows the gas law from the cold-set pressure (True).
    tpms_error_kPa : float
        Half-width of the uniform TPMS reading error, kPa (7).  The estimator is told
        the reading (``conditions["pressure_MPa"]``); the tire runs at the true pressure.

    Examples
    --------
    >>> import numpy as np
    >>> TireLine().draw(3, np.random.default_rng(0)).shape[0]
    3
    """

    spread: Mapping[str, Tolerance] = field(default_factory=lambda: dict(LINE_SPREAD))
    wear: tuple[float, float] = (0.0, 1.0)
    tread_depth_new_mm: float = 8.0
    tread_depth_min_mm: float = 1.6
    wear_radial_stiffness: float = 0.07
    wear_tread_compliance_share: float = 0.2
    wear_belt_bending: float = -0.032
    temperature_C: tuple[float, float] = (10.0, 60.0)
    reference_temperature_C: float = REFERENCE_TEMPERATURE_C
    rubber_modulus_per_K: float = -0.01
    leak: tuple[float, float] = (-0.05, 0.0)
    pressure_follows_temperature: bool = True
    tpms_error_kPa: float = 7.0

    def __post_init__(self) -> None:
        owner = "TireLine"
        if not isinstance(self.spread, Mapping):
            raise ConfigError(f"{owner}.spread: must map parameter names to Tolerance, got {type(self.spread).__name__}")
        for k, t in self.spread.items():
            if k not in PER_CONDITION_KEYS:
                hint = "use TireLine.leak for inflation" if k == "pressure_MPa" else f"choose from {list(PER_CONDITION_KEYS)}"
                raise ConfigError(f"{owner}.spread.{k}: not a parameter a tire of the line varies; {hint}")
            if not isinstance(t, Tolerance):
                raise ConfigError(f"{owner}.spread.{k}: must be a Tolerance, got {t!r}")
            lo, hi = t.extremes()
            if not (lo > -1.0 and hi < 1.0 and lo <= hi):
                raise ConfigError(f"{owner}.spread.{k}: the deviation must stay within (-1, 1), got {lo:g}..{hi:g}")
        object.__setattr__(self, "spread", dict(self.spread))
        object.__setattr__(self, "wear", _pair(owner, "wear", self.wear, 0.0, 1.0))
        object.__setattr__(self, "temperature_C", _pair(owner, "temperature_C", self.temperature_C, -40.0, 120.0))
        object.__setattr__(self, "leak", _pair(owner, "leak", self.leak, -0.5, 0.5))
        for name in ("tread_depth_new_mm", "tread_depth_min_mm", "tpms_error_kPa", "wear_radial_stiffness", "wear_tread_compliance_share"):
            _number(owner, name, getattr(self, name))
        for name in ("wear_belt_bending", "rubber_modulus_per_K", "reference_temperature_C"):
            _number(owner, name, getattr(self, name), minimum=-math.inf)
        if not self.tread_depth_min_mm <= self.tread_depth_new_mm:
            raise ConfigError(f"{owner}.tread_depth_min_mm: must not exceed tread_depth_new_mm ({self.tread_depth_new_mm:g})")
        if not 0.0 <= self.wear_tread_compliance_share < 1.0:
            raise ConfigError(f"{owner}.wear_tread_compliance_share: must lie in [0, 1), got {self.wear_tread_compliance_share!r}")
        if not isinstance(self.pressure_follows_temperature, (bool, np.bool_)):
            raise ConfigError(f"{owner}.pressure_follows_temperature: must be true or false")

    @classmethod
    def nominal(cls) -> "TireLine":
        """The line of one nominal tire: no spread, new, 25 °C, no leak, an exact TPMS."""
        return cls(spread={}, wear=(0.0, 0.0), temperature_C=(REFERENCE_TEMPERATURE_C,) * 2, leak=(0.0, 0.0), tpms_error_kPa=0.0)

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly settings."""
        out = dataclasses.asdict(self)
        out["spread"] = {k: dataclasses.asdict(t) for k, t in self.spread.items()}
        return out

    def draw(self, n: int, rng: np.random.Generator, *, outer_radius_m: float = TireModel.outer_radius_m) -> pd.DataFrame:
        """One tire per condition: its states and relative parameter deviations.

        Parameters
        ----------
        n : int
            Number of conditions (tires).
        rng : numpy.random.Generator
            The stream; the same generator state gives the same tires.  Every range
            consumes its draws even when degenerate, so narrowing one part never
            shifts another's numbers.
        outer_radius_m : float, keyword-only
            Nominal outer radius the wear is relative to, m.

        Returns
        -------
        DataFrame, n rows
            ``tire`` (label, str), ``wear`` (fraction), ``tread_depth_mm``,
            ``temperature_C``, ``leak`` (relative), ``pressure_factor`` (true /
            stated pressure), ``tpms_error_kPa``, and ``d_<key>`` for every key of
            :data:`.model.PER_CONDITION_KEYS`: the total relative deviation of that
            parameter (spread × wear × temperature).
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ConfigError(f"TireLine.draw: n must be a non-negative integer, got {n!r}")
        if not isinstance(rng, np.random.Generator):
            raise ConfigError("TireLine.draw: rng must be a numpy.random.Generator (numpy.random.default_rng(seed))")
        n = int(n)
        ids = rng.integers(0, 2**62, n)
        labels = np.array([f"tire-{int(v):016x}" for v in ids], dtype=str)
        spread = {k: _draw(self.spread.get(k, Tolerance()), n, rng) for k in sorted(PER_CONDITION_KEYS)}
        wear = self.wear[0] + (self.wear[1] - self.wear[0]) * rng.random(n)
        temp = self.temperature_C[0] + (self.temperature_C[1] - self.temperature_C[0]) * rng.random(n)
        leak = self.leak[0] + (self.leak[1] - self.leak[0]) * rng.random(n)
        tpms = self.tpms_error_kPa * (2.0 * rng.random(n) - 1.0)

        usable_m = 1e-3 * (self.tread_depth_new_mm - self.tread_depth_min_mm)
        worn = {k: np.zeros(n) for k in PER_CONDITION_KEYS}
        worn["outer_radius_m"] = -usable_m * wear / float(outer_radius_m)
        worn["radial_stiffness_N_per_m"] = self.wear_radial_stiffness * wear
        removed = self.wear_tread_compliance_share * wear * (1.0 - self.tread_depth_min_mm / self.tread_depth_new_mm)
        worn["slip_stiffness_N"] = 1.0 / (1.0 - removed) - 1.0
        worn["cornering_stiffness_N_per_rad"] = worn["slip_stiffness_N"].copy()
        worn["belt_bending_stiffness_Nm2"] = self.wear_belt_bending * wear
        # The patch chord 2a ≈ 2√(2 R0 δ), δ = Fz/k_z: derived from the radius and stiffness change.
        worn["contact_length_m"] = np.sqrt((1.0 + worn["outer_radius_m"]) / (1.0 + worn["radial_stiffness_N_per_m"])) - 1.0

        dt = temp - self.reference_temperature_C
        warm = {k: np.zeros(n) for k in PER_CONDITION_KEYS}
        for k, share in RUBBER_SHARE.items():
            warm[k] = self.rubber_modulus_per_K * share * dt
        warm["contact_length_m"] = np.sqrt(1.0 / (1.0 + warm["radial_stiffness_N_per_m"])) - 1.0

        gas = (temp + 273.15) / (self.reference_temperature_C + 273.15) if self.pressure_follows_temperature else np.ones(n)
        out = {
            "tire": labels,
            "wear": wear,
            "tread_depth_mm": self.tread_depth_new_mm - 1e3 * usable_m * wear,
            "temperature_C": temp,
            "leak": leak,
            "pressure_factor": (1.0 + leak) * gas,
            "tpms_error_kPa": tpms,
        }
        for k in PER_CONDITION_KEYS:
            out[f"d_{k}"] = (1.0 + spread[k]) * (1.0 + worn[k]) * (1.0 + warm[k]) - 1.0
        return pd.DataFrame(out)


# ============================================================== disturbances
@dataclass(frozen=True)
class Disturbances:
    """The road's, the tread's and the sensor's disturbances; each switchable, all on by default.

    Magnitudes and sources: docs/physics.md §2.

    Parameters
    ----------
    n_revolutions : int
        Passages averaged into one curve (8).
    pitch : bool
        Tread-pattern block impacts at the patch entry and exit.
    pitch_count : int
        Pitches per revolution (64).
    pitch_lengths : tuple of float
        Relative pitch lengths (0.8, 1.0, 1.2).
    pitch_sequence : str, optional
        The sequence as indices into ``pitch_lengths`` (e.g. ``"0112210..."``, length
        ``pitch_count``); default the balanced run pattern of :func:`pitch_sequence`.
    pitch_impact_mps2 : float
        Peak crown A1 of one block impact at the edge, at 70 km/h, m/s² (40; ∝ V²).
    pitch_a2_ratio : float
        A2 impact relative to A1 (0.6).
    pitch_exit_ratio : float
        Exit (snap-out) burst relative to the entry impact (0.5).
    pitch_transmission : float
        Share of the impact felt far from the edge (0.15).
    pitch_width : float
        Pulse standard deviation as a fraction of the mean pitch (0.25).
    road : bool
        ISO 8608 road texture under the patch.
    road_gd_n0_m3 : (float, float)
        Log-uniform range of Gd(n0), m³ (16e-6, 64e-6: class A to class B means).
    road_waviness : float
        w of ISO 8608 (2).
    road_envelope_m : float
        σ of the Gaussian enveloping filter, m (0.03).
    road_taper_m : float
        Width of the raised-cosine taper at the patch edges, m (0.03).
    scatter : bool
        Revolution-to-revolution amplitude and edge-timing scatter.
    scatter_amplitude : float
        Standard deviation of the per-revolution amplitude factor (0.02).
    scatter_timing_m : float
        Standard deviation of the per-revolution edge timing, as arc length, m (0.5e-3).
    mounting : bool
        Position and orientation tolerance of each position's module.
    mounting_position_m : float
        Half-width of the uniform circumferential position error, m (2e-3).
    mounting_angle_deg : float
        Half-width of the uniform orientation error about each axis, degrees (2).
    gain : bool
        Sensitivity tolerance per channel.
    gain_tolerance : (float, float, float)
        Half-widths for accelerometer, strain gauge, displacement (0.02, 0.01, 0.02).
    offset : bool
        Zero offset per channel.
    offset_tolerance : (float, float, float)
        Half-widths: m/s², strain, m (5, 20e-6, 0.05e-3).
    thermal : bool
        Temperature drift of the strain and displacement readings.
    strain_thermal_per_K, displacement_thermal_m_per_K : float
        Offset per kelvin from the reference temperature (5e-6 /K, 1e-6 m/K).
    """

    n_revolutions: int = 8
    pitch: bool = True
    pitch_count: int = 64
    pitch_lengths: tuple[float, ...] = (0.8, 1.0, 1.2)
    pitch_sequence: str | None = None
    pitch_impact_mps2: float = 40.0
    pitch_a2_ratio: float = 0.6
    pitch_exit_ratio: float = 0.5
    pitch_transmission: float = 0.15
    pitch_width: float = 0.25
    road: bool = True
    road_gd_n0_m3: tuple[float, float] = (16e-6, 64e-6)
    road_waviness: float = 2.0
    road_envelope_m: float = 0.03
    road_taper_m: float = 0.03
    scatter: bool = True
    scatter_amplitude: float = 0.02
    scatter_timing_m: float = 0.5e-3
    mounting: bool = True
    mounting_position_m: float = 2e-3
    mounting_angle_deg: float = 2.0
    gain: bool = True
    gain_tolerance: tuple[float, float, float] = (0.02, 0.01, 0.02)
    offset: bool = True
    offset_tolerance: tuple[float, float, float] = (5.0, 20e-6, 0.05e-3)
    thermal: bool = True
    strain_thermal_per_K: float = 5e-6
    displacement_thermal_m_per_K: float = 1e-6

    _SWITCHES = ("pitch", "road", "scatter", "mounting", "gain", "offset", "thermal")

    def __post_init__(self) -> None:
        owner = "Disturbances"
        for name in self._SWITCHES:
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(f"{owner}.{name}: must be true or false, got {getattr(self, name)!r}")
        for name in ("n_revolutions", "pitch_count"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ConfigError(f"{owner}.{name}: must be a positive integer, got {v!r}")
        lengths = tuple(float(x) for x in self.pitch_lengths)
        if not lengths or not all(math.isfinite(x) and x > 0 for x in lengths):
            raise ConfigError(f"{owner}.pitch_lengths: must be positive numbers, got {self.pitch_lengths!r}")
        object.__setattr__(self, "pitch_lengths", lengths)
        if self.pitch_sequence is not None:
            s = str(self.pitch_sequence)
            if len(s) != self.pitch_count or any(not c.isdigit() or int(c) >= len(lengths) for c in s):
                raise ConfigError(
                    f"{owner}.pitch_sequence: must be {self.pitch_count} digits indexing pitch_lengths (0..{len(lengths) - 1})"
                )
        for name in (
            "pitch_impact_mps2",
            "pitch_a2_ratio",
            "pitch_exit_ratio",
            "road_envelope_m",
            "road_taper_m",
            "scatter_amplitude",
            "scatter_timing_m",
            "mounting_position_m",
            "mounting_angle_deg",
            "strain_thermal_per_K",
            "displacement_thermal_m_per_K",
        ):
            _number(owner, name, getattr(self, name))
        _number(owner, "pitch_width", self.pitch_width, strict=True)
        _number(owner, "road_waviness", self.road_waviness, strict=True)
        if not 0.0 <= self.pitch_transmission <= 1.0:
            raise ConfigError(f"{owner}.pitch_transmission: must lie in [0, 1], got {self.pitch_transmission!r}")
        object.__setattr__(self, "road_gd_n0_m3", _pair(owner, "road_gd_n0_m3", self.road_gd_n0_m3, 1e-12, 1.0))
        for name in ("gain_tolerance", "offset_tolerance"):
            v = getattr(self, name)
            try:
                t = tuple(float(x) for x in v)
            except (TypeError, ValueError):
                t = ()
            if len(t) != 3 or not all(math.isfinite(x) and x >= 0 for x in t):
                raise ConfigError(f"{owner}.{name}: must be three non-negative numbers (accelerometer, strain gauge, displacement)")
            object.__setattr__(self, name, t)
        if self.gain_tolerance and max(self.gain_tolerance) >= 1.0:
            raise ConfigError(f"{owner}.gain_tolerance: must be below 1 (a relative sensitivity error)")
        if self.mounting_angle_deg >= 45.0:
            raise ConfigError(f"{owner}.mounting_angle_deg: must be below 45 degrees, got {self.mounting_angle_deg!r}")

    @classmethod
    def off(cls, **changes: Any) -> "Disturbances":
        """Every disturbance switched off (one revolution); ``changes`` switch some back on."""
        return cls(**{"n_revolutions": 1, **{k: False for k in cls._SWITCHES}, **changes})

    @property
    def any(self) -> bool:
        """Whether any disturbance is on."""
        return any(getattr(self, k) for k in self._SWITCHES)

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly settings."""
        return dataclasses.asdict(self)


# ============================================================== building blocks
def pitch_sequence(count: int = 64, n_lengths: int = 3, sequence: str | None = None) -> np.ndarray:
    """Indices of the pitch lengths around the tread, shape (count,).

    Default: the run pattern S S M M L L M M repeated around the tread (lengths
    cycling short, medium, long, medium), a balanced sequence: the position error
    of the boundaries against equal pitches stays within ±0.2 pitch, so the block
    impacts keep a line at the pitch order with sidebands ± count/8 orders (pitch
    sequencing spreads the tonal energy into such sidebands; docs/physics.md §2.1).
    It is a property of the line's tread design, the same for every tire.
    """
    if sequence is not None:
        return np.array([int(c) for c in sequence], dtype=int)
    pattern = [0, 0, 1, 1, 2, 2, 1, 1] if n_lengths >= 3 else [0, 0, 1, 1][: 2 * n_lengths]
    pattern = [p % n_lengths for p in pattern]
    return np.array([pattern[i % len(pattern)] for i in range(int(count))], dtype=int)


def _pulse(x: np.ndarray) -> np.ndarray:
    """Zero-mean impact burst of unit peak: the first derivative of a Gaussian, x in σ."""
    return -x * np.exp(np.float32(0.5) * (np.float32(1.0) - x * x)) if x.dtype == np.float32 else -x * np.exp(0.5 * (1.0 - x * x))


def pitch_train(
    angle: np.ndarray,
    theta_edge: np.ndarray,
    phase: np.ndarray,
    amplitude: np.ndarray,
    *,
    boundaries: np.ndarray,
    pitch_length_m: float,
    liner_radius_m: float,
    transmission: float,
    width_rad: float,
    exit_ratio: float = 0.5,
) -> np.ndarray:
    """Block impacts seen by a liner point over one revolution, shape (n, N), in units of ``amplitude``.

    Parameters
    ----------
    angle : ndarray, shape (N,)
        The uniform revolution grid τ, rad (``angle_grid``).
    theta_edge : ndarray, shape (n,)
        Half contact angle (entry at −θ, exit at +θ), rad.
    phase : ndarray, shape (n,)
        Material angle of the sensor along the pitch sequence, rad.
    amplitude : ndarray, shape (n,)
        Peak of an impact at the sensor's own edge.
    boundaries : ndarray, shape (P,)
        Material angles of the pitch boundaries, rad in [0, 2π).
    pitch_length_m, liner_radius_m : float
        Decay length of the felt amplitude with the arc distance to the edge; liner radius.
    transmission : float
        Felt share far from the edge.
    width_rad : float
        Pulse σ, rad.
    exit_ratio : float
        Exit (snap-out) burst relative to the entry impact, opposite in sign.

    Notes
    -----
    Boundary ``j`` reaches the entry when the sensor is at ``τ = −θ − Δφ_j`` and the
    exit at ``τ = θ − Δφ_j`` (``Δφ_j`` its material angle ahead of the sensor); the
    sensor is then ``Δφ_j`` of arc from the impacting edge.  Entry pulses count +,
    exit pulses −``exit_ratio`` (the block strikes, then snaps free, more softly).  Pulses are laid on the few
    samples around each event and summed with one ``bincount``.
    """
    n = len(theta_edge)
    n_grid = len(angle)
    h = 2.0 * np.pi / n_grid
    tau0 = float(angle[0])
    two_pi = 2.0 * np.pi
    rel = np.mod(boundaries[None, :] - phase[:, None] + np.pi, two_pi) - np.pi  # (n, P) in [−π, π)
    weight = transmission + (1.0 - transmission) * np.exp(-0.5 * (liner_radius_m * rel / pitch_length_m) ** 2)
    weight *= amplitude[:, None]
    events = np.concatenate([-theta_edge[:, None] - rel, theta_edge[:, None] - rel], axis=1)  # (n, 2P)
    signs = np.concatenate([weight, -exit_ratio * weight], axis=1)
    # Nearest sample of each event (wrapped onto the grid) and its offset from it, in σ.
    pos = np.mod(events - tau0, two_pi) / h
    centre = np.minimum(np.rint(pos).astype(np.int64), n_grid - 1)
    # Single precision for the taps (a 1e-7 relative error on a burst of tens of m/s²);
    # the pulse is cut at 3.5 σ, where it is 1 % of its peak.
    frac = ((centre - pos) * (h / width_rad)).astype(np.float32)
    m = int(math.ceil(3.5 * width_rad / h))
    offsets = np.arange(-m, m + 1)
    x = frac[:, :, None] + (offsets * (h / width_rad)).astype(np.float32)
    values = _pulse(x)
    values *= signs[:, :, None].astype(np.float32)
    # Accumulate on a grid padded by m samples each side (no modulo per tap), then wrap.
    width = n_grid + 2 * m
    flat = (np.arange(n)[:, None] * width + centre + m)[:, :, None] + offsets
    ext = np.bincount(flat.ravel(), weights=values.ravel(), minlength=n * width).reshape(n, width)
    out = ext[:, m : n_grid + m].copy()
    if m:
        out[:, :m] += ext[:, n_grid + m :]
        out[:, n_grid - m :] += ext[:, :m]
    return out


def road_profile(
    rng: np.random.Generator,
    gd_n0_m3: np.ndarray,
    path_m: np.ndarray,
    n_grid: int,
    *,
    waviness: float = 2.0,
    n_revolutions: int = 1,
    explicit: bool = False,
    envelope_m: float = 0.0,
) -> np.ndarray:
    """ISO 8608 road heights along one revolution's path, mean of ``n_revolutions`` realisations, m.

    Parameters
    ----------
    rng : numpy.random.Generator
    gd_n0_m3 : ndarray, shape (n,)
        Gd(n0) per condition, m³ (n0 = 0.1 cycles/m).
    path_m : ndarray, shape (n,)
        Path length of one revolution (2π R_e), m: harmonic k is ``k / path`` cycles/m.
    n_grid : int
        Samples per revolution N; harmonics 1 … N/2 − 1 are drawn.
    waviness : float
        w in ``Gd(n) = Gd(n0) (n/n0)^−w``.
    n_revolutions : int
        Realisations averaged.
    explicit : bool
        Draw every realisation and average them (the reference); otherwise draw the
        mean directly: the mean of ``r`` independent Gaussian coefficients of
        variance ``v`` is Gaussian of variance ``v / r``.
    envelope_m : float
        σ of the Gaussian enveloping low-pass, m (0: the raw profile).

    Returns
    -------
    ndarray, shape (n, N)
        Heights on the samples ``x_k = path · k / N``, m.
    """
    n = len(gd_n0_m3)
    k = np.arange(n_grid // 2 + 1, dtype=float)
    freq = k[None, :] / path_m[:, None]
    with np.errstate(divide="ignore"):
        psd = np.where(k[None, :] > 0, gd_n0_m3[:, None] * (freq / ISO8608_N0) ** (-waviness), 0.0)
    psd[:, -1] = 0.0  # the Nyquist bin carries no sine: leave it out
    sd = np.sqrt(psd / path_m[:, None])  # one-sided PSD × Δn, Δn = 1/path
    if envelope_m > 0:
        sd = sd * np.exp(-0.5 * (2.0 * np.pi * freq * envelope_m) ** 2)
    shape = (n, len(k))
    if explicit:
        a = rng.standard_normal((int(n_revolutions), *shape)).mean(axis=0)
        b = rng.standard_normal((int(n_revolutions), *shape)).mean(axis=0)
    else:
        scale = 1.0 / math.sqrt(int(n_revolutions))
        a = rng.standard_normal(shape) * scale
        b = rng.standard_normal(shape) * scale
    spectrum = 0.5 * n_grid * sd * (a - 1j * b)
    return sfft.irfft(spectrum, n=n_grid, axis=-1)


def revolution_factor(amplitude: np.ndarray, shift_rad: np.ndarray, n_grid: int) -> np.ndarray:
    """Spectral factor of the mean over revolutions of scaled, shifted passages, shape (n, N/2 + 1).

    Parameters
    ----------
    amplitude : ndarray, shape (n, r)
        Per-revolution amplitude deviation ε (the passage is scaled by ``1 + ε``).
    shift_rad : ndarray, shape (n, r)
        Per-revolution shift δ of the passage, rad (``x(τ − δ)``).
    n_grid : int

    Returns
    -------
    ndarray, complex
        ``mean_r (1 + ε_r) exp(−i k δ_r)``: multiplying a curve's ``rfft`` by it and
        transforming back gives exactly the mean of the passages (linearity).
    """
    return _shift_factor(shift_rad, n_grid, 1.0 + np.asarray(amplitude, dtype=float))


def _shift_factor(shift_rad: np.ndarray, n_grid: int, weight: np.ndarray | None = None, dtype: type = np.float64) -> np.ndarray:
    """``mean_r w_r exp(−i k δ_r)`` over the last axis of ``shift_rad`` (k = 0 … N/2), shape (*shift.shape[:-1], N/2 + 1).

    Computed as cosines and sines in ``dtype`` (single precision keeps the phase to
    1e-7 rad, far below the shifts of interest, at a fraction of the cost of
    complex exponentials).
    """
    k = np.arange(n_grid // 2 + 1, dtype=dtype)
    phase = np.asarray(shift_rad, dtype=dtype)[..., None] * k
    w = np.ones(np.shape(shift_rad), dtype=dtype) if weight is None else np.asarray(weight, dtype=dtype)
    w = w[..., None, :] / w.shape[-1]  # (..., 1, r): the mean over r as a batched product
    return (w @ np.cos(phase))[..., 0, :] - 1j * (w @ np.sin(phase))[..., 0, :]


def rotation_matrices(angles_rad: np.ndarray) -> np.ndarray:
    """Rotations ``R = R1(α) R2(β) R3(γ)`` about the sensor axes 1, 2, 3, shape (..., 3, 3).

    A reading in the rotated frame is ``R @ x``: a rotation of θ about axis 1 turns
    ``x2' = cos θ x2 − sin θ x3``, ``x3' = sin θ x2 + cos θ x3`` (a fraction sin θ
    of the other axis leaks in).
    """
    a, b, g = (angles_rad[..., i] for i in range(3))
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    one, zero = np.ones_like(a), np.zeros_like(a)
    r1 = np.stack([np.stack([one, zero, zero], -1), np.stack([zero, ca, -sa], -1), np.stack([zero, sa, ca], -1)], -2)
    r2 = np.stack([np.stack([cb, zero, sb], -1), np.stack([zero, one, zero], -1), np.stack([-sb, zero, cb], -1)], -2)
    r3 = np.stack([np.stack([cg, -sg, zero], -1), np.stack([sg, cg, zero], -1), np.stack([zero, zero, one], -1)], -2)
    return r1 @ r2 @ r3


def _taper(arc: np.ndarray, half: np.ndarray, width: float) -> np.ndarray:
    """1 inside ``|arc| < half − width/2``, 0 beyond ``half + width/2``, a raised cosine between."""
    x = np.clip((np.abs(arc) - (half[:, None] - 0.5 * width)) / max(width, 1e-12), 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * x))


# ============================================================== the data source
def simulate_line(
    conditions: pd.DataFrame | Mapping[str, object],
    line: TireLine | None = None,
    disturbances: Disturbances | None = None,
    *,
    rng: np.random.Generator,
    n_samples: int = 512,
    model: TireModel | None = None,
    dtype: type | np.dtype = np.float32,
    block: int = 128,
) -> Signals:
    """Inner-liner signals of each condition on its own tire of the line, with the disturbances.

    Parameters
    ----------
    conditions : DataFrame or mapping
        As for :meth:`TireModel.simulate` (``pressure_MPa`` is the stated, cold-set
        pressure).  Never modified.
    line : TireLine, optional
        The line (default ``TireLine()``); ``TireLine.nominal()`` for the one nominal tire.
    disturbances : Disturbances, optional
        Default ``Disturbances()`` (all on); ``Disturbances.off()`` for none.
    rng : numpy.random.Generator, keyword-only
        The stream (e.g. ``numpy.random.default_rng(study_seeds(seed)["tire_line"])``);
        it spawns one child each for the line, pitch, road, scatter and sensor draws.
    n_samples : int, keyword-only
        Samples per revolution (512).
    model : TireModel, optional
        The nominal tire of the line (default ``TireModel()``).
    dtype : numpy float dtype, keyword-only
        Storage type of the values (float32).
    block : int, keyword-only
        Conditions per block of the disturbance stage (memory and cache; the result
        does not depend on it).

    Returns
    -------
    Signals
        ``values`` the mean of ``n_revolutions`` disturbed passages; ``forces`` and
        ``derived`` the drawn tire's truth, except ``liner_radius_m`` (nominal: what the
        car knows); ``conditions`` as given except ``pressure_MPa``, the TPMS reading
        of the actual pressure; ``tires`` one label per condition; ``meta`` the
        model's parameters plus ``meta["tire_line"]``: ``line``, ``disturbances`` (the
        settings) and ``draws`` (per tire label, the columns of :meth:`TireLine.draw`
        without ``tire``, plus ``pressure_stated_MPa``, ``pressure_true_MPa``,
        ``pressure_told_MPa``, ``road_gd_n0_m3``, ``pitch_phase_rad``; NaN where off).
        With ``TireLine.nominal()`` and ``Disturbances.off()`` the values, forces and
        derived quantities equal ``model.simulate(conditions)``'s bit for bit.

    Raises
    ------
    ConfigError
        A bad line, disturbance or generator.
    DataError
        Bad conditions, or a drawn pressure outside the model's range.
    """
    if not isinstance(rng, np.random.Generator):
        raise ConfigError("simulate_line: rng must be a numpy.random.Generator, e.g. numpy.random.default_rng(seed)")
    model = TireModel() if model is None else model
    line = TireLine() if line is None else line
    dist = Disturbances() if disturbances is None else disturbances
    if not isinstance(line, TireLine) or not isinstance(dist, Disturbances):
        raise ConfigError("simulate_line: line must be a TireLine and disturbances a Disturbances")
    if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
        raise ConfigError(f"simulate_line: block must be a positive integer, got {block!r}")
    cond = as_conditions(conditions)
    n = len(cond)
    r_line, r_pitch, r_road, r_scatter, r_sensor = rng.spawn(5)
    draws = line.draw(n, r_line, outer_radius_m=model.outer_radius_m)

    stated = cond["pressure_MPa"].to_numpy(dtype=float)
    true = stated * draws["pressure_factor"].to_numpy()
    told = true + 1e-3 * draws["tpms_error_kPa"].to_numpy()
    sim_cond = cond.copy()
    sim_cond["pressure_MPa"] = true
    sim_cond = as_conditions(sim_cond)
    deviations = {k: draws[f"d_{k}"].to_numpy() for k in PER_CONDITION_KEYS}
    sim = model.simulate_tires(sim_cond, deviations, n_samples=n_samples, dtype=dtype)
    values = sim.values  # our own array: the disturbances are applied in place

    gd = np.full(n, np.nan)
    phase = np.full(n, np.nan)
    if dist.any and n:
        gd, phase = _disturb(
            values, sim, draws, dist, model, (r_pitch, r_road, r_scatter, r_sensor), int(block), line.reference_temperature_C
        )

    told_cond = cond.copy()
    told_cond["pressure_MPa"] = told
    table = draws.drop(columns="tire").assign(
        pressure_stated_MPa=stated, pressure_true_MPa=true, pressure_told_MPa=told, road_gd_n0_m3=gd, pitch_phase_rad=phase
    )
    # JSON-friendly: plain floats, None where a part was off (NaN); built from lists, not per-scalar numpy calls.
    columns = list(table.columns)
    rows = table.to_numpy(dtype=float).tolist()
    records = {str(t): {c: (v if math.isfinite(v) else None) for c, v in zip(columns, row)} for t, row in zip(draws["tire"].tolist(), rows)}
    meta = dict(sim.meta)
    meta["tire_line"] = {"line": line.to_dict(), "disturbances": dist.to_dict(), "draws": records}
    return dataclasses.replace(sim, values=values, conditions=told_cond, tires=draws["tire"].to_numpy(dtype=str), meta=meta)


def line_draws(signals: Signals) -> pd.DataFrame:
    """The per-tire draws of :func:`simulate_line`, one row per condition of ``signals`` (aligned with ``signals.tires``).

    Raises
    ------
    ConfigError
        ``signals`` carries no tire-line draws (not from :func:`simulate_line`).
    """
    info = signals.meta.get("tire_line") if isinstance(signals.meta, dict) else None
    if signals.tires is None or not info or "draws" not in info:
        raise ConfigError("line_draws: these signals carry no tire-line draws; simulate them with placement.tire.simulate_line")
    draws = info["draws"]
    rows = [draws[str(t)] for t in signals.tires]
    frame = pd.DataFrame(rows).astype(float)
    frame.insert(0, "tire", np.asarray(signals.tires, dtype=str))
    return frame


def _disturb(
    values: np.ndarray,
    sim: Signals,
    draws: pd.DataFrame,
    dist: Disturbances,
    model: TireModel,
    rngs: tuple[np.random.Generator, ...],
    block: int,
    reference_C: float = REFERENCE_TEMPERATURE_C,
) -> tuple[np.ndarray, np.ndarray]:
    """Apply the disturbances to ``values`` (n, 7, 9, N) in place; returns Gd(n0) and the pitch phase per condition."""
    r_pitch, r_road, r_scatter, r_sensor = rngs
    n, n_pos, _, n_grid = values.shape
    angle = sim.angle
    k = np.arange(n_grid // 2 + 1, dtype=float)
    liner = float(model.liner_radius_m)
    spin = sim.derived["spin_rad_s"].to_numpy()
    a = sim.derived["contact_half_length_m"].to_numpy()
    delta = sim.derived["deflection_m"].to_numpy()
    rolling = sim.derived["rolling_radius_m"].to_numpy()
    outer = model.outer_radius_m * (1.0 + draws["d_outer_radius_m"].to_numpy())
    theta_c = np.arctan(a / (outer - delta))
    speed = sim.conditions["speed_kmh"].to_numpy()
    temp = draws["temperature_C"].to_numpy()
    n_rev = int(dist.n_revolutions)

    # Every draw is made up front for all conditions, so the result does not depend on ``block``.
    phase = np.full(n, np.nan)
    if dist.pitch:
        seq = pitch_sequence(dist.pitch_count, len(dist.pitch_lengths), dist.pitch_sequence)
        lengths = np.asarray(dist.pitch_lengths)[seq]
        boundaries = 2.0 * np.pi * np.concatenate([[0.0], np.cumsum(lengths)[:-1]]) / lengths.sum()
        phase = 2.0 * np.pi * r_pitch.random(n)
        pitch_amp = dist.pitch_impact_mps2 * (speed / _V_REF_KMH) ** 2
    gd = np.full(n, np.nan)
    if dist.road:
        lo, hi = dist.road_gd_n0_m3
        gd = np.exp(np.log(lo) + (np.log(hi) - np.log(lo)) * r_road.random(n))
        road = road_profile(
            r_road, gd, 2.0 * np.pi * rolling, n_grid, waviness=dist.road_waviness, n_revolutions=n_rev, envelope_m=dist.road_envelope_m
        )
    if dist.scatter:
        eps = r_scatter.normal(0.0, 1.0, (n, n_rev)) * dist.scatter_amplitude
        jitter = r_scatter.normal(0.0, 1.0, (n, n_rev)) * (dist.scatter_timing_m / liner)
    if dist.mounting:
        shift = (2.0 * r_sensor.random((n, n_pos)) - 1.0) * (dist.mounting_position_m / liner)
        angles = np.radians((2.0 * r_sensor.random((n, n_pos, 3)) - 1.0) * dist.mounting_angle_deg)
    types = np.array([{"A": 0, "LE": 1, "U": 2}[r.rstrip("123")] for r in RESPONSES])  # accelerometer, strain gauge, displacement
    gain = np.zeros((n, n_pos, 9))
    if dist.gain:
        gain = (2.0 * r_sensor.random((n, n_pos, 9)) - 1.0) * np.asarray(dist.gain_tolerance)[types]
    offset = np.zeros((n, n_pos, 9))
    if dist.offset:
        offset = (2.0 * r_sensor.random((n, n_pos, 9)) - 1.0) * np.asarray(dist.offset_tolerance)[types]
    if dist.thermal:
        drift = np.array([0.0, dist.strain_thermal_per_K, dist.displacement_thermal_m_per_K])[types]
        offset = offset + (temp - reference_C)[:, None, None] * drift[None, None, :]

    iA1, iA2, iU1, iLE1, iLE2, iLE3 = (_RESPONSE_INDEX[r] for r in ("A1", "A2", "U1", "LE1", "LE2", "LE3"))
    work = values.dtype
    belt = slice(int(np.flatnonzero(_ON_BELT)[0]), int(np.flatnonzero(_ON_BELT)[-1]) + 1)  # the shoulders and the crown
    blend = _BLEND.astype(work)[None, :, None]
    z_belt = (_Z[belt] / liner**2).astype(work)[None, :, None]
    spectral = dist.scatter or dist.mounting
    phase_dtype = np.float32 if work == np.float32 else np.float64
    d2 = -(k**2)
    if n_grid % 2 == 0:
        d2[-1] = 0.0  # the Nyquist bin of a second derivative is undefined on a real grid
    smooth = np.exp(-0.5 * (k * model.smoothing_m / liner) ** 2)
    fft_block = 16  # conditions per transform and mixing: about the L2 cache (64 measured ≈ 20 % slower)
    for lo_ in range(0, n, block):
        b = slice(lo_, min(lo_ + block, n))
        v = values[b]
        # 1. The tire's own mean passage: tread impacts and the road under the patch.
        a1 = a2 = u1 = curv = None  # (b, N) fields added per position in the sub-block loop
        if dist.pitch:
            train = pitch_train(
                angle,
                theta_c[b],
                phase[b],
                pitch_amp[b],
                boundaries=boundaries,
                pitch_length_m=2.0 * np.pi * model.outer_radius_m / dist.pitch_count,
                liner_radius_m=liner,
                transmission=dist.pitch_transmission,
                width_rad=dist.pitch_width * 2.0 * np.pi / dist.pitch_count,
                exit_ratio=dist.pitch_exit_ratio,
            )
            a2 = (dist.pitch_a2_ratio * train).astype(work)
            a1 = train
        if dist.road:
            # The belt inside the patch follows the enveloped road relative to its mean
            # over the patch (the hub follows the mean); docs/physics.md §2.2.
            w = _taper(liner * angle[None, :], liner * theta_c[b], dist.road_taper_m)
            g = road[b]
            mean = (w * g).sum(axis=1, keepdims=True) / np.maximum(w.sum(axis=1, keepdims=True), 1e-12)
            # Smoothed with the model's own kernel (tread block and sensor footprint) before
            # differentiating, as the model does, so that the curvature stays finite.
            spec = smooth * sfft.rfft(w * (g - mean), axis=-1)
            u = sfft.irfft(spec, n=n_grid, axis=-1)
            d2u = sfft.irfft(d2 * spec, n=n_grid, axis=-1)  # ∂²u/∂τ², m/rad²
            u1 = u.astype(work)
            a1 = spin[b, None] ** 2 * d2u + (0.0 if a1 is None else a1)
            curv = d2u.astype(work)
        if a1 is not None:
            a1 = a1.astype(work)
        # 2. The module's orientation and the channels' gains as one 9 × 9 mixing of the
        # responses per position (block diagonal: A, LE, U), then 3. the mean over
        # revolutions of scaled, jittered passages, the mounting position and the
        # offsets (on the mean, k = 0) in one spectral pass; both act on sub-blocks of
        # ``fft_block`` conditions that stay in the cache.  The mixing acts per position
        # and sample, so it commutes with the per-position shifts.
        mix = None
        if dist.mounting or dist.gain:
            mix = np.zeros((v.shape[0], n_pos, 9, 9))
            g1 = 1.0 + gain[b]
            if dist.mounting:
                rot = rotation_matrices(angles[b])
                for i in (iA1, iU1):  # the accelerometer's and the displacement sensor's three axes
                    mix[:, :, i : i + 3, i : i + 3] = rot
                c2 = np.cos(angles[b][..., 0]) ** 2  # a gauge turned by α about the liner normal
                mix[:, :, iLE1, iLE1] = 1.0
                mix[:, :, iLE2, iLE2] = mix[:, :, iLE3, iLE3] = c2
                mix[:, :, iLE2, iLE3] = mix[:, :, iLE3, iLE2] = 1.0 - c2
            else:
                mix[:, :, np.arange(9), np.arange(9)] = 1.0
            mix = (mix * g1[..., None]).astype(work)
        factor = dc = None
        if spectral:
            factor = np.ones((v.shape[0], n_pos, len(k)), dtype=complex)
            if dist.scatter:
                factor *= _shift_factor(jitter[b], n_grid, 1.0 + eps[b], phase_dtype)[:, None, :]
            if dist.mounting:
                factor *= _shift_factor(shift[b][..., None], n_grid, None, phase_dtype)
            factor = factor.astype(np.complex64 if work == np.float32 else complex)[:, :, None, :]
        if dist.offset or dist.thermal:
            dc = offset[b].astype(work)
        for f0 in range(0, v.shape[0], fft_block):
            f = slice(f0, f0 + fft_block)
            x = v[f]
            # 1. (continued) the tire's own fields, per position by its belt blend.
            if a1 is not None:
                x[:, :, iA1] += blend * a1[f, None, :]
            if a2 is not None:
                x[:, :, iA2] += blend * a2[f, None, :]
            if u1 is not None:
                x[:, :, iU1] += blend * u1[f, None, :]
                le2 = z_belt * curv[f, None, :]
                x[:, belt, iLE2] += le2
                x[:, belt, iLE1] -= le2
            if mix is not None:
                x = mix[f] @ x
            if factor is not None:
                spectrum = sfft.rfft(x, axis=-1)
                spectrum *= factor[f]
                if dc is not None:
                    spectrum[..., 0] += n_grid * dc[f]
                x = sfft.irfft(spectrum, n=n_grid, axis=-1, overwrite_x=True)
            elif dc is not None:
                x += dc[f][..., None]
            v[f] = x
    return gd, phase
