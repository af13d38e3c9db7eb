"""The flat encoding of a sensor space, which every trial sees in full.

For each allowed (position, type) cell an integer ``n_<position>_<type>`` in
``[0, max_count]`` and a categorical ``axes_<position>_<type>`` over the allowed
non-empty axis subsets (``"1"``, ``"13"``, …), so NSGA-II's crossover and TPE's
density models work on the same parameters in every trial.  A type listed in
``space.sample_rates`` adds a categorical ``rate_<position>_<type>`` over its rates
(Hz) to each of its cells; a space without rates has exactly the parameters it had
before rates existed, so its trials and numbers are unchanged.  A placement at its
catalog rate decodes without a rate of its own (its key has no ``@rate``), so a set
the space reaches at the catalog rate is the same set as a baseline written without one.  A cell with count 0
ignores its axes, so several parameter vectors decode to one sensor set; the
objective answers such duplicates from its cache keyed by the set's
``config_key`` (:mod:`placement.search.objective`).
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping

import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution, IntDistribution

from ..config import SpaceConfig
from ..errors import ConfigError
from ..names import POSITIONS
from ..sensors import Placement, SensorCatalog, SensorSet, default_catalog

__all__ = ["SearchSpace", "space_from_distributions"]


@dataclass(frozen=True)
class SearchSpace:
    """The flat encoding of a sensor space.

    Parameters
    ----------
    cells : tuple of (position, type)
        The (position, sensor type) pairs a configuration may fill, vocabulary order.
    max_count : mapping position → int
        Largest count per position (>= 1 for every position in ``cells``).
    axes : mapping type → tuple of str
        Allowed axis subsets per type, as strings such as ``"13"``.
    rates : mapping type → tuple of float, optional
        Searched sample rates per type, Hz, ascending; a type not listed keeps its
        catalog rate and has no rate parameter.
    catalog_rates : mapping type → float, optional
        The catalog's rate of each type in ``rates``, Hz: a placement decoded at
        this rate gets no rate of its own, and a placement without one encodes to it.
    """

    cells: tuple[tuple[str, str], ...]
    max_count: Mapping[str, int]
    axes: Mapping[str, tuple[str, ...]]
    rates: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    catalog_rates: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def from_config(cls, space: SpaceConfig, catalog: SensorCatalog | None = None) -> "SearchSpace":
        """The encoding of a study file's ``space:`` section (``catalog``: the rates' reference, default catalog if None)."""
        cells = tuple(space.cells())
        types = {t for _, t in cells}
        rates = {t: tuple(float(r) for r in rs) for t, rs in space.sample_rates.items() if t in types}
        if rates and catalog is None:
            catalog = default_catalog()
        return cls(
            cells=cells,
            max_count={p: space.count_limit(p) for p, _ in cells},
            axes={t: tuple(space.axis_options(t)) for _, t in cells},
            rates=rates,
            catalog_rates={t: float(catalog[t].sample_rate_hz) for t in rates} if rates else {},
        )

    # names -------------------------------------------------------------------
    @staticmethod
    def count_name(position: str, sensor: str) -> str:
        """The count parameter of a cell, ``n_<position>_<type>``."""
        return f"n_{position}_{sensor}"

    @staticmethod
    def axes_name(position: str, sensor: str) -> str:
        """The axes parameter of a cell, ``axes_<position>_<type>``."""
        return f"axes_{position}_{sensor}"

    @staticmethod
    def rate_name(position: str, sensor: str) -> str:
        """The sample-rate parameter of a cell whose type has searched rates, ``rate_<position>_<type>``."""
        return f"rate_{position}_{sensor}"

    def default_rate(self, sensor: str) -> float | None:
        """The rate a new placement of ``sensor`` gets, Hz: None (the catalog's) where the catalog rate is searched or the type has no rates, else the listed rate nearest the catalog's."""
        rates = self.rates.get(sensor)
        if not rates:
            return None
        ref = self.catalog_rates.get(sensor)
        if ref is not None and ref in rates:
            return None
        return min(rates, key=lambda r: (abs(r - ref), -r)) if ref is not None else rates[-1]

    def _own_rate(self, sensor: str, rate: Any) -> float | None:
        """A decoded rate as a placement's own: None at the catalog rate (its key then has no ``@rate``)."""
        r = float(rate)
        return None if self.catalog_rates.get(sensor) == r else r

    def _rate_param(self, placement: Placement) -> float:
        """The rate parameter value of a placement (its own, else the catalog's, else the nearest listed)."""
        rates = self.rates[placement.sensor]
        r = placement.sample_rate_hz if placement.sample_rate_hz is not None else self.catalog_rates.get(placement.sensor, rates[-1])
        return r if r in rates else min(rates, key=lambda x: (abs(x - r), -x))

    def distributions(self) -> dict[str, Any]:
        """optuna distributions of every parameter, in suggestion order."""
        out: dict[str, Any] = {}
        for p, t in self.cells:
            out[self.count_name(p, t)] = IntDistribution(0, self.max_count[p])
            out[self.axes_name(p, t)] = CategoricalDistribution(list(self.axes[t]))
            if t in self.rates:
                out[self.rate_name(p, t)] = CategoricalDistribution(list(self.rates[t]))
        return out

    def signature(self) -> str:
        """A stable text of the encoding; a resumed study must have the same one."""
        return json.dumps({k: repr(v) for k, v in self.distributions().items()}, sort_keys=True)

    def channels(self, catalog: SensorCatalog) -> list[tuple]:
        """(position, response, largest count) of every channel a set of this space can read.

        A searched rate other than the catalog's adds (position, response, largest
        count, rate Hz): the channel measured at that rate is another channel.
        """
        most: dict[tuple, int] = {}
        for p, t in self.cells:
            if self.max_count[p] < 1:
                continue
            own = [self._own_rate(t, r) for r in self.rates[t]] if t in self.rates else [None]
            for axes in self.axes[t]:
                for r in Placement(p, t, tuple(int(a) for a in axes), self.max_count[p]).responses(catalog):
                    for rate in own:
                        key = (p, r) if rate is None else (p, r, rate)
                        most[key] = max(most.get(key, 0), self.max_count[p])
        return [(k[0], k[1], c, *k[2:]) for k, c in most.items()]

    # coding ------------------------------------------------------------------
    def decode(self, params: Mapping[str, Any]) -> SensorSet:
        """The sensor set of a parameter vector (cells with count 0 are empty)."""
        placements = []
        for p, t in self.cells:
            n = int(params[self.count_name(p, t)])
            if n > 0:
                rate = self._own_rate(t, params[self.rate_name(p, t)]) if t in self.rates else None
                placements.append(Placement(p, t, tuple(int(a) for a in str(params[self.axes_name(p, t)])), n, rate))
        return SensorSet(tuple(placements))

    def encode(self, sensor_set: SensorSet) -> dict[str, Any]:
        """A parameter vector that decodes to ``sensor_set`` (for ``enqueue_trial``).

        Raises
        ------
        ConfigError
            A placement outside the space (position/type not allowed, axes not
            allowed, count above the limit).
        """
        params: dict[str, Any] = {}
        for p, t in self.cells:
            params[self.count_name(p, t)] = 0
            params[self.axes_name(p, t)] = self.axes[t][-1]
            if t in self.rates:
                params[self.rate_name(p, t)] = self._rate_param(Placement(p, t, (1,), 1, self.default_rate(t)))
        for pl in sensor_set:
            axes = "".join(map(str, pl.axes))
            if (pl.position, pl.sensor) not in self.cells:
                raise ConfigError(f"{pl.position}: {pl.sensor} is not in the search space; allow it in space.positions/space.types")
            if axes not in self.axes[pl.sensor]:
                raise ConfigError(f"{pl.position}: axes {axes} of {pl.sensor} are not allowed; add them to space.axes.{pl.sensor}")
            if pl.count > self.max_count[pl.position]:
                raise ConfigError(f"{pl.position}: count {pl.count} exceeds space.max_count {self.max_count[pl.position]}")
            params[self.count_name(pl.position, pl.sensor)] = pl.count
            params[self.axes_name(pl.position, pl.sensor)] = axes
            if pl.sensor in self.rates:
                # A rate outside the list (a baseline at its catalog rate) encodes to the nearest
                # listed one; the baseline itself is evaluated outside the study (pipeline).
                params[self.rate_name(pl.position, pl.sensor)] = self._rate_param(pl)
        return params

    def suggest(self, trial: optuna.Trial) -> SensorSet:
        """Ask the trial for every parameter (all of them, always) and decode."""
        params: dict[str, Any] = {}
        for p, t in self.cells:
            params[self.count_name(p, t)] = trial.suggest_int(self.count_name(p, t), 0, self.max_count[p])
            params[self.axes_name(p, t)] = trial.suggest_categorical(self.axes_name(p, t), list(self.axes[t]))
            if t in self.rates:
                params[self.rate_name(p, t)] = trial.suggest_categorical(self.rate_name(p, t), list(self.rates[t]))
        return self.decode(params)

    # size ----------------------------------------------------------------------
    def n_configurations(self) -> int:
        """Number of distinct sensor sets, the empty one included."""
        return math.prod(1 + self.max_count[p] * len(self.axes[t]) * len(self.rates.get(t, (None,))) for p, t in self.cells)

    def enumerate(self, *, limit: int = 2_000_000) -> Iterator[SensorSet]:
        """Every distinct non-empty sensor set (for exhaustive references).

        Raises
        ------
        ConfigError
            More than ``limit`` configurations.
        """
        total = self.n_configurations()
        if total > limit:
            raise ConfigError(f"space: {total} configurations, more than the {limit} that may be enumerated; shrink the space")
        options = []
        for p, t in self.cells:
            own = [self._own_rate(t, r) for r in self.rates[t]] if t in self.rates else [None]
            cell = [None] + [
                Placement(p, t, tuple(int(a) for a in ax), n, rate) for n in range(1, self.max_count[p] + 1) for ax in self.axes[t] for rate in own
            ]
            options.append(cell)
        for combo in itertools.product(*options):
            placements = tuple(c for c in combo if c is not None)
            if placements:
                yield SensorSet(placements)


def space_from_distributions(distributions: Mapping[str, BaseDistribution]) -> SearchSpace | None:
    """A :class:`SearchSpace` read back from a trial's flat parameters (None: not this encoding)."""
    cells, max_count, axes, rates = [], {}, {}, {}
    for name, dist in distributions.items():
        if not name.startswith("n_") or not isinstance(dist, IntDistribution):
            continue
        rest = name[2:]
        position = next((p for p in POSITIONS if rest.startswith(p + "_")), None)
        if position is None:
            continue
        sensor = rest[len(position) + 1 :]
        ax = distributions.get(f"axes_{position}_{sensor}")
        if not isinstance(ax, CategoricalDistribution):
            continue
        cells.append((position, sensor))
        max_count[position] = max(max_count.get(position, 0), int(dist.high))
        axes[sensor] = tuple(str(c) for c in ax.choices)
        rate = distributions.get(f"rate_{position}_{sensor}")
        if isinstance(rate, CategoricalDistribution):
            # The catalog rate is not in the parameters: decoded rates stay explicit here.
            rates[sensor] = tuple(float(c) for c in rate.choices)
    cells.sort(key=lambda c: (POSITIONS.index(c[0]), c[1]))
    return SearchSpace(cells=tuple(cells), max_count=max_count, axes=axes, rates=rates) if cells else None
