"""The greedy cost-efficiency path: from the empty set, always the forward move with the largest error drop per euro.

Each step evaluates the forward moves (:data:`placement.search.moves.FORWARD_KINDS`)
of the current set and steps to the largest drop of log10 MRE per euro
(:func:`efficiency`), optionally followed by backward steps that drop a channel
the last addition made redundant.  :func:`greedy_forward_state` replays the path
on what has been evaluated and says what it needs next, so the path's state is
the study's trials, never process memory; the local-search sampler
(:mod:`placement.search.samplers.local`) walks it first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, Sequence

from ...sensors import SensorCatalog, SensorSet
from ..moves import Neighbour, forward_neighbours
from ..space import SearchSpace

__all__ = ["EMPTY_MRE_PCT", "GreedyState", "efficiency", "added_channels", "added_channels_by_key", "greedy_forward_state"]

#: The error charged to the empty set when the greedy path takes its first step, in %:
#: an estimator that knows nothing is about 100 % off, and only the ranking of the
#: first step's candidates depends on it (``log10(100) - log10(mre)`` per euro).
EMPTY_MRE_PCT = 100.0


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
    space: SearchSpace,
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
    space : SearchSpace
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
