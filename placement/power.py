"""What a sensor set draws and sends: power, radio rate, and the speed a harvester carries it from.

An in-tire module has no wire.  It runs on a battery or an energy harvester and sends
over a low-power radio (BLE class), so a set that is cheap and accurate but draws
milliwatts, or sends more than the link carries, is one a tire engineer rejects.  This
module prices a :class:`~placement.sensors.SensorSet` in those terms; it is a bottom
floor (it imports only ``sensors``, ``errors`` and ``names``) and holds pure functions.

Power (:func:`power_uW`), µW, averaged over a revolution
    Each placement draws ``count × P(f) × duty × (n_axes if power_per_axis else 1)``
    with ``P(f) = power_uW · (f / f_ref)^e`` (:meth:`SensorType.power_at`): ``f`` the
    placement's rate, ``f_ref`` the type's catalog rate, ``e`` its
    ``power_rate_exponent``.  ``e = 1``: the front end's current follows its output
    rate (a duty-cycled MEMS or ADC); ``e = 0``: a fixed load dominates (a bridge's
    excitation, a probe's emitter or coil drive, a ΣΔ modulator on a fixed clock).
    ``duty`` is the fraction of the revolution the sensor is on (gated around the
    contact patch by its trigger; the bridge's excitation is pulsed with it).  A 3-axis
    MEMS die reads its axes through one front end, so its figure is per sensor; a
    strain gauge per axis is a bridge of its own, and a displacement probe per axis a
    coil or emitter of its own, so theirs is per axis.  The microcontroller and the
    radio are not counted: they are the same for every set (a constant the study's
    power budget should leave room for).

Radio (:func:`radio_kbps`), kbit/s
    ``raw``: every sample of the gated window is sent.  At rate ``f`` one revolution
    holds ``f / n_rev`` samples (``n_rev`` revolutions per second), ``duty`` of them in
    the window, for every axis and every one of ``count`` sensors; ``n_rev`` times a
    second that is ``f · duty · n_axes · count · bits_per_sample`` bit/s: the speed
    cancels.  ``features``: the module computes the characteristic values on board and
    sends ``n_features × bits_per_feature`` (32: one float32 each, 16 for a scaled
    integer) per estimate, at the set's update rate (``min(count) · n_rev`` as in
    :func:`placement.robustness.update_hz`, unless given).  For context, a BLE 1M PHY
    carries ~1 Mbit/s on the air and a few hundred kbit/s of application data in
    practice, less with a slow connection interval; the link is a constraint of the
    study (``search.max_radio_kbps``), not a catalog field.

Harvest speed (:func:`harvest_speed_kmh`), km/h
    The lowest speed at which a harvester curve ``{speed_kmh: µW}`` supplies the set's
    power: piecewise-linear between the curve's points, linear from 0 µW at 0 km/h to
    the first point (a piezoelectric harvester gives a roughly fixed energy per
    contact passage, so its power grows with passages per second, and nothing at
    standstill), and ``inf`` above the last point (no speed on the curve supplies it;
    a harvester's output is not extrapolated beyond where it was measured).  The
    default curve is an order of magnitude from the literature, not a part: in-tire
    piezoelectric and electrostatic harvesters deliver ~10 µW to a few 100 µW at
    30–100 km/h (Löhndorf et al. 2007, Infineon, PowerMEMS: ~10 µW average for a TPMS
    from a MEMS harvester; Esmaeeli et al. 2019 and Kubba & Jiang 2014, reviews of
    in-tire energy harvesting).

Revolutions per second use the nominal rolling radius
:data:`placement.names.NOMINAL_ROLLING_RADIUS_M`, the constant
:func:`placement.robustness.revolutions_per_s` uses (robustness sits above this floor,
so the formula is restated here from the constant, and a test keeps the two equal).
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Literal, Mapping

from .errors import ConfigError
from .names import NOMINAL_ROLLING_RADIUS_M
from .sensors import Placement, SensorCatalog, SensorSet, default_catalog

__all__ = [
    "DEFAULT_HARVEST_UW",
    "DEFAULT_BITS_PER_FEATURE",
    "RADIO_MODES",
    "placement_rate_hz",
    "placement_power_uW",
    "power_uW",
    "radio_kbps",
    "harvest_speed_kmh",
    "harvest_curve_problem",
    "energy_metrics",
]

#: Harvester output, µW, by speed, km/h: an order of magnitude for an in-tire
#: piezoelectric harvester (see the module docstring), to be replaced by the part's curve.
DEFAULT_HARVEST_UW: Mapping[float, float] = MappingProxyType({30.0: 50.0, 60.0: 150.0, 100.0: 300.0})

#: Bits per characteristic value sent in ``features`` mode: one float32.
DEFAULT_BITS_PER_FEATURE = 32

RADIO_MODES: tuple[str, ...] = ("features", "raw")


def _revolutions_per_s(speed_kmh: float) -> float:
    """Wheel revolutions per second at ``speed_kmh`` on the nominal rolling radius (1/s)."""
    return float(speed_kmh) / 3.6 / (2.0 * math.pi * NOMINAL_ROLLING_RADIUS_M)


def placement_rate_hz(placement: Placement, catalog: SensorCatalog, sample_rates: Mapping[str, float] | None = None) -> float:
    """The rate a placement samples at, Hz.

    Its own ``sample_rate_hz`` first, then ``sample_rates[type]``, then the catalog's.
    """
    if placement.sample_rate_hz is not None:
        return float(placement.sample_rate_hz)
    if sample_rates and placement.sensor in sample_rates:
        rate = float(sample_rates[placement.sensor])
        if not (math.isfinite(rate) and rate > 0):
            raise ConfigError(f"sample_rates.{placement.sensor}: must be a number of Hz > 0, got {sample_rates[placement.sensor]!r}")
        return rate
    return float(catalog[placement.sensor].sample_rate_hz)


def placement_power_uW(placement: Placement, catalog: SensorCatalog, sample_rates: Mapping[str, float] | None = None) -> float:
    """Mean power of one placement over a revolution, µW (see the module docstring).

    ``count × P(f) × duty``, times the axes read where the type's power is per axis.
    """
    sensor = catalog[placement.sensor]
    if not 0.0 < sensor.duty <= 1.0:
        raise ConfigError(f"sensors.{sensor.name}.duty: must be in (0, 1], got {sensor.duty!r}; 60/360 = 0.1667 for a ±30° window")
    per_sensor = sensor.power_at(placement_rate_hz(placement, catalog, sample_rates)) * sensor.duty
    return placement.count * per_sensor * (len(placement.axes) if sensor.power_per_axis else 1)


def power_uW(
    sensor_set: SensorSet, catalog: SensorCatalog | None = None, sample_rates: Mapping[str, float] | None = None
) -> float:
    """Mean power the set's sensors draw, µW.

    Parameters
    ----------
    sensor_set : SensorSet
    catalog : SensorCatalog, optional
        The study's catalog (default: :func:`~placement.sensors.default_catalog`).
    sample_rates : mapping of str to float, optional
        Rate per sensor type, Hz, for placements without their own rate; the
        catalog's otherwise.

    Returns
    -------
    float
        Sum over placements of ``count × P(f) × duty`` (× axes read for a type whose
        power is per axis), µW; 0 for the empty set.
    """
    catalog = catalog or default_catalog()
    return float(sum(placement_power_uW(p, catalog, sample_rates) for p in sensor_set))


def radio_kbps(
    sensor_set: SensorSet,
    catalog: SensorCatalog | None,
    speed_kmh: float,
    *,
    mode: Literal["features", "raw"],
    n_features: int | None = None,
    update_hz: float | None = None,
    bits_per_feature: int = DEFAULT_BITS_PER_FEATURE,
    sample_rates: Mapping[str, float] | None = None,
) -> float:
    """Radio payload the set needs, kbit/s (1 kbit = 1000 bit).

    Parameters
    ----------
    sensor_set : SensorSet
    catalog : SensorCatalog or None
        None: the default catalog.
    speed_kmh : float
        Vehicle speed, km/h, > 0 (sets the revolutions per second of ``features``
        mode; ``raw`` does not depend on it, see the module docstring).
    mode : {"features", "raw"}
        ``raw``: ``Σ f · duty · n_axes · count · bits_per_sample``; ``features``:
        ``n_features · bits_per_feature · update_hz``.
    n_features : int, optional
        Characteristic values sent per estimate (``features`` mode: required, ≥ 0),
        e.g. the estimator's selected features over all targets.
    update_hz : float, optional
        Estimates per second, Hz (``features`` mode); default ``min(count) ·``
        revolutions per second at ``speed_kmh`` over the set's placements, as
        :func:`placement.robustness.update_hz` gives without a feature selection.
    bits_per_feature : int
        Bits per characteristic value, default 32 (float32).
    sample_rates : mapping of str to float, optional
        As for :func:`power_uW`.

    Returns
    -------
    float
        kbit/s; 0 for the empty set.

    Raises
    ------
    ConfigError
        An unknown mode, a speed that is not > 0, or ``features`` without ``n_features``.
    """
    catalog = catalog or default_catalog()
    if mode not in RADIO_MODES:
        raise ConfigError(f"radio_mode: must be one of {', '.join(RADIO_MODES)}, got {mode!r}")
    if not (math.isfinite(float(speed_kmh)) and speed_kmh > 0):
        raise ConfigError(f"speed_kmh: must be a number of km/h > 0, got {speed_kmh!r}")
    if len(sensor_set) == 0:
        return 0.0
    if mode == "raw":
        bits_per_s = 0.0
        for p in sensor_set:
            sensor = catalog[p.sensor]
            bits_per_s += placement_rate_hz(p, catalog, sample_rates) * sensor.duty * len(p.axes) * p.count * sensor.bits_per_sample
        return bits_per_s / 1000.0
    if n_features is None or int(n_features) < 0:
        raise ConfigError(f"n_features: radio mode 'features' needs the number of characteristic values sent per estimate (>= 0), got {n_features!r}")
    if int(bits_per_feature) < 1:
        raise ConfigError(f"bits_per_feature: must be >= 1, got {bits_per_feature!r}; 32 for float32, 16 for a scaled integer")
    if update_hz is None:
        update_hz = min(p.count for p in sensor_set) * _revolutions_per_s(speed_kmh)
    return int(n_features) * int(bits_per_feature) * float(update_hz) / 1000.0


def harvest_curve_problem(harvest_uW: Mapping[float, float]) -> str | None:
    """What is wrong with a harvester curve ``{speed_kmh: µW}``, or None.

    A curve needs at least 2 points, speeds finite and > 0, powers finite, ≥ 0 and
    non-decreasing with speed (a harvester does not give less at a higher speed on the
    curve the study assumes).  The points are read by ascending speed, whatever their
    order in the mapping.
    """
    if not isinstance(harvest_uW, Mapping) or len(harvest_uW) < 2:
        return f"needs at least 2 points speed_kmh: µW, got {harvest_uW!r}; e.g. {{30: 50, 60: 150, 100: 300}}"
    points = list(harvest_uW.items())
    for v, p in points:
        for x in (v, p):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                return f"speeds and powers must be finite numbers, got {v!r}: {p!r}"
        if v <= 0:
            return f"speeds must be > 0 km/h, got {v!r}; the curve starts at 0 µW at 0 km/h by itself"
        if p < 0:
            return f"powers must be >= 0 µW, got {v!r}: {p!r}"
    points.sort()
    for (v0, p0), (v1, p1) in zip(points, points[1:]):
        if v1 <= v0:  # a mapping has each key once; 30 and 30.0 are one speed
            return f"lists the speed {v1!r} twice; give each speed once"
        if p1 < p0:
            return f"power must not fall as speed rises, got {v0!r}: {p0!r} then {v1!r}: {p1!r}"
    return None


def harvest_speed_kmh(power_uW: float, harvest_uW: Mapping[float, float] = DEFAULT_HARVEST_UW) -> float:
    """The lowest speed at which the harvester supplies ``power_uW``, km/h.

    Parameters
    ----------
    power_uW : float
        The set's mean power, µW (:func:`power_uW`).
    harvest_uW : mapping of float to float
        Harvester output, µW, by speed, km/h (see :func:`harvest_curve_problem`);
        default :data:`DEFAULT_HARVEST_UW`.

    Returns
    -------
    float
        Piecewise-linear inverse of the curve extended by (0 km/h, 0 µW): the first
        speed where it reaches ``power_uW``; 0 for ``power_uW <= 0``; ``inf`` above the
        curve's last point (never supplied); NaN for a NaN power.

    Raises
    ------
    ConfigError
        An invalid curve.
    """
    problem = harvest_curve_problem(harvest_uW)
    if problem is not None:
        raise ConfigError(f"harvest_uW: {problem}")
    power = float(power_uW)
    if math.isnan(power):
        return math.nan
    if power <= 0.0:
        return 0.0
    points = [(0.0, 0.0)] + sorted((float(v), float(p)) for v, p in harvest_uW.items())
    for (v0, p0), (v1, p1) in zip(points, points[1:]):
        if p1 >= power:  # p0 < power here (the earlier segment did not reach it), so p1 > p0
            return v0 + (power - p0) / (p1 - p0) * (v1 - v0)
    return math.inf


def energy_metrics(
    sensor_set: SensorSet,
    catalog: SensorCatalog | None,
    *,
    speed_kmh: float,
    mode: Literal["features", "raw"],
    n_features: int,
    update_hz: float,
    bits_per_feature: int = DEFAULT_BITS_PER_FEATURE,
    harvest_uW: Mapping[float, float] = DEFAULT_HARVEST_UW,
) -> dict[str, float]:
    """A set's power, radio rates in both modes and harvest speed, as the trials and reports name them.

    Parameters
    ----------
    sensor_set : SensorSet
        Placements at their own rate where they have one (``Placement.sample_rate_hz``).
    catalog : SensorCatalog or None
    speed_kmh : float
        Speed of the radio rate (``search.update_speed_kmh``), km/h.
    mode : {"features", "raw"}
        The study's radio mode: which of the two rates is ``radio_kbps``.
    n_features : int
        Distinct characteristic values the estimator uses over all targets (sent once per estimate).
    update_hz : float
        Estimates per second, Hz (:func:`placement.robustness.update_hz`); NaN when
        the estimator uses no placement, which makes the features rate NaN.
    bits_per_feature : int
    harvest_uW : mapping of float to float
        The harvester curve, µW by km/h.

    Returns
    -------
    dict
        ``power_uW`` (µW), ``radio_kbps_features``, ``radio_kbps_raw`` and
        ``radio_kbps`` (the mode's, kbit/s), ``harvest_speed_kmh`` (km/h; inf: never).
    """
    power = power_uW(sensor_set, catalog)
    raw = radio_kbps(sensor_set, catalog, speed_kmh, mode="raw")
    if math.isfinite(float(update_hz)):
        feats = radio_kbps(sensor_set, catalog, speed_kmh, mode="features", n_features=n_features, update_hz=update_hz, bits_per_feature=bits_per_feature)
    else:
        feats = math.nan
    return {
        "power_uW": power,
        "radio_kbps": feats if mode == "features" else raw,
        "radio_kbps_features": feats,
        "radio_kbps_raw": raw,
        "harvest_speed_kmh": harvest_speed_kmh(power, harvest_uW),
    }
