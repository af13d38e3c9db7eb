"""The flat encoding of a sensor space, which every trial sees in full.

For each allowed (position, type) cell an integer ``n_<position>_<type>`` in
``[0, max_count]`` and a categorical ``axes_<position>_<type>`` over the allowed
non-empty axis subsets (``"1"``, ``"13"``, …), so NSGA-II's crossover and TPE's
density models work on the same parameters in every trial.  A cell with count 0
ignores its axes, so several parameter vectors decode to one sensor set; the
objective answers such duplicates from its cache keyed by the set's
``config_key`` (:mod:`placement.search.objective`).
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass
from typing import Any, Iterator, Mapping

import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution, IntDistribution

from ..config import SpaceConfig
from ..errors import ConfigError
from ..names import POSITIONS
from ..sensors import Placement, SensorCatalog, SensorSet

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
    """

    cells: tuple[tuple[str, str], ...]
    max_count: Mapping[str, int]
    axes: Mapping[str, tuple[str, ...]]

    @classmethod
    def from_config(cls, space: SpaceConfig) -> "SearchSpace":
        """The encoding of a study file's ``space:`` section."""
        cells = tuple(space.cells())
        return cls(
            cells=cells,
            max_count={p: space.count_limit(p) for p, _ in cells},
            axes={t: tuple(space.axis_options(t)) for _, t in cells},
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

    def distributions(self) -> dict[str, Any]:
        """optuna distributions of every parameter, in suggestion order."""
        out: dict[str, Any] = {}
        for p, t in self.cells:
            out[self.count_name(p, t)] = IntDistribution(0, self.max_count[p])
            out[self.axes_name(p, t)] = CategoricalDistribution(list(self.axes[t]))
        return out

    def signature(self) -> str:
        """A stable text of the encoding; a resumed study must have the same one."""
        return json.dumps({k: repr(v) for k, v in self.distributions().items()}, sort_keys=True)

    def channels(self, catalog: SensorCatalog) -> list[tuple[str, str, int]]:
        """(position, response, largest count) of every channel a set of this space can read."""
        most: dict[tuple[str, str], int] = {}
        for p, t in self.cells:
            if self.max_count[p] < 1:
                continue
            for axes in self.axes[t]:
                for r in Placement(p, t, tuple(int(a) for a in axes), self.max_count[p]).responses(catalog):
                    most[(p, r)] = max(most.get((p, r), 0), self.max_count[p])
        return [(p, r, c) for (p, r), c in most.items()]

    # coding ------------------------------------------------------------------
    def decode(self, params: Mapping[str, Any]) -> SensorSet:
        """The sensor set of a parameter vector (cells with count 0 are empty)."""
        placements = []
        for p, t in self.cells:
            n = int(params[self.count_name(p, t)])
            if n > 0:
                placements.append(Placement(p, t, tuple(int(a) for a in str(params[self.axes_name(p, t)])), n))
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
        return params

    def suggest(self, trial: optuna.Trial) -> SensorSet:
        """Ask the trial for every parameter (all of them, always) and decode."""
        params: dict[str, Any] = {}
        for p, t in self.cells:
            params[self.count_name(p, t)] = trial.suggest_int(self.count_name(p, t), 0, self.max_count[p])
            params[self.axes_name(p, t)] = trial.suggest_categorical(self.axes_name(p, t), list(self.axes[t]))
        return self.decode(params)

    # size ----------------------------------------------------------------------
    def n_configurations(self) -> int:
        """Number of distinct sensor sets, the empty one included."""
        return math.prod(1 + self.max_count[p] * len(self.axes[t]) for p, t in self.cells)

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
            cell = [None] + [Placement(p, t, tuple(int(a) for a in ax), n) for n in range(1, self.max_count[p] + 1) for ax in self.axes[t]]
            options.append(cell)
        for combo in itertools.product(*options):
            placements = tuple(c for c in combo if c is not None)
            if placements:
                yield SensorSet(placements)


def space_from_distributions(distributions: Mapping[str, BaseDistribution]) -> SearchSpace | None:
    """A :class:`SearchSpace` read back from a trial's flat parameters (None: not this encoding)."""
    cells, max_count, axes = [], {}, {}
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
    cells.sort(key=lambda c: (POSITIONS.index(c[0]), c[1]))
    return SearchSpace(cells=tuple(cells), max_count=max_count, axes=axes) if cells else None
