"""Sparse moves over sensor sets and a Pareto local-search sampler built on them.

Why a sampler of its own
    The flat encoding (:class:`placement.search.SearchSpace`) gives every
    (position, type) cell a count; a uniformly drawn vector fills most cells, so
    NSGA-II, TPE and random search spend their trials on sets costing hundreds of
    euro and meet the cheap end of the cost–error front only by luck.  Good sets
    are sparse, and a good set's neighbours (one sensor or one axis more, less or
    elsewhere) are the natural candidates for the next one.

Moves (:func:`neighbours`)
    ``add``          a new sensor reading one axis in an empty cell;
    ``remove``       drop one placement;
    ``add_axis``     one more axis on a placement;
    ``remove_axis``  one axis less;
    ``swap_axis``    one axis read instead of another;
    ``count+1``/``count-1``  one sensor more or less around the circumference;
    ``move``         a placement moved to another position (same type, axes, count);
    ``retype``       a placement's position and axes kept, another sensor type.
    Every neighbour lies inside the space (allowed cell, axis subset and count) and
    neighbours are returned in increasing cost, so a search that walks them in
    order reaches the cheap end first.

The sampler (:class:`LocalSearchSampler`, ``search.sampler: local``)
    1. *Greedy cost-efficiency path*: from the empty set, evaluate every forward
       move (``add``, ``add_axis``, ``count+1``) of the current set, cheapest
       first, then step to the one with the largest drop of log10 MRE per euro;
       stop when no move lowers the error.  Its first step is every single-sensor
       set of the space.
    2. *Pareto local search*: pick a member of the current non-dominated feasible
       set of completed trials, weighted toward the cheap end and toward members
       with many untried neighbours, and propose its cheapest untried neighbour.
    3. A random sparse set (one to three sensors) when no front member has an
       untried neighbour.
    Its state is the study's trials (``config_key`` user attribute, parameters of
    running trials, a proposal system attribute), never process memory apart
    from caches, so it works on any storage and with several worker processes
    sharing one study.  Randomness comes from ``(seed, trial.number)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np
import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution, IntDistribution
from optuna.samplers import BaseSampler, RandomSampler
from optuna.trial import FrozenTrial, TrialState

from .names import POSITIONS
from .sensors import Placement, SensorCatalog, SensorSet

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
    "efficiency",
    "non_dominated_mask",
    "GreedyState",
    "greedy_forward_state",
    "added_channels",
    "added_channels_by_key",
    "LocalSearchSampler",
    "PROPOSAL_ATTR",
    "EMPTY_MRE_PCT",
]

#: Moves that add a channel or a sensor (the greedy forward step).
FORWARD_KINDS: tuple[str, ...] = ("add", "add_axis", "count+1")
#: Moves that remove a channel or a sensor (the backward step).
BACKWARD_KINDS: tuple[str, ...] = ("remove", "remove_axis", "count-1")

#: System attribute holding the sampler's proposal (read by other workers before it is evaluated).
PROPOSAL_ATTR = "local_search:proposal"

#: The error charged to the empty set when the greedy path takes its first step, in %:
#: an estimator that knows nothing is about 100 % off, and only the ranking of the
#: first step's candidates depends on it (``log10(100) - log10(mre)`` per euro).
EMPTY_MRE_PCT = 100.0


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


def _single_axis_options(space: Any, sensor: str) -> list[str]:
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


def _raw_moves(sensor_set: SensorSet, space: Any) -> Iterator[tuple[Move, SensorSet]]:
    """Every one-move change of ``sensor_set`` that stays in ``space`` (may repeat sets)."""
    occupied = {(p.position, p.sensor): p for p in sensor_set}
    # add: one new sensor reading one axis in an empty cell
    for position, sensor in space.cells:
        if (position, sensor) in occupied:
            continue
        for axes in _single_axis_options(space, sensor):
            yield Move("add", position, sensor, f"axes {axes}"), _replace(sensor_set, None, Placement(position, sensor, tuple(int(a) for a in axes), 1))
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
                        sensor_set, pl, Placement(pl.position, pl.sensor, tuple(int(c) for c in grown), pl.count)
                    )
            elif len(here) > 1:
                shrunk = _axes_text(here - {a})
                if shrunk in allowed:
                    yield Move("remove_axis", pl.position, pl.sensor, f"axes {_axes_text(here)}->{shrunk}"), _replace(
                        sensor_set, pl, Placement(pl.position, pl.sensor, tuple(int(c) for c in shrunk), pl.count)
                    )
        for a in here:
            for b in (1, 2, 3):
                if b in here:
                    continue
                swapped = _axes_text((here - {a}) | {b})
                if swapped in allowed:
                    yield Move("swap_axis", pl.position, pl.sensor, f"axes {_axes_text(here)}->{swapped}"), _replace(
                        sensor_set, pl, Placement(pl.position, pl.sensor, tuple(int(c) for c in swapped), pl.count)
                    )
        if pl.count < space.max_count[pl.position]:
            yield Move("count+1", pl.position, pl.sensor, f"x{pl.count}->x{pl.count + 1}"), _replace(
                sensor_set, pl, Placement(pl.position, pl.sensor, pl.axes, pl.count + 1)
            )
        if pl.count > 1:
            yield Move("count-1", pl.position, pl.sensor, f"x{pl.count}->x{pl.count - 1}"), _replace(
                sensor_set, pl, Placement(pl.position, pl.sensor, pl.axes, pl.count - 1)
            )
        axes = _axes_text(pl.axes)
        for position in POSITIONS:
            if position == pl.position or (position, pl.sensor) not in space.cells or (position, pl.sensor) in occupied:
                continue
            if pl.count <= space.max_count[position]:
                yield Move("move", pl.position, pl.sensor, f"to {position}"), _replace(sensor_set, pl, Placement(position, pl.sensor, pl.axes, pl.count))
        for sensor in sorted({t for p, t in space.cells if p == pl.position}):
            if sensor == pl.sensor or (pl.position, sensor) in occupied or axes not in space.axes[sensor]:
                continue
            yield Move("retype", pl.position, pl.sensor, f"to {sensor}"), _replace(sensor_set, pl, Placement(pl.position, sensor, pl.axes, pl.count))


def neighbours(
    sensor_set: SensorSet,
    space: Any,
    catalog: SensorCatalog,
    *,
    kinds: Sequence[str] | None = None,
) -> list[Neighbour]:
    """The distinct sets one move away from ``sensor_set``, cheapest first.

    Parameters
    ----------
    sensor_set : SensorSet
        The origin; may be empty (then only ``add`` applies).
    space : placement.search.SearchSpace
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


def forward_neighbours(sensor_set: SensorSet, space: Any, catalog: SensorCatalog) -> list[Neighbour]:
    """Neighbours by ``add``, ``add_axis`` and ``count+1`` (one channel or sensor more), cheapest first."""
    return neighbours(sensor_set, space, catalog, kinds=FORWARD_KINDS)


def backward_neighbours(sensor_set: SensorSet, space: Any, catalog: SensorCatalog) -> list[Neighbour]:
    """Neighbours by ``remove``, ``remove_axis`` and ``count-1`` (one channel or sensor less), cheapest first."""
    return neighbours(sensor_set, space, catalog, kinds=BACKWARD_KINDS)


def single_sensor_sets(space: Any, catalog: SensorCatalog) -> list[SensorSet]:
    """Every set of one sensor reading one axis (the greedy path's first step), cheapest first."""
    return [n.sensor_set for n in forward_neighbours(SensorSet(()), space, catalog)]


def random_sparse_set(space: Any, rng: np.random.Generator, *, max_placements: int = 3) -> SensorSet:
    """A random set of 1 to ``max_placements`` placements with random allowed axes, count 1.

    Parameters
    ----------
    space : placement.search.SearchSpace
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
        placements.append(Placement(position, sensor, tuple(int(a) for a in axes), 1))
    return SensorSet(tuple(placements))


# ------------------------------------------------------------------ fronts and greedy


def non_dominated_mask(points: np.ndarray) -> np.ndarray:
    """Rows of ``points`` (all objectives minimised) that no other row dominates; duplicates kept once.

    Of a group of identical non-dominated rows the first (lowest index) is kept.
    Two objectives without NaN take a sort and a running minimum
    (O(n log n)); any other input takes the pairwise comparison (O(n²)), which
    gives the same answer where both apply.

    Parameters
    ----------
    points : ndarray, shape (n, m)
        Finite objective vectors (±inf allowed).

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    p = np.asarray(points, dtype=float)
    if len(p) == 0:  # no row: nothing to reshape (an empty row count has no column count)
        return np.zeros(0, dtype=bool)
    p = p.reshape(len(p), -1)
    if p.shape[1] == 2 and not np.isnan(p).any():
        return _non_dominated_2d(p)
    return _non_dominated_general(p)


def _non_dominated_2d(p: np.ndarray) -> np.ndarray:
    """:func:`non_dominated_mask` of two NaN-free objectives by one sort.

    Sorted by (first, second, index), every row before a row is no worse in the
    first objective; so a row is kept exactly when each row before it has a
    larger second objective.  One that does not either dominates it or is an
    identical row of lower index.
    """
    n = len(p)
    order = np.lexsort((np.arange(n), p[:, 1], p[:, 0]))
    b = p[order, 1]
    # the first sorted row has no row before it (an inf sentinel would drop it when its own value is inf)
    kept = np.ones(n, dtype=bool)
    kept[1:] = np.minimum.accumulate(b)[:-1] > b[1:]
    keep = np.zeros(n, dtype=bool)
    keep[order] = kept
    return keep


def _non_dominated_general(p: np.ndarray) -> np.ndarray:
    """:func:`non_dominated_mask` by pairwise comparison: any number of objectives, NaN never dominates."""
    keep = np.ones(len(p), dtype=bool)
    for i in range(len(p)):
        if not keep[i]:
            continue
        dominated = np.all(p <= p[i], axis=1) & np.any(p < p[i], axis=1)
        if dominated.any():
            keep[i] = False
            continue
        # an exact duplicate of an earlier kept row adds nothing
        same = np.all(p == p[i], axis=1)
        same[: i + 1] = False
        keep[same] = False
    return keep


def efficiency(mre_from: float, cost_from: float, mre_to: float, cost_to: float) -> float:
    """Drop of log10(MRE %) per euro from one set to a dearer one (negative: worse).

    The log makes a step from 20 % to 10 % worth as much as one from 2 % to 1 %,
    as on the hypervolume's error axis.  NaN or non-positive errors give -inf.
    """
    if not (math.isfinite(mre_from) and math.isfinite(mre_to) and mre_from > 0 and mre_to > 0):
        return -math.inf
    return (math.log10(mre_from) - math.log10(mre_to)) / max(cost_to - cost_from, 1e-9)


@dataclass(frozen=True)
class GreedyState:
    """Where the greedy cost-efficiency path stands, given what has been evaluated.

    Attributes
    ----------
    path : tuple of SensorSet
        The sets the path stepped to so far (the first is a single sensor).
    proposal : SensorSet or None
        The cheapest forward neighbour of the path's last set (or of the empty set)
        not evaluated and not pending; None when the step is complete.
    waiting : bool
        The current step has candidates still pending in other trials.
    finished : bool
        No forward move of the last set lowers the error: the path has ended.
    """

    path: tuple[SensorSet, ...]
    proposal: SensorSet | None
    waiting: bool
    finished: bool


def added_channels(origin: SensorSet, target: SensorSet, catalog: SensorCatalog) -> frozenset[tuple[str, str, int]]:
    """The (position, response, count) channels ``target`` reads and ``origin`` does not.

    A forward move is identified by what it adds, so the gain it showed from one
    set can rank the same addition from the next set of the path.
    """
    return frozenset(set(target.channels(catalog)) - set(origin.channels(catalog)))


def added_channels_by_key(
    origin: SensorSet, targets: Iterable[Neighbour], catalog: SensorCatalog
) -> dict[str, frozenset[tuple[str, str, int]]]:
    """:func:`added_channels` from ``origin`` to each of ``targets``, by the target's key.

    The origin's channels are read once for all targets (a greedy step asks
    for every forward neighbour of one set).
    """
    base = set(origin.channels(catalog))
    return {n.key: frozenset(set(n.sensor_set.channels(catalog)) - base) for n in targets}


def greedy_forward_state(
    scores: Mapping[str, float],
    space: Any,
    catalog: SensorCatalog,
    *,
    pending: Iterable[str] = (),
    max_steps: int = 10_000,
    forward: Callable[[SensorSet], list[Neighbour]] | None = None,
    backward: Callable[[SensorSet], list[Neighbour]] | None = None,
    width: int | None = None,
    added: Callable[[SensorSet, list[Neighbour]], Mapping[str, frozenset[tuple[str, str, int]]]] | None = None,
) -> GreedyState:
    """Replay the greedy cost-efficiency path on the evaluated sets and say what it needs next.

    Each forward step evaluates the forward moves of the current set and steps to
    the largest drop of log10 MRE per euro (:func:`efficiency`); the path ends when
    no evaluated move lowers the error.  Two options make a step cheaper or the
    path better:

    * ``width``: from the second step on, evaluate only the ``width`` forward moves
      whose addition showed the largest gain at the last step where it was
      evaluated (additions never evaluated first): a *lazy* greedy step, ~``width``
      evaluations instead of one per channel of the space.
    * ``backward``: after each forward step, evaluate the backward moves of the new
      set and step to the lowest error among those not worse than it (a channel the
      last addition made redundant), never back to a set already on the path.

    Parameters
    ----------
    scores : mapping config key → MRE %
        Every evaluated set (NaN or inf for a failed or infeasible one).
    space : placement.search.SearchSpace
    catalog : SensorCatalog
    pending : iterable of str
        Keys proposed to trials that have not finished (other workers).
    max_steps : int
        Safety bound on the number of steps.
    forward, backward : callable, optional
        ``f(set)`` → neighbours, cheapest first (cached :func:`forward_neighbours`
        / :func:`backward_neighbours`); ``forward`` defaults to the uncached
        function, ``backward=None`` makes a forward-only path.
    width : int, optional
        Lazy step width (None: every forward move, the plain greedy step).
    added : callable, optional
        ``f(set, forward(set))`` → neighbour key → the channels it adds
        (:func:`added_channels_by_key`, which is the default); a caller that
        replays the path again and again passes a cached one.

    Returns
    -------
    GreedyState
    """
    step = forward or (lambda s: forward_neighbours(s, space, catalog))
    adds = added or (lambda s, candidates: added_channels_by_key(s, candidates, catalog))
    waiting_keys = set(pending)

    def mre(key: str) -> float:
        v = scores[key]
        return v if math.isfinite(v) else math.inf

    def needs(candidates: Sequence[Neighbour]) -> GreedyState | None:
        untried = [n for n in candidates if n.key not in scores and n.key not in waiting_keys]
        if untried:
            return GreedyState(tuple(path), untried[0].sensor_set, False, False)
        if any(n.key not in scores for n in candidates):
            return GreedyState(tuple(path), None, True, False)
        return None

    current = SensorSet(())
    current_mre, current_cost = EMPTY_MRE_PCT, 0.0
    path: list[SensorSet] = []
    visited: set[str] = set()
    last_gain: dict[frozenset[tuple[str, str, int]], float] = {}
    for _ in range(max_steps):
        candidates = step(current)
        gained = adds(current, candidates) if width else {}
        if width and path:
            ranked = sorted(candidates, key=lambda n: -last_gain.get(gained[n.key], math.inf))
            candidates = sorted(ranked[:width], key=lambda n: (n.cost, n.key))
        state = needs(candidates)
        if state is not None:
            return state
        best, best_gain = None, 0.0
        for n in candidates:  # cheapest first, so ties go to the cheaper set
            gain = efficiency(current_mre, current_cost, scores[n.key], n.cost)
            if width:
                last_gain[gained[n.key]] = gain
            if gain > best_gain:
                best, best_gain = n, gain
        if best is None:
            return GreedyState(tuple(path), None, False, True)
        current, current_mre, current_cost = best.sensor_set, mre(best.key), best.cost
        path.append(current)
        visited.add(best.key)
        while backward is not None:
            options = [n for n in backward(current) if n.key not in visited]
            state = needs(options)
            if state is not None:
                return state
            better = [n for n in options if mre(n.key) <= current_mre]
            if not better:
                break
            pick = min(better, key=lambda n: (mre(n.key), n.cost, n.key))
            current, current_mre, current_cost = pick.sensor_set, mre(pick.key), pick.cost
            path.append(current)
            visited.add(pick.key)
    return GreedyState(tuple(path), None, False, True)


# ------------------------------------------------------------------------- the sampler


@dataclass
class _Seen:
    """What the study's trials say: evaluated sets, their objective values, pending proposals."""

    scores: dict[str, float]  # key → best combined MRE % (inf when failed or infeasible)
    values: dict[str, tuple[float, ...]]  # key → objective values of its first complete feasible trial
    sets: dict[str, SensorSet]
    pending: dict[str, int]  # key → lowest unfinished trial number holding it, keys not scored


_FINISHED = (TrialState.COMPLETE, TrialState.FAIL)


@dataclass(frozen=True)
class _Finished:
    """What one finished (COMPLETE or FAIL) trial tells the sampler; it never changes.

    Attributes
    ----------
    key : str or None
        Its ``config_key`` attribute, else its parameters' set's key; None: not a set.
    sensor_set : SensorSet or None
        Its parameters' set when that set has ``key``.
    mre : float
        Its combined MRE in %, inf when it failed or is infeasible.
    values : tuple of float or None
        Its objective values when it is feasible and they are finite.
    holds : tuple of str
        Its ``config_key`` attribute and proposal, whichever it has (for ``_rival``).
    """

    key: str | None
    sensor_set: SensorSet | None
    mre: float
    values: tuple[float, ...] | None
    holds: tuple[str, ...]


def _take(f: _Finished, scores: dict[str, float], values: dict[str, tuple[float, ...]], sets: dict[str, SensorSet]) -> None:
    """Add one finished trial to the :class:`_Seen` fields; trials must come in trial-number order.

    The order decides the first feasible values of a key and the order of
    ``values`` (which :func:`non_dominated_mask` keeps of two identical points).
    """
    if f.key is None:
        return
    if f.sensor_set is not None:
        sets.setdefault(f.key, f.sensor_set)
    if f.key not in scores or f.mre < scores[f.key]:
        scores[f.key] = f.mre
    if f.values is not None:
        values.setdefault(f.key, f.values)


def _space_from_distributions(distributions: Mapping[str, BaseDistribution]) -> Any:
    """A :class:`placement.search.SearchSpace` read back from a trial's flat parameters."""
    from .search import SearchSpace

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


class LocalSearchSampler(BaseSampler):
    """Greedy cost-efficiency path, then Pareto local search by sparse moves (see the module docstring).

    Parameters
    ----------
    space : placement.search.SearchSpace, optional
        The flat encoding; read from the study's first trial with parameters when
        not given (e.g. by a worker that builds the sampler before any trial).
    catalog : SensorCatalog, optional
        Costs that order the moves; the default catalog when not given.
    seed : int, optional
        With the trial number, seeds the choice of front member and the random
        fallback, so one study's proposals do not depend on the process.
    greedy : bool
        Walk the greedy path first (default); False starts with the local search
        from the single-sensor sets.
    backward : bool
        Backward steps on the greedy path (see :func:`greedy_forward_state`).
    width : int or None
        Lazy greedy step width after the first step; None (the default): every
        forward move, the plain greedy step, which climbs the path to the dear
        end of the front within the study's budget where a lazy step (16) stops
        early (``benchmarks/bench_search.py``, README).
    cheap_bias : float
        Weight ``1 / (1 + rank) ** cheap_bias`` of the front member at cost rank
        ``rank`` (0 = cheapest): larger values favour the cheap end more.
    layers : int
        Non-dominated layers whose members the local search expands (1: the
        front only); layer ``j`` (0 = the front) is weighted ``1 / (1 + j)``.
    max_random_tries : int
        Draws of the random fallback before giving up on an untried set.
    """

    def __init__(
        self,
        space: Any = None,
        catalog: SensorCatalog | None = None,
        *,
        seed: int | None = None,
        greedy: bool = True,
        backward: bool = True,
        width: int | None = None,
        cheap_bias: float = 0.5,
        layers: int = 1,
        max_random_tries: int = 200,
    ) -> None:
        self._space = space
        self._catalog = catalog or SensorCatalog()
        self._seed = 0 if seed is None else int(seed)
        self._greedy = bool(greedy)
        self._backward = bool(backward)
        self._width = None if width is None else int(width)
        self._cheap_bias = float(cheap_bias)
        self._layers = max(1, int(layers))
        self._max_random_tries = int(max_random_tries)
        self._independent = RandomSampler(seed=seed)
        # Caches only (the study is the state): a finished trial never changes, so each
        # is read once into _finished, and its share of _Seen is kept in _scores, _values
        # and _sets (in trial-number order up to _last) and its keys in _holders.
        self._study_id: tuple[int, int] | None = None
        self._finished: dict[int, _Finished] = {}
        self._last = -1  # the highest trial number in _finished
        self._prefix = 0  # trials 0 .. _prefix - 1 are all in _finished
        self._scores: dict[str, float] = {}
        self._values: dict[str, tuple[float, ...]] = {}
        self._sets: dict[str, SensorSet] = {}
        self._holders: dict[str, set[int]] = {}
        self._added_cache: dict[str, dict[str, frozenset[tuple[str, str, int]]]] = {}
        self._distributions_of: Any = None
        self._space_distributions: Mapping[str, BaseDistribution] = {}
        self._neighbour_cache: dict[str, list[Neighbour]] = {}
        self._forward_cache: dict[str, list[Neighbour]] = {}
        self._backward_cache: dict[str, list[Neighbour]] = {}

    # ---------------------------------------------------------------- optuna API
    def reseed_rng(self) -> None:
        # proposals are seeded by (seed, trial number); only the independent fallback has a stream
        self._independent.reseed_rng()

    def infer_relative_search_space(self, study: optuna.Study, trial: FrozenTrial) -> dict[str, BaseDistribution]:
        space = self._resolve_space(study)
        return {} if space is None else dict(self._distributions(space))

    def sample_relative(self, study: optuna.Study, trial: FrozenTrial, search_space: dict[str, BaseDistribution]) -> dict[str, Any]:
        space = self._resolve_space(study)
        if space is None or not search_space:
            return {}
        excluded: set[str] = set()
        for _ in range(8):
            seen = self._read(study, space, exclude_trial=trial.number)
            proposal = self._propose(seen, space, trial.number, excluded)
            study._storage.set_trial_system_attr(trial._trial_id, PROPOSAL_ATTR, proposal.key)
            # Another worker may have chosen the same set meanwhile (see _rival).
            rival = self._rival(study, space, proposal.key, trial.number)
            if not rival:
                return space.encode(proposal)
            excluded.add(proposal.key)
        return space.encode(proposal)

    def sample_independent(self, study: optuna.Study, trial: FrozenTrial, param_name: str, param_distribution: BaseDistribution) -> Any:
        return self._independent.sample_independent(study, trial, param_name, param_distribution)

    # ------------------------------------------------------------------ reading
    def _resolve_space(self, study: optuna.Study) -> Any:
        if self._space is None:
            for t in study.get_trials(deepcopy=False):
                if t.distributions:
                    self._space = _space_from_distributions(t.distributions)
                    if self._space is not None:
                        break
        return self._space

    def _distributions(self, space: Any) -> Mapping[str, BaseDistribution]:
        """``space.distributions()`` built once per space: every trial asks for it."""
        if self._distributions_of is not space:
            self._distributions_of, self._space_distributions = space, space.distributions()
        return self._space_distributions

    def _decode(self, trial: FrozenTrial, space: Any) -> tuple[str, SensorSet] | None:
        """The trial's set: its ``config_key`` attribute's set, decoded from its parameters."""
        if not all(name in trial.params for name in self._distributions(space)):
            return None
        try:
            s = space.decode(trial.params)
        except Exception:  # parameters from another encoding: not ours to interpret
            return None
        return s.key, s

    def _finish(self, trial: FrozenTrial, space: Any) -> _Finished:
        """What a finished trial tells the sampler (read once: it never changes)."""
        from .search import ATTR_FEASIBLE, ATTR_KEY

        decoded = self._decode(trial, space)
        key = trial.user_attrs.get(ATTR_KEY) or (decoded[0] if decoded else None)
        holds = tuple(k for k in (trial.system_attrs.get(PROPOSAL_ATTR), trial.user_attrs.get(ATTR_KEY)) if k is not None)
        if key is None:
            return _Finished(None, None, math.inf, None, holds)
        feasible = trial.state == TrialState.COMPLETE and trial.values is not None and bool(trial.user_attrs.get(ATTR_FEASIBLE, True))
        constraints = trial.constraints.values() if isinstance(trial.constraints, dict) else trial.constraints
        feasible = feasible and all(float(c) <= 0 for c in constraints)
        values = None
        if feasible and trial.values is not None and all(math.isfinite(v) for v in trial.values):
            values = tuple(float(v) for v in trial.values)
        return _Finished(
            key,
            decoded[1] if decoded is not None and decoded[0] == key else None,
            _combined_mre(trial) if feasible else math.inf,
            values,
            holds,
        )

    def _sync(self, study: optuna.Study, space: Any) -> list[FrozenTrial]:
        """Read the trials finished since the last call into the caches; returns the unfinished ones.

        Workers finish trials in any order, so one may finish below a number
        already taken in: then the kept fields are rebuilt in trial-number
        order, as a read of every trial from scratch would give them.
        """
        study_id = (id(study._storage), study._study_id)  # noqa: SLF001
        if study_id != self._study_id:  # a sampler given another study: nothing cached applies
            self._study_id = study_id
            self._finished, self._last, self._holders, self._prefix = {}, -1, {}, 0
            self._scores, self._values, self._sets = {}, {}, {}
        trials = study.get_trials(deepcopy=False)
        # optuna's storages list a study's trials in creation order, which is number order
        # 0, 1, ...: the leading run of trials already read is skipped without a look, so a
        # proposal does not walk the whole study again.
        start = self._prefix
        if start and (start > len(trials) or trials[start - 1].number != start - 1):
            start = self._prefix = 0  # not listed that way: look at every trial
        unfinished, new = [], []
        for t in trials[start:]:
            if t.number in self._finished:
                continue
            (new if t.state in _FINISHED else unfinished).append(t)
        if not new:
            return unfinished
        new.sort(key=lambda t: t.number)
        in_order = new[0].number > self._last
        for t in new:
            f = self._finish(t, space)
            self._finished[t.number] = f
            for k in f.holds:
                self._holders.setdefault(k, set()).add(t.number)
            if in_order:
                _take(f, self._scores, self._values, self._sets)
        if not in_order:
            self._scores, self._values, self._sets = self._fields(exclude_trial=None)
        self._last = max(self._last, new[-1].number)
        i = self._prefix
        while i < len(trials) and trials[i].number == i and i in self._finished:
            i += 1
        self._prefix = i
        return unfinished

    def _fields(self, *, exclude_trial: int | None) -> tuple[dict[str, float], dict[str, tuple[float, ...]], dict[str, SensorSet]]:
        """``scores``, ``values`` and ``sets`` of the finished trials but one, from scratch."""
        scores: dict[str, float] = {}
        values: dict[str, tuple[float, ...]] = {}
        sets: dict[str, SensorSet] = {}
        for number in sorted(self._finished):
            if number != exclude_trial:
                _take(self._finished[number], scores, values, sets)
        return scores, values, sets

    def _read(self, study: optuna.Study, space: Any, *, exclude_trial: int) -> _Seen:
        """What the study's trials say, without trial ``exclude_trial`` (the one being proposed for).

        Finished trials come from the caches (:meth:`_sync`); only the
        unfinished ones are read again, as their parameters and proposals
        may still be written.
        """
        from .search import ATTR_KEY

        unfinished = self._sync(study, space)
        if exclude_trial in self._finished:
            scores, values, sets = self._fields(exclude_trial=exclude_trial)
        else:
            scores, values, sets = dict(self._scores), dict(self._values), dict(self._sets)
        seen = _Seen(scores, values, sets, {})
        for t in unfinished:
            if t.number == exclude_trial:
                continue
            decoded = self._decode(t, space)
            key = t.user_attrs.get(ATTR_KEY) or (decoded[0] if decoded else None)
            if key is None:
                key = t.system_attrs.get(PROPOSAL_ATTR)
            if key is None:
                continue
            if decoded is not None and decoded[0] == key:
                seen.sets.setdefault(key, decoded[1])
            if t.state in (TrialState.RUNNING, TrialState.WAITING) and key not in seen.scores:
                seen.pending[key] = min(seen.pending.get(key, t.number), t.number)
        return seen

    def _rival(self, study: optuna.Study, space: Any, key: str, number: int) -> bool:
        """Whether another trial holds the same set (proposed, or already evaluated).

        Read after this trial's own proposal was written: of two workers that chose
        the same set at once, at least the later reader sees the other and yields
        (both may yield; each then proposes again without that set), so no set is
        evaluated twice while untried ones exist.
        """
        from .search import ATTR_KEY

        unfinished = self._sync(study, space)
        if any(n != number for n in self._holders.get(key, ())):
            return True
        for t in unfinished:
            if t.number != number and (t.system_attrs.get(PROPOSAL_ATTR) == key or t.user_attrs.get(ATTR_KEY) == key):
                return True
        return False

    # ---------------------------------------------------------------- proposing
    def _cached_moves(
        self, cache: dict[str, list[Neighbour]], moves: Callable[..., list[Neighbour]], s: SensorSet, space: Any
    ) -> list[Neighbour]:
        """``moves(s, space, catalog)`` once per set: a neighbourhood is asked for again and again."""
        out = cache.get(s.key)
        if out is None:
            out = moves(s, space, self._catalog)
            cache[s.key] = out
        return out

    def _neighbours(self, s: SensorSet, space: Any) -> list[Neighbour]:
        return self._cached_moves(self._neighbour_cache, neighbours, s, space)

    def _forward(self, s: SensorSet, space: Any) -> list[Neighbour]:
        return self._cached_moves(self._forward_cache, forward_neighbours, s, space)

    def _backward_moves(self, s: SensorSet, space: Any) -> list[Neighbour]:
        return self._cached_moves(self._backward_cache, backward_neighbours, s, space)

    def _added(self, s: SensorSet, candidates: list[Neighbour]) -> Mapping[str, frozenset[tuple[str, str, int]]]:
        """:func:`added_channels_by_key` once per set: the greedy path is replayed for every proposal.

        ``candidates`` is always ``self._forward(s)``, so the set's key names the answer.
        """
        out = self._added_cache.get(s.key)
        if out is None:
            out = added_channels_by_key(s, candidates, self._catalog)
            self._added_cache[s.key] = out
        return out

    def _propose(self, seen: _Seen, space: Any, number: int, excluded: set[str]) -> SensorSet:
        taken = set(seen.scores) | set(seen.pending) | excluded
        rng = np.random.default_rng([self._seed, number])
        if self._greedy:
            state = greedy_forward_state(
                seen.scores,
                space,
                self._catalog,
                pending=taken - set(seen.scores),
                forward=lambda s: self._forward(s, space),
                backward=(lambda s: self._backward_moves(s, space)) if self._backward else None,
                width=self._width,
                added=self._added,
            )
            if state.proposal is not None:
                return state.proposal
        else:
            for s in single_sensor_sets(space, self._catalog):
                if s.key not in taken:
                    return s
        proposal = self._pareto_step(seen, space, taken, rng)
        if proposal is not None:
            return proposal
        for _ in range(self._max_random_tries):
            s = random_sparse_set(space, rng)
            if s.key not in taken:
                return s
        return random_sparse_set(space, rng)

    def _pareto_step(self, seen: _Seen, space: Any, taken: set[str], rng: np.random.Generator) -> SensorSet | None:
        """The cheapest untried neighbour of a member of the first non-dominated layers.

        A member's weight is its share of untried neighbours, divided by
        ``(1 + cost rank) ** cheap_bias`` within its layer and by ``1 + layer``:
        the first layer (the front) and its cheap end come first, but the next
        layers are expanded too, because a set two moves from a front member
        (e.g. a third strain gauge) is reached only through a set just behind
        the front.  Deeper layers are peeled when these have nothing untried.
        """
        remaining = [k for k in seen.values if k in seen.sets]
        layer = 0
        while remaining:
            options, weights = [], []
            for _ in range(self._layers):
                if not remaining:
                    break
                pts = np.array([seen.values[k] for k in remaining])
                mask = non_dominated_mask(pts)
                front = sorted((k for k, m in zip(remaining, mask) if m), key=lambda k: (seen.values[k], k))
                for rank, k in enumerate(front):
                    near = self._neighbours(seen.sets[k], space)
                    untried = [n.sensor_set for n in near if n.key not in taken]
                    if untried:
                        options.append(untried[0])
                        weights.append(len(untried) / len(near) / (1.0 + rank) ** self._cheap_bias / (1.0 + layer))
                remaining = [k for k, m in zip(remaining, mask) if not m]
                layer += 1
            if options:
                w = np.asarray(weights)
                return options[int(rng.choice(len(options), p=w / w.sum()))]
        return None


def _combined_mre(trial: FrozenTrial) -> float:
    """The combined MRE % of a complete trial: its ``mre`` attribute, else the mean of its error objectives."""
    m = trial.user_attrs.get("mre")
    if m is not None and math.isfinite(float(m)):
        return float(m)
    if trial.values is not None and len(trial.values) > 1:
        return float(np.mean(trial.values[1:]))
    return math.inf
