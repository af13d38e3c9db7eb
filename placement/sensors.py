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

import math
import numbers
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
    "parse_rate_suffix",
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
    power_uW : float
        Active power of one sensor at ``sample_rate_hz``, µW, before ``duty``
        (see :mod:`placement.power`).
    power_rate_exponent : float
        ``e`` of ``P(f) = power_uW · (f / sample_rate_hz)^e``: 1 for a front end whose
        current follows its output rate, 0 where a fixed load (a bridge's excitation,
        a probe's emitter, a ΣΔ modulator's fixed clock) dominates.
    bits_per_sample : int
        Bits one sample of one axis takes on the radio (the part's output word).
    duty : float
        Fraction of a revolution the sensor samples, in (0, 1]: 60/360 for a window
        of ±30° around the contact patch, 1.0 always on.
    power_per_axis : bool
        Whether ``power_uW`` is paid once per axis read (one bridge or one probe per
        axis) or once per sensor (a 3-axis MEMS die costs what one axis does).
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
    power_uW: float = 0.0
    power_rate_exponent: float = 1.0
    bits_per_sample: int = 16
    duty: float = 1.0
    power_per_axis: bool = False

    @property
    def responses(self) -> tuple[str, str, str]:
        """The responses of its three axes, e.g. ``("A1", "A2", "A3")``."""
        return tuple(f"{self.symbol}{i}" for i in (1, 2, 3))  # type: ignore[return-value]

    def cost(self, n_axes: int, count: int = 1) -> float:
        """Cost in euro of ``count`` sensors reading ``n_axes`` axes each."""
        return float(count) * (self.unit_cost + n_axes * self.axis_cost)

    def power_at(self, rate_hz: float) -> float:
        """Active power of one sensor (all its axes if not ``power_per_axis``) at ``rate_hz``, µW, before duty."""
        return float(self.power_uW) * (float(rate_hz) / self.sample_rate_hz) ** self.power_rate_exponent

    def at_rate(self, rate_hz: float) -> "SensorType":
        """This type sampled at ``rate_hz`` (Hz): :func:`measure` then band-limits at ``rate_hz / 2``
        and ``power_uW`` follows :meth:`power_at`, so a lower rate loses information and saves power."""
        return replace(self, sample_rate_hz=float(rate_hz), power_uW=self.power_at(rate_hz))


#: Power figures (docs/study-file.md, "Power and radio"; examples meant to be overridden).
#: Accelerometer: ADXL373 (±400 g MEMS), 19 µA at 2560 Hz ODR from 2.5 V = 47.5 µW,
#: scaled with the rate (e = 1) to the catalog's 10 kHz; the figure covers all 3 axes.
_ACC_UW = 19.0 * 2.5 * (10_000.0 / 2560.0)  # 185.5 µW
#: Strain: a 1 kΩ foil bridge excited at 1.0 V draws V²/R = 1000 µW, plus a 24-bit ΣΔ bridge
#: ADC (ADS1220/ADS1235 class) of order 1 mW (a few hundred µA at 3.3 V: order of
#: magnitude); one bridge and one conversion chain per axis gauge; rate-independent (e = 0).
_STRAIN_UW = 1.0**2 / 1_000.0 * 1e6 + 1_000.0  # 2000 µW
#: Displacement: TI LDC1612-class inductive sensing, ~3 mA while converting (TI SNOA954)
#: at 3.3 V; the coil is driven throughout a conversion, so e = 0; one coil per axis.
_DISP_UW = 9_900.0  # 3 mA × 3.3 V
#: Gated window around the contact patch: ±30°, triggered from the sensor's own previous
#: passage; the accelerometer runs always on (its radial reading is the module's trigger).
_WINDOW_DUTY = 60.0 / 360.0

_DEFAULTS: dict[str, SensorType] = {
    # PHYSICS.md: ≈ 2 m/s² plus ~1 % of Ω²R; a ±500 g part; 10 kHz resolves the
    # 7.6 ms contact passage at 70 km/h with ~76 samples.
    "accelerometer": SensorType("accelerometer", "A", "m/s²", 25.0, 10.0, 2.0, 0.01, 500 * GRAVITY_M_S2, 10_000.0,
                                power_uW=_ACC_UW, power_rate_exponent=1.0, bits_per_sample=12, duty=1.0, power_per_axis=False),
    # PHYSICS.md: ≈ 15 µε; a foil gauge on the liner reads a few per cent at most.
    "strain_gauge": SensorType("strain_gauge", "LE", "-", 10.0, 4.0, 15e-6, 0.0, 0.05, 5_000.0,
                               power_uW=_STRAIN_UW, power_rate_exponent=0.0, bits_per_sample=24, duty=_WINDOW_DUTY, power_per_axis=True),
    # PHYSICS.md: ≈ 0.02 mm; an optical probe across the cavity, ±40 mm, 4 kHz.
    "displacement": SensorType("displacement", "U", "m", 60.0, 30.0, 0.02e-3, 0.0, 0.04, 4_000.0,
                               power_uW=_DISP_UW, power_rate_exponent=0.0, bits_per_sample=28, duty=_WINDOW_DUTY, power_per_axis=True),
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
            changes = dict(changes)
            rate = changes.pop("sample_rate_hz", None)
            new = replace(base, **changes)
            if rate is not None:  # power_uW is at the type's own rate: a new rate alone rescales it
                new = replace(new, sample_rate_hz=float(rate)) if "power_uW" in changes else new.at_rate(rate)
            types[name] = new
        return SensorCatalog(types)


def default_catalog() -> SensorCatalog:
    """The catalog with PHYSICS.md's defaults."""
    return SensorCatalog()


@dataclass(frozen=True, order=True)
class Placement:
    """``count`` sensors of one type at one position, reading ``axes`` (subset of 1, 2, 3).

    The ``count`` sensors sit evenly around the circumference, so one revolution
    gives ``count`` contact passages.  ``sample_rate_hz`` (Hz) is the placement's own
    sampling rate; ``None`` takes the catalog's (:meth:`sensor_type`).
    """

    position: str
    sensor: str
    axes: tuple[int, ...]
    count: int = 1
    sample_rate_hz: float | None = None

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
        if self.sample_rate_hz is not None:
            rate = self.sample_rate_hz
            ok = isinstance(rate, numbers.Real) and not isinstance(rate, bool) and math.isfinite(rate) and rate > 0
            if not ok:
                raise ConfigError(f"{self.position}.{self.sensor}: sample_rate_hz must be a finite number > 0, got {self.sample_rate_hz!r}")
            object.__setattr__(self, "sample_rate_hz", float(rate))

    @property
    def key(self) -> str:
        """``position:type:AXESxCOUNT``, with ``@RATE`` (Hz) when the placement has its own rate."""
        base = f"{self.position}:{self.sensor}:{''.join(map(str, self.axes))}x{self.count}"
        return base if self.sample_rate_hz is None else f"{base}@{_rate_text(self.sample_rate_hz)}"

    def sensor_type(self, catalog: SensorCatalog) -> SensorType:
        """The catalog's type, at this placement's own rate where it has one (pass it to :func:`measure`)."""
        base = catalog[self.sensor]
        return base if self.sample_rate_hz is None else base.at_rate(self.sample_rate_hz)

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
        """Canonical key, identical for identical configurations: ``crown:displacement:2x1|sidewall_r:accelerometer:13x1``.

        A placement with its own rate ends in ``@<Hz>`` (``crown:accelerometer:13x1@2000``,
        :func:`parse_rate_suffix`); without one the key is what it always was.
        """
        return "|".join(p.key for p in self.placements) or "empty"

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
                token, rate = parse_rate_suffix(part)
                position, sensor, rest = token.split(":")
                axes, count = rest.split("x")
                placements.append(Placement(position, sensor, tuple(int(a) for a in axes), int(count), rate))
            except (ValueError, ConfigError):
                raise ConfigError(f"{key!r} is not a sensor-set key such as 'crown:accelerometer:13x1'") from None
        return cls(tuple(placements))

    def describe(self, catalog: SensorCatalog | None = None) -> str:
        """Words for a design meeting: ``sidewall_r: accelerometer [A1, A3] ×1; crown: ...`` (``… ×1 at 2000 Hz`` at a rate of its own)."""
        catalog = catalog or default_catalog()
        return "; ".join(
            f"{p.position}: {p.sensor} [{', '.join(p.responses(catalog))}] ×{p.count}" + ("" if p.sample_rate_hz is None else f" at {p.sample_rate_hz:g} Hz")
            for p in self.placements
        ) or "no sensors"

    def cost(self, catalog: SensorCatalog | None = None) -> float:
        """Total cost in euro."""
        catalog = catalog or default_catalog()
        return float(sum(p.cost(catalog) for p in self.placements))

    def channels(self, catalog: SensorCatalog | None = None) -> list[tuple[str, str, int]]:
        """(position, response, count) of every channel read."""
        catalog = catalog or default_catalog()
        return [(p.position, r, p.count) for p in self.placements for r in p.responses(catalog)]


def _rate_text(rate: float) -> str:
    # Integral rates without ".0" (2000, not 2000.0); others by repr, which float() reads back exactly.
    return str(int(rate)) if float(rate).is_integer() else repr(float(rate))


def parse_rate_suffix(token: str) -> tuple[str, float | None]:
    """Split a placement key's optional ``@<rate>`` suffix (Hz).

    Parameters
    ----------
    token : str
        One placement of a key, e.g. ``crown:accelerometer:13x1@2000``.

    Returns
    -------
    (str, float or None)
        The token without the suffix and the rate in Hz (``None`` without a suffix).

    Raises
    ------
    ConfigError
        A suffix that is not one finite number > 0 (``@``, ``@fast``, ``@0``, two ``@``).
    """
    head, sep, tail = str(token).partition("@")
    if not sep:
        return head, None
    try:
        rate = float(tail)
    except ValueError:
        rate = math.nan
    if "@" in tail or not math.isfinite(rate) or rate <= 0:
        raise ConfigError(f"{token!r}: the rate after '@' must be one number of Hz > 0, e.g. crown:accelerometer:13x1@2000")
    return head, rate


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
