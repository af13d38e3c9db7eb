"""The measurement and the feature cache: a set's channels as its sensors read them.

A placement of ``count`` sensors at one position puts them evenly around the
circumference, so one revolution gives ``count`` passages through the contact
patch.  Passage ``k`` of channel (position, response) is the clean channel
measured with its own noise realisation (:func:`placement.sensors.measure`: range
and clipping, noise, sampling rate); its characteristic values are extracted
(:func:`placement.features.extract_channel`) and the ``count`` passages' feature
vectors are averaged, NaN-aware.  Every passage is cached on first use, or made
ahead of the search by :meth:`MeasuredFeatures.extract_passages`; a
:class:`MeasuredFeatures` that reads some rows only (``rows_read``) is the feature
source of :meth:`placement.evaluate.Evaluator.with_signals`.

A placement at a rate of its own (``Placement.sample_rate_hz``, other than the
catalog's) is another measurement of the channel: its passages and blocks are
keyed ``(position, response, k, rate)``; at the catalog rate the key stays
``(position, response, k)``, so caches made before rates existed still match.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections import Counter
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np
import pandas as pd

from ..data import Signals
from ..errors import ConfigError, DataError, PlacementWarning
from ..features import extract_channel, feature_names, measurable_geometry
from ..fitting import fork_map
from ..names import POSITIONS, RESPONSES
from ..sensors import SensorCatalog, SensorSet, measure
from .settings import EvaluatorSettings

__all__ = ["MeasuredFeatures"]

#: Noise levels within this factor share one feature extraction (see ``MeasuredFeatures._extract``).
_SD_BAND = 1.25


@dataclass(frozen=True)
class _Block:
    """Features of one channel as measured by ``count`` sensors (or clean)."""

    names: tuple[str, ...]
    values: np.ndarray  # (n_conditions, n_features), read-only
    warnings: Counter


def _count_warnings(record: list[warnings.WarningMessage], into: Counter) -> None:
    """Count placement warnings by class; re-issue anything else."""
    for w in record:
        if issubclass(w.category, PlacementWarning):
            into[w.category.__name__] += 1
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _nanmean_stack(stack: np.ndarray) -> np.ndarray:
    """Mean over axis 0 of the finite entries; NaN where there are none (no RuntimeWarning)."""
    finite = np.isfinite(stack)
    n = finite.sum(axis=0)
    total = np.where(finite, stack, 0.0).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, total / np.maximum(n, 1), np.nan)


class MeasuredFeatures:
    """Measured features of every channel, per passage and per sensor count, cached.

    Parameters
    ----------
    signals : Signals
        The clean curves of every condition.
    catalog : SensorCatalog
        Sensor types (noise, range, rate).
    settings : EvaluatorSettings
        ``seed``, ``noise`` and ``windows`` are read.
    pool, val : ndarray of int
        Row indices of the search pool and the validation block; each draws its
        noise from its own stream.
    validation_seed : int
        Seed of the validation block's noise stream.

    Attributes
    ----------
    rows_read : ndarray of int or None
        Rows whose features are extracted (None: every row); the others are NaN.
    passages : dict
        ``(position, response, k)`` → features of passage ``k`` (``k = -1``: clean).
    blocks : dict
        ``(position, response, count)`` → features averaged over ``count`` passages.

    Raises
    ------
    DataError
        With ``settings.noise``, a condition whose wheel spin is unknown.
    """

    def __init__(
        self,
        signals: Signals,
        catalog: SensorCatalog,
        settings: EvaluatorSettings,
        pool: np.ndarray,
        val: np.ndarray,
        validation_seed: int,
    ) -> None:
        self.signals = signals
        self.catalog = catalog
        self.settings = settings
        self.pool = pool
        self.val = val
        self.validation_seed = validation_seed
        self._geometry = self._make_geometry()
        self._spin = self._geometry["spin_rad_s"].to_numpy(dtype=float)
        self._radius = self._geometry["liner_radius_m"].to_numpy(dtype=float)
        # Rows whose features are extracted (None: every row).  A feature source from
        # with_signals reads only the validation block: score_on uses no other row.
        self.rows_read: np.ndarray | None = None
        self.passages: dict[tuple[str, str, int], _Block] = {}
        self.blocks: dict[tuple[str, str, int], _Block] = {}

    def _make_geometry(self) -> pd.DataFrame:
        """What the extraction may read per condition: measurable spin and radius,
        plus the true derived lengths in oracle mode only."""
        sig = self.signals
        geometry = measurable_geometry(sig.derived, sig.conditions)
        if self.settings.noise and not np.isfinite(geometry["spin_rad_s"].to_numpy()).all():
            row = int(np.flatnonzero(~np.isfinite(geometry["spin_rad_s"].to_numpy()))[0])
            raise DataError(f"Evaluator: no spin_rad_s and no speed_kmh/slip_ratio at condition row {row}; the sensor noise needs the wheel spin")
        if self.settings.windows == "oracle":
            return sig.derived.assign(**{c: geometry[c].to_numpy() for c in geometry.columns})
        return geometry

    def _own_rate(self, response: str, rate: float | None) -> float | None:
        """``rate`` as a cache key's rate: None at the catalog's (the key then has no rate)."""
        if rate is None or float(rate) == float(self.catalog.type_of_response(response).sample_rate_hz):
            return None
        return float(rate)

    def passage(self, position: str, response: str, k: int, rate: float | None = None) -> _Block:
        """Features of passage ``k`` of a channel (``k = -1``: the clean curve) at ``rate`` Hz (None: the catalog's)."""
        rate = self._own_rate(response, rate) if k >= 0 else None  # a clean curve has no sampling rate
        key = (position, response, k) if rate is None else (position, response, k, rate)
        hit = self.passages.get(key)
        if hit is not None:
            return hit
        sig = self.signals
        clean = sig.sel(position, response)
        counts: Counter = Counter()
        if k < 0:
            # As features.extract does for the indices: the noise level is estimated per curve.
            names, values = self._extract(clean, position, response, None, counts)
        else:
            sensor = self.catalog.type_of_response(response)
            if rate is not None:
                sensor = sensor.at_rate(rate)  # as Placement.sensor_type: the band limit moves with the rate
            if self.settings.n_revolutions > 1:
                # The curve is the mean of n passages: independent white noise averages to sd/√n.
                shrink = 1.0 / math.sqrt(self.settings.n_revolutions)
                sensor = dataclasses.replace(sensor, noise=sensor.noise * shrink, noise_rel_centripetal=sensor.noise_rel_centripetal * shrink)
            reading = np.empty(clean.shape, dtype=float)
            # The pool and the validation block draw their noise from separate streams,
            # so the validation readings are independent of everything the search saw.
            for rows, stream in ((self.pool, self.settings.seed), (self.val, self.validation_seed)):
                if not rows.size or (self.rows_read is not None and not np.isin(rows, self.rows_read).all()):
                    # Draws are per block (pool, validation), so a block is measured whole or not at all.
                    reading[rows] = np.nan
                    continue
                seed = np.random.SeedSequence([stream, POSITIONS.index(position), RESPONSES.index(response), k])
                with warnings.catch_warnings(record=True) as record:
                    warnings.simplefilter("always")
                    part = measure(
                        clean[rows, None, :],
                        sensor,
                        axes=(int(response[-1]),),
                        spin_rad_s=self._spin[rows],
                        radius_m=self._radius[rows],
                        angle=sig.angle,
                        rng=np.random.default_rng(seed),
                    )
                _count_warnings(record, counts)
                reading[rows] = part.values[:, 0, :]
            sd = sensor.noise + sensor.noise_rel_centripetal * self._spin**2 * self._radius
            names, values = self._extract(reading, position, response, sd, counts)
        values.setflags(write=False)
        block = _Block(tuple(names), values, counts)
        self.passages[key] = block
        return block

    def extract_passages(self, channels: Iterable[tuple[str, str, int]], *, processes: int = 1) -> int:
        """Measure and extract, ahead of the search, every passage these channels can need.

        A set's channels are otherwise measured and extracted on first use, in the
        main thread, between fits.  Given every (position, response, largest count)
        the search space can reach, the passages are made here at once, in
        ``processes`` forked processes side by side (Linux; elsewhere, or with one
        process, in this one), and the search finds them cached; search workers
        forked afterwards inherit them.  Each passage is the same deterministic
        computation from its own seed wherever it runs, so the features are the
        same bit for bit.  A passage that fails is left to its first use, which
        raises the error there.

        Returns
        -------
        int
            Passages made here (those not cached already).
        """
        ks = (lambda c: range(int(c))) if self.settings.noise else (lambda c: (-1,) if int(c) > 0 else ())
        # A channel may carry a fourth entry, its rate (SearchSpace.channels); keys as in passage().
        keys = set()
        for p, r, c, *rate in channels:
            own = self._own_rate(r, rate[0]) if rate and self.settings.noise else None
            keys |= {(p, r, k) if own is None else (p, r, k, own) for k in ks(c)}
        keys = sorted(keys - set(self.passages), key=lambda key: (key[:3], key[3:]))

        def made(key: tuple) -> _Block | None:
            try:
                return self.passage(*key)
            except Exception:  # left to the first use, which raises it where the set is named
                return None

        for key, block in zip(keys, fork_map(made, keys, processes)):
            if block is not None:
                block.values.setflags(write=False)  # unpickled arrays are writeable
                self.passages[key] = block
        return len(keys)

    def _extract(
        self, curves: np.ndarray, position: str, response: str, sd: np.ndarray | None, counts: Counter
    ) -> tuple[list[str], np.ndarray]:
        """Features of one channel's curves; ``sd`` the per-condition noise level or None.

        The extractor takes one noise level per call, while an accelerometer's grows
        with Ω²R.  Conditions are grouped into bands of noise level within a factor
        :data:`_SD_BAND` and each band is extracted with its largest level, so the
        significance threshold is never below a curve's own noise and at most 25 %
        above it.
        """
        sig = self.signals
        kwargs = {"position": position, "response": response, "angle": sig.angle, "warn": False, "windows": self.settings.windows}
        # The bands and their noise levels come from every row, so a row's features do not
        # depend on which rows are read; each curve is extracted on its own.
        if sd is None or np.ptp(sd) <= 1e-12 * np.max(sd):
            band = np.zeros(len(curves), dtype=int)
            levels = {0: None if sd is None else float(np.max(sd))}
        else:
            band = np.floor(np.log(sd / np.min(sd)) / np.log(_SD_BAND)).astype(int)
            levels = {int(b): float(sd[band == b].max()) for b in np.unique(band)}
        read = np.ones(len(curves), dtype=bool)
        if self.rows_read is not None:
            read[:] = False
            read[self.rows_read] = True
        values = None
        names: list[str] = []
        for b, level in levels.items():
            rows = np.flatnonzero((band == b) & read)
            if not rows.size:
                continue
            whole = rows.size == len(curves)
            names, part, found = extract_channel(
                curves if whole else curves[rows],
                derived=self._geometry if whole else self._geometry.iloc[rows].reset_index(drop=True),
                noise_sd=level,
                **kwargs,
            )
            counts["FeatureWarning"] += int(sum(found.values()))
            if whole:
                return list(names), np.array(part, dtype=float)
            if values is None:
                values = np.full((len(curves), len(names)), np.nan)
            values[rows] = part
        if values is None:  # no row read
            names = feature_names(position, response)
            values = np.full((len(curves), len(names)), np.nan)
        return list(names), values

    def block(self, position: str, response: str, count: int, rate: float | None = None) -> _Block:
        """Features of a channel read by ``count`` sensors at ``rate`` Hz (None: the catalog's), averaged over passages."""
        count = 0 if not self.settings.noise else count
        rate = self._own_rate(response, rate) if count else None
        key = (position, response, count) if rate is None else (position, response, count, rate)
        hit = self.blocks.get(key)
        if hit is not None:
            return hit
        if count == 0:
            block = self.passage(position, response, -1)
        else:
            parts = [self.passage(position, response, k, rate) for k in range(count)]
            if count == 1:
                block = parts[0]
            else:
                values = _nanmean_stack(np.stack([p.values for p in parts]))
                values.setflags(write=False)
                block = _Block(parts[0].names, values, sum((p.warnings for p in parts), Counter()))
        self.blocks[key] = block
        return block

    def check(self, sensor_set: SensorSet) -> list[tuple]:
        """The set's (position, response, count) channels, each checked to be in the data.

        A placement at a rate other than the catalog's gives (position, response,
        count, rate Hz) instead.

        Raises
        ------
        ConfigError
            Not a :class:`SensorSet`, an empty set, or a channel the data does not have.
        """
        if not isinstance(sensor_set, SensorSet):
            raise ConfigError(f"Evaluator.evaluate: expected a SensorSet, got {type(sensor_set).__name__}")
        if len(sensor_set) == 0:
            raise ConfigError("Evaluator.evaluate: empty sensor set; add at least one placement")
        channels = [
            (p.position, r, p.count) if (own := self._own_rate(r, p.sample_rate_hz)) is None else (p.position, r, p.count, own)
            for p in sensor_set.placements
            for r in p.responses(self.catalog)
        ]
        have = set(self.signals.channels)
        for position, response, *_ in channels:
            if (position, response) not in have:
                raise ConfigError(
                    f"Evaluator.evaluate: channel {position} {response} is not in the data; "
                    f"available: {[f'{p} {r}' for p, r in self.signals.channels]}"
                )
        return channels

    def feature_table(self, sensor_set: SensorSet) -> pd.DataFrame:
        """Measured features of a sensor set, one row per condition (NaN where not found).

        Returns
        -------
        DataFrame, shape (n_conditions, n_features)
            Columns are feature names, in channel order.
        """
        blocks = [self.block(*ch) for ch in self.check(sensor_set)]
        return pd.DataFrame(
            np.hstack([b.values for b in blocks]), columns=[n for b in blocks for n in b.names]
        )

    def gather(self, channels: list[tuple]) -> tuple[list[str], list[tuple[str, Any]], np.ndarray, Counter]:
        """Feature matrix of checked ``channels``: column names, tags, values and warnings.

        Returns
        -------
        names : list of str
            Feature names, in channel order.
        tags : list of (str, int)
            Per column what its values depend on: its name and how many sensors read
            it (0 without noise), ``"<count>@<rate>"`` at a rate of its own; the key
            of every fit cache.
        X : ndarray, shape (n_conditions, n_columns)
        counts : Counter
            Warnings of the measurement and the extraction, by class name.
        """
        blocks = [self.block(*ch) for ch in channels]
        names = [n for b in blocks for n in b.names]
        # What a column's values depend on: its name, how many sensors read it, and at what rate.
        noise = self.settings.noise
        tags = [(n, (c if len(ch) == 3 else f"{c}@{ch[3]:g}") if noise else 0) for ch, b in zip(channels, blocks) for c in (ch[2],) for n in b.names]
        X = np.hstack([b.values for b in blocks]) if blocks else np.empty((len(self.signals), 0))
        counts: Counter = sum((b.warnings for b in blocks), Counter())
        return names, tags, X, counts
