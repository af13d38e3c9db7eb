"""Sparse moves over sensor sets: every set one elementary change away from another.

Why moves
    The flat encoding (:class:`placement.search.space.SearchSpace`) gives every
    (position, type) cell a count; a uniformly drawn vector fills most cells, so
    NSGA-II, TPE and random search spend their trials on sets costing hundreds of
    euro and meet the cheap end of the cost–error front only by luck.  Good sets
    are sparse, and a good set's neighbours (one sensor or one axis more, less or
    elsewhere) are the natural candidates for the next one
    (:mod:`placement.search.samplers.local`, :mod:`placement.search.samplers.greedy`).

Moves (:func:`neighbours`)
    ``add``          a new sensor reading one axis in an empty cell;
    ``remove``       drop one placement;
    ``add_axis``     one more axis on a placement;
    ``remove_axis``  one axis less;
    ``swap_axis``    one axis read instead of another;
    ``count+1``/``count-1``  one sensor more or less around the circumference;
    ``move``         a placement moved to another position (same type, axes, count);
    ``retype``       a placement's position and axes kept, another sensor type;
    ``rate-``/``rate+``  the next lower or higher searched sample rate of a placement
    (only for types with ``space.sample_rates``).
    Every move but ``add`` and ``retype`` keeps a placement's rate; ``add`` offers
    every searched rate, ``retype`` gives the type's default rate
    (:meth:`SearchSpace.default_rate`).
    Every neighbour lies inside the space (allowed cell, axis subset and count) and
    neighbours are returned in increasing cost, so a search that walks them in
    order reaches the cheap end first.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Iterable, Iterator, Sequence

import numpy as np

from ..names import POSITIONS
from ..sensors import Placement, SensorCatalog, SensorSet
from .space import SearchSpace

__all__ = [
    "Move",
    "Neighbour",
    "FORWARD_KINDS",
    "BACKWARD_KINDS",
    "neighbours",
    "forward_neighbours",
    "backward_neighbours",
    "single_sensor_sets",
    "random_sparse_set",
]

#: Moves that add a channel or a sensor (the greedy forward step).
FORWARD_KINDS: tuple[str, ...] = ("add", "add_axis", "count+1")
#: Moves that remove a channel or a sensor (the backward step).
BACKWARD_KINDS: tuple[str, ...] = ("remove", "remove_axis", "count-1")



# ------------------------------------------------------------------------------ moves


@dataclass(frozen=True)
class Move:
    """One elementary change of a sensor set.

    Parameters
    ----------
    kind : str
        One of ``add, remove, add_axis, remove_axis, swap_axis, count+1, count-1,
        move, retype``.
    position : str
        The position the move acts on (for ``move``: the origin).
    sensor : str
        The sensor type the move acts on (for ``retype``: the original type).
    detail : str
        What changes, e.g. ``"axes 1->13"``, ``"to crown"``.
    """

    kind: str
    position: str
    sensor: str
    detail: str = ""


@dataclass(frozen=True)
class Neighbour:
    """A sensor set one move away from another, with its cost in euro."""

    move: Move
    sensor_set: SensorSet
    cost: float
    key: str = ""

    def __post_init__(self) -> None:
        # SensorSet.key is rebuilt on every access; the searches compare keys constantly
        if not self.key:
            object.__setattr__(self, "key", self.sensor_set.key)


def _axes_text(axes: Iterable[int]) -> str:
    return "".join(str(a) for a in sorted(axes))


def _replace(sensor_set: SensorSet, old: Placement | None, new: Placement | None) -> SensorSet:
    """The set with ``old`` dropped and ``new`` added (either may be None)."""
    kept = [p for p in sensor_set if p != old]
    if new is not None:
        kept.append(new)
    return SensorSet(tuple(kept))


def _single_axis_options(space: SearchSpace, sensor: str) -> list[str]:
    """Axis subsets an ``add`` may use: the single axes allowed, else the smallest subsets allowed.

    A space that allows only multi-axis subsets of a type (e.g. ``"13"`` alone)
    would otherwise have no way to add that type.
    """
    options = list(space.axes[sensor])
    singles = [a for a in options if len(a) == 1]
    if singles:
        return singles
    smallest = min(len(a) for a in options)
    return [a for a in options if len(a) == smallest]


def _rate_options(space: SearchSpace, sensor: str) -> list[float | None]:
    """A placement's own rates the space allows for ``sensor`` (None: the catalog's)."""
    rates = space.rates.get(sensor)
    if not rates:
        return [None]
    return [None if space.catalog_rates.get(sensor) == r else r for r in rates]


def _raw_moves(sensor_set: SensorSet, space: SearchSpace) -> Iterator[tuple[Move, SensorSet]]:
    """Every one-move change of ``sensor_set`` that stays in ``space`` (may repeat sets)."""
    occupied = {(p.position, p.sensor): p for p in sensor_set}
    # add: one new sensor reading one axis in an empty cell
    for position, sensor in space.cells:
        if (position, sensor) in occupied:
            continue
        for axes in _single_axis_options(space, sensor):
            # At every searched rate: a budget on power or radio may admit a sensor at a low rate only.
            for rate in _rate_options(space, sensor):
                at = "" if rate is None else f" at {rate:g} Hz"
                yield Move("add", position, sensor, f"axes {axes}{at}"), _replace(sensor_set, None, Placement(position, sensor, tuple(int(a) for a in axes), 1, rate))
    for pl in sensor_set:
        allowed = set(space.axes[pl.sensor])
        here = set(pl.axes)
        # remove: never to the empty set, which has no error to compare with
        if len(sensor_set) > 1:
            yield Move("remove", pl.position, pl.sensor), _replace(sensor_set, pl, None)
        for a in (1, 2, 3):
            if a not in here:
                grown = _axes_text(here | {a})
                if grown in allowed:
                    yield Move("add_axis", pl.position, pl.sensor, f"axes {_axes_text(here)}->{grown}"), _replace(
                        sensor_set, pl, replace(pl, axes=tuple(int(c) for c in grown))
                    )
            elif len(here) > 1:
                shrunk = _axes_text(here - {a})
                if shrunk in allowed:
                    yield Move("remove_axis", pl.position, pl.sensor, f"axes {_axes_text(here)}->{shrunk}"), _replace(
                        sensor_set, pl, replace(pl, axes=tuple(int(c) for c in shrunk))
                    )
        for a in here:
            for b in (1, 2, 3):
                if b in here:
                    continue
                swapped = _axes_text((here - {a}) | {b})
                if swapped in allowed:
                    yield Move("swap_axis", pl.position, pl.sensor, f"axes {_axes_text(here)}->{swapped}"), _replace(
                        sensor_set, pl, replace(pl, axes=tuple(int(c) for c in swapped))
                    )
        if pl.count < space.max_count[pl.position]:
            yield Move("count+1", pl.position, pl.sensor, f"x{pl.count}->x{pl.count + 1}"), _replace(
                sensor_set, pl, replace(pl, count=pl.count + 1)
            )
        if pl.count > 1:
            yield Move("count-1", pl.position, pl.sensor, f"x{pl.count}->x{pl.count - 1}"), _replace(
                sensor_set, pl, replace(pl, count=pl.count - 1)
            )
        axes = _axes_text(pl.axes)
        for position in POSITIONS:
            if position == pl.position or (position, pl.sensor) not in space.cells or (position, pl.sensor) in occupied:
                continue
            if pl.count <= space.max_count[position]:
                yield Move("move", pl.position, pl.sensor, f"to {position}"), _replace(sensor_set, pl, replace(pl, position=position))
        for sensor in sorted({t for p, t in space.cells if p == pl.position}):
            if sensor == pl.sensor or (pl.position, sensor) in occupied or axes not in space.axes[sensor]:
                continue
            yield Move("retype", pl.position, pl.sensor, f"to {sensor}"), _replace(
                sensor_set, pl, Placement(pl.position, sensor, pl.axes, pl.count, space.default_rate(sensor))
            )
        rates = space.rates.get(pl.sensor)
        if rates:
            # Along the rate: the neighbouring listed rates (the catalog's when the placement has none).
            here_rate = pl.sample_rate_hz if pl.sample_rate_hz is not None else space.catalog_rates.get(pl.sensor)
            lower = [r for r in rates if here_rate is not None and r < here_rate]
            higher = [r for r in rates if here_rate is not None and r > here_rate]
            for kind, r in (("rate-", lower[-1] if lower else None), ("rate+", higher[0] if higher else None)):
                if r is not None:
                    own = None if space.catalog_rates.get(pl.sensor) == r else r
                    yield Move(kind, pl.position, pl.sensor, f"{here_rate:g}->{r:g} Hz"), _replace(sensor_set, pl, replace(pl, sample_rate_hz=own))


def neighbours(
    sensor_set: SensorSet,
    space: SearchSpace,
    catalog: SensorCatalog,
    *,
    kinds: Sequence[str] | None = None,
) -> list[Neighbour]:
    """The distinct sets one move away from ``sensor_set``, cheapest first.

    Parameters
    ----------
    sensor_set : SensorSet
        The origin; may be empty (then only ``add`` applies).
    space : SearchSpace
        Cells, axis subsets and count limits every neighbour respects.
    catalog : SensorCatalog
        For the costs that order the neighbours.
    kinds : sequence of str, optional
        Restrict to these move kinds (e.g. :data:`FORWARD_KINDS`).

    Returns
    -------
    list of Neighbour
        Sorted by (cost, config key); each set appears once, with the first
        move that produced it; the origin itself never appears.
    """
    seen = {sensor_set.key}
    out: list[Neighbour] = []
    for move, s in _raw_moves(sensor_set, space):
        if kinds is not None and move.kind not in kinds:
            continue
        key = s.key
        if key in seen:
            continue
        seen.add(key)
        out.append(Neighbour(move, s, s.cost(catalog), key))
    out.sort(key=lambda n: (n.cost, n.key))
    return out


def forward_neighbours(sensor_set: SensorSet, space: SearchSpace, catalog: SensorCatalog) -> list[Neighbour]:
    """Neighbours by ``add``, ``add_axis`` and ``count+1`` (one channel or sensor more), cheapest first."""
    return neighbours(sensor_set, space, catalog, kinds=FORWARD_KINDS)


def backward_neighbours(sensor_set: SensorSet, space: SearchSpace, catalog: SensorCatalog) -> list[Neighbour]:
    """Neighbours by ``remove``, ``remove_axis`` and ``count-1`` (one channel or sensor less), cheapest first."""
    return neighbours(sensor_set, space, catalog, kinds=BACKWARD_KINDS)


def single_sensor_sets(space: SearchSpace, catalog: SensorCatalog) -> list[SensorSet]:
    """Every set of one sensor reading one axis (the greedy path's first step), cheapest first."""
    return [n.sensor_set for n in forward_neighbours(SensorSet(()), space, catalog)]


def random_sparse_set(space: SearchSpace, rng: np.random.Generator, *, max_placements: int = 3) -> SensorSet:
    """A random set of 1 to ``max_placements`` placements with random allowed axes, count 1.

    Parameters
    ----------
    space : SearchSpace
    rng : numpy.random.Generator
    max_placements : int
        Upper bound on the number of occupied cells (clipped to the space's).
    """
    n_cells = len(space.cells)
    k = int(rng.integers(1, min(max_placements, n_cells) + 1))
    cells = [space.cells[i] for i in rng.choice(n_cells, size=k, replace=False)]
    placements = []
    for position, sensor in cells:
        options = space.axes[sensor]
        axes = options[int(rng.integers(len(options)))]
        placements.append(Placement(position, sensor, tuple(int(a) for a in axes), 1, space.default_rate(sensor)))
    return SensorSet(tuple(placements))
