"""Sensor catalog, sensor sets, and the measurement step from clean channels to readings.

A *sensor type* measures one physical kind (acceleration, strain, displacement) on
up to three axes (1 radial, 2 circumferential, 3 lateral).  A *placement* puts
``count`` sensors of one type, reading a chosen set of axes, at one transverse
position; a :class:`SensorSet` is a set of placements, at most one per
(position, type).

Cost model (euro, editable in the study file): a sensor costs ``unit_cost`` (its
housing, electronics, power and transmission share) plus ``axis_cost`` per axis
read; a placement costs ``count`` times that.  The defaults are order-of-magnitude
figures for series parts (MEMS accelerometer, foil strain gauge, optical
displacement probe), meant to be overridden.

Measurement model (:func:`measure`), applied per sensor to the model's clean
channel sampled at ``N`` points per revolution:

1. optional gravity, ±9.81 m/s² once per revolution on the radial and
   circumferential axes of an accelerometer (the liner point turns through the
   field);
2. clipping at ``±range`` (the analogue front end saturates first), counted;
3. white noise of standard deviation ``noise + noise_rel_centripetal · Ω²R`` at the
   sensor's own sampling rate ``f_s``;
4. an ideal anti-aliasing filter at ``f_s/2``: harmonics of the wheel rotation above
   the sensor's Nyquist frequency are removed.  The band-limited reading is then
   represented on the model's angle grid (sinc interpolation of the sensor's own
   samples, exact by Shannon), so the features see what ``f_s`` resolves and no
   more.  Where ``f_s`` exceeds the model grid's rate the grid is the limit.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from typing import Iterable, Mapping

import numpy as np

from .errors import ConfigError, MeasurementWarning
from .names import POSITIONS, RESPONSES

__all__ = [
    "SensorType",
    "SensorCatalog",
    "Placement",
    "SensorSet",
    "Measurement",
    "default_catalog",
    "measure",
    "GRAVITY_M_S2",
]

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class SensorType:
    """One kind of sensor in the catalog.

    Parameters
    ----------
    name : str
        Catalog key: ``accelerometer``, ``strain_gauge`` or ``displacement``.
    symbol : str
        Response prefix it measures: ``A``, ``LE`` or ``U``.
    unit : str
        SI unit of its readings.
    unit_cost : float
        Cost of one sensor before axes, euro.
    axis_cost : float
        Cost of each axis read, euro.
    noise : float
        White-noise standard deviation at the sensor's rate, in ``unit``.
    noise_rel_centripetal : float
        Extra noise as a fraction of the centripetal acceleration Ω²R (accelerometers:
        mounting and cross-axis errors grow with spin), dimensionless.
    range : float
        Full-scale magnitude, in ``unit``; readings beyond it clip.
    sample_rate_hz : float
        Sampling rate, Hz.
    gravity : bool
        Whether readings include gravity (accelerometers only).
    """

    name: str
    symbol: str
    unit: str
    unit_cost: float
    axis_cost: float
    noise: float
    noise_rel_centripetal: float
    range: float
    sample_rate_hz: float
    gravity: bool = False

    @property
    def responses(self) -> tuple[str, str, str]:
        """The responses of its three axes, e.g. ``("A1", "A2", "A3")``."""
        return tuple(f"{self.symbol}{i}" for i in (1, 2, 3))  # type: ignore[return-value]

    def cost(self, n_axes: int, count: int = 1) -> float:
        """Cost in euro of ``count`` sensors reading ``n_axes`` axes each."""
        return float(count) * (self.unit_cost + n_axes * self.axis_cost)


_DEFAULTS: dict[str, SensorType] = {
    # PHYSICS.md: ≈ 2 m/s² plus ~1 % of Ω²R; a ±500 g part; 10 kHz resolves the
    # 7.6 ms contact passage at 70 km/h with ~76 samples.
    "accelerometer": SensorType("accelerometer", "A", "m/s²", 25.0, 10.0, 2.0, 0.01, 500 * GRAVITY_M_S2, 10_000.0),
    # PHYSICS.md: ≈ 15 µε; a foil gauge on the liner reads a few per cent at most.
    "strain_gauge": SensorType("strain_gauge", "LE", "-", 10.0, 4.0, 15e-6, 0.0, 0.05, 5_000.0),
    # PHYSICS.md: ≈ 0.02 mm; an optical probe across the cavity, ±40 mm, 4 kHz.
    "displacement": SensorType("displacement", "U", "m", 60.0, 30.0, 0.02e-3, 0.0, 0.04, 4_000.0),
}


@dataclass(frozen=True)
class SensorCatalog:
    """The available sensor types, by name."""

    types: Mapping[str, SensorType] = field(default_factory=lambda: dict(_DEFAULTS))

    def __getitem__(self, name: str) -> SensorType:
        try:
            return self.types[name]
        except KeyError:
            raise ConfigError(f"unknown sensor type {name!r}; the catalog has {sorted(self.types)}") from None

    def __iter__(self):
        return iter(self.types)

    def __len__(self) -> int:
        return len(self.types)

    def names(self) -> list[str]:
        return list(self.types)

    def by_symbol(self, symbol: str) -> SensorType:
        """The sensor type whose responses start with ``symbol`` (``A``, ``LE``, ``U``)."""
        for t in self.types.values():
            if t.symbol == symbol:
                return t
        raise ConfigError(f"no sensor type measures {symbol}*")

    def type_of_response(self, response: str) -> SensorType:
        """The sensor type that measures ``response`` (e.g. ``U2`` → displacement)."""
        return self.by_symbol(response.rstrip("123"))

    def with_overrides(self, overrides: Mapping[str, Mapping[str, float]]) -> "SensorCatalog":
        """A copy with fields replaced, e.g. ``{"accelerometer": {"axis_cost": 12}}``."""
        types = dict(self.types)
        for name, changes in overrides.items():
            base = self[name]
            bad = [k for k in changes if k not in SensorType.__dataclass_fields__ or k in ("name", "symbol", "unit")]
            if bad:
                raise ConfigError(f"sensors.{name}.{bad[0]}: not an editable sensor field")
            types[name] = replace(base, **dict(changes))
        return SensorCatalog(types)


def default_catalog() -> SensorCatalog:
    """The catalog with PHYSICS.md's defaults."""
    return SensorCatalog()


@dataclass(frozen=True, order=True)
class Placement:
    """``count`` sensors of one type at one position, reading ``axes`` (subset of 1, 2, 3).

    The ``count`` sensors sit evenly around the circumference, so one revolution
    gives ``count`` contact passages.
    """

    position: str
    sensor: str
    axes: tuple[int, ...]
    count: int = 1

    def __post_init__(self) -> None:
        if self.position not in POSITIONS:
            raise ConfigError(f"unknown position {self.position!r}; valid: {list(POSITIONS)}")
        axes = tuple(sorted(set(int(a) for a in self.axes)))
        if not axes or any(a not in (1, 2, 3) for a in axes):
            raise ConfigError(f"{self.position}.{self.sensor}: axes must be a non-empty subset of 1, 2, 3, got {list(self.axes)}")
        if int(self.count) < 1:
            raise ConfigError(f"{self.position}.{self.sensor}: count must be >= 1, got {self.count}")
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "count", int(self.count))

    def responses(self, catalog: SensorCatalog) -> tuple[str, ...]:
        """The responses this placement reads, e.g. ``("A1", "A3")``."""
        symbol = catalog[self.sensor].symbol
        return tuple(f"{symbol}{a}" for a in self.axes)

    def cost(self, catalog: SensorCatalog) -> float:
        return catalog[self.sensor].cost(len(self.axes), self.count)


@dataclass(frozen=True)
class SensorSet:
    """A set of placements, at most one per (position, sensor type), kept sorted."""

    placements: tuple[Placement, ...]

    def __post_init__(self) -> None:
        ordered = tuple(sorted(self.placements, key=lambda p: (POSITIONS.index(p.position), p.sensor)))
        seen = set()
        for p in ordered:
            if (p.position, p.sensor) in seen:
                raise ConfigError(f"sensor set has two {p.sensor} placements at {p.position}; merge their axes")
            seen.add((p.position, p.sensor))
        object.__setattr__(self, "placements", ordered)

    @classmethod
    def from_responses(
        cls, spec: Mapping[str, Iterable[str]], catalog: SensorCatalog | None = None, count: int | Mapping[str, int] = 1
    ) -> "SensorSet":
        """Build from ``{position: [responses]}``, e.g. ``{"sidewall_r": ["A1", "A3"]}``."""
        catalog = catalog or default_catalog()
        placements = []
        for position, responses in spec.items():
            by_type: dict[str, list[int]] = {}
            for r in responses:
                if r not in RESPONSES:
                    raise ConfigError(f"{position}: unknown response {r!r}; valid: {list(RESPONSES)}")
                t = catalog.type_of_response(r)
                by_type.setdefault(t.name, []).append(int(r[-1]))
            n = count if isinstance(count, int) else count.get(position, 1)
            placements += [Placement(position, t, tuple(ax), n) for t, ax in by_type.items()]
        return cls(tuple(placements))

    def __len__(self) -> int:
        return len(self.placements)

    def __iter__(self):
        return iter(self.placements)

    @property
    def key(self) -> str:
        """Canonical key, identical for identical configurations: ``crown:U:2x1|sidewall_r:A:13x1``."""
        return "|".join(f"{p.position}:{p.sensor}:{''.join(map(str, p.axes))}x{p.count}" for p in self.placements) or "empty"

    @classmethod
    def from_key(cls, key: str) -> "SensorSet":
        """The sensor set of a :attr:`key` (``position:type:AXESxCOUNT|…``, or ``empty``).

        The inverse of :attr:`key`: ``SensorSet.from_key(s.key) == s``.

        Raises
        ------
        ConfigError
            A key that is not of that form, or names an unknown position or bad axes.
        """
        text = str(key)
        if text == "empty":
            return cls(())
        placements = []
        for part in text.split("|"):
            try:
                position, sensor, rest = part.split(":")
                axes, count = rest.split("x")
                placements.append(Placement(position, sensor, tuple(int(a) for a in axes), int(count)))
            except (ValueError, ConfigError):
                raise ConfigError(f"{key!r} is not a sensor-set key such as 'crown:accelerometer:13x1'") from None
        return cls(tuple(placements))

    def describe(self, catalog: SensorCatalog | None = None) -> str:
        """Words for a design meeting: ``sidewall_r: accelerometer [A1, A3] ×1; crown: ...``."""
        catalog = catalog or default_catalog()
        return "; ".join(
            f"{p.position}: {p.sensor} [{', '.join(p.responses(catalog))}] ×{p.count}" for p in self.placements
        ) or "no sensors"

    def cost(self, catalog: SensorCatalog | None = None) -> float:
        """Total cost in euro."""
        catalog = catalog or default_catalog()
        return float(sum(p.cost(catalog) for p in self.placements))

    def channels(self, catalog: SensorCatalog | None = None) -> list[tuple[str, str, int]]:
        """(position, response, count) of every channel read."""
        catalog = catalog or default_catalog()
        return [(p.position, r, p.count) for p in self.placements for r in p.responses(catalog)]


@dataclass(frozen=True)
class Measurement:
    """What :func:`measure` returns.

    Attributes
    ----------
    values : ndarray
        Readings on the model's angle grid, same shape as the input.
    clipped : int
        Number of samples that hit the range.
    effective_samples : ndarray, shape (n_conditions,)
        Samples per revolution at the sensor's rate.
    """

    values: np.ndarray
    clipped: int
    effective_samples: np.ndarray


def measure(
    clean: np.ndarray,
    sensor: SensorType,
    *,
    axes: Iterable[int],
    spin_rad_s: np.ndarray,
    radius_m: np.ndarray,
    angle: np.ndarray,
    rng: np.random.Generator,
) -> Measurement:
    """Turn clean channels into what a sensor reports (see the module docstring).

    Parameters
    ----------
    clean : ndarray, shape (n_conditions, n_axes, n_samples)
        Clean responses of the axes read, SI units, on a uniform periodic grid.
    sensor : SensorType
    axes : iterable of int
        The axis number (1, 2, 3) of each entry of ``clean``'s second axis.
    spin_rad_s, radius_m : ndarray, shape (n_conditions,)
        Wheel spin Ω in rad/s and the liner radius R in m (for Ω²R and the
        revolution period).
    angle : ndarray, shape (n_samples,)
        The angle grid in rad, contact centre at 0 (for gravity's phase).
    rng : numpy.random.Generator
        Source of the noise; the caller's, so results are reproducible.

    Returns
    -------
    Measurement
        Never modifies ``clean``.
    """
    clean = np.asarray(clean, dtype=float)
    n_cond, n_axes, n = clean.shape
    axes = tuple(axes)
    spin = np.asarray(spin_rad_s, dtype=float).reshape(n_cond)
    radius = np.asarray(radius_m, dtype=float).reshape(n_cond)
    out = clean.copy()
    if sensor.gravity:
        # An accelerometer reads specific force a - g.  Axis 1 points inward (toward
        # the axle), so at the contact centre (bottom) it points up and reads +g;
        # axis 2 points forward there, and the point turns through the field.
        g = GRAVITY_M_S2
        shape = {1: g * np.cos(angle), 2: -g * np.sin(angle), 3: np.zeros_like(angle)}
        out += np.stack([shape[a] for a in axes])[None]
    clipped_mask = np.abs(out) > sensor.range
    clipped = int(clipped_mask.sum())
    if clipped:
        warnings.warn(
            f"{sensor.name}: {clipped} samples clipped at ±{sensor.range:g} {sensor.unit}",
            MeasurementWarning,
            stacklevel=2,
        )
        np.clip(out, -sensor.range, sensor.range, out=out)
    period = 2.0 * np.pi / np.maximum(spin, 1e-12)
    m = np.minimum(sensor.sample_rate_hz * period, n)  # sensor samples per revolution
    sd = sensor.noise + sensor.noise_rel_centripetal * spin**2 * radius
    # White noise of variance sd² at m samples/rev, band-limited and represented on
    # the n-point grid, has per-sample variance sd²; fine-grid white noise of
    # variance sd²·n/m truncated to m/2 harmonics has exactly that.
    scale = (sd * np.sqrt(n / m))[:, None, None]
    out += scale * rng.standard_normal(out.shape)
    spectrum = np.fft.rfft(out, axis=-1)
    harmonics = np.arange(spectrum.shape[-1])
    keep = harmonics[None, :] <= (m / 2.0)[:, None]
    spectrum *= keep[:, None, :]
    out = np.fft.irfft(spectrum, n=n, axis=-1)
    return Measurement(values=out, clipped=clipped, effective_samples=m)
