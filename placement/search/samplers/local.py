"""The Pareto local-search sampler (``search.sampler: local``, the default) built on the sparse moves.

1. *Greedy cost-efficiency path* (:mod:`placement.search.samplers.greedy`): from
   the empty set, evaluate every forward move (``add``, ``add_axis``,
   ``count+1``) of the current set, cheapest first, then step to the one with
   the largest drop of log10 MRE per euro; stop when no move lowers the error.
   Its first step is every single-sensor set of the space.
2. *Pareto local search*: pick a member of the current non-dominated feasible
   set of completed trials, weighted toward the cheap end and toward members
   with many untried neighbours, and propose its cheapest untried neighbour.
3. A random sparse set (one to three sensors) when no front member has an
   untried neighbour.

Its state is the study's trials (``config_key`` user attribute, parameters of
running trials, a proposal system attribute), never process memory apart from
caches, so it works on any storage and with several worker processes sharing
one study.  Randomness comes from ``(seed, trial.number)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
import optuna
from optuna.distributions import BaseDistribution
from optuna.samplers import BaseSampler, RandomSampler
from optuna.trial import FrozenTrial, TrialState

from ... import optuna_compat as compat
from ...columns import ATTR_FEASIBLE, ATTR_KEY
from ...pareto import non_dominated_mask
from ...sensors import SensorCatalog, SensorSet
from ..moves import Neighbour, backward_neighbours, forward_neighbours, neighbours, random_sparse_set, single_sensor_sets
from ..space import SearchSpace, space_from_distributions
from .greedy import added_channels_by_key, greedy_forward_state

__all__ = ["LocalSearchSampler", "PROPOSAL_ATTR"]

#: System attribute holding the sampler's proposal (read by other workers before it is evaluated).
PROPOSAL_ATTR = "local_search:proposal"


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


class LocalSearchSampler(BaseSampler):
    """Greedy cost-efficiency path, then Pareto local search by sparse moves (see the module docstring).

    Parameters
    ----------
    space : placement.search.space.SearchSpace, optional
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
        forward move, the plain greedy step.  A lazy step costs fewer evaluations
        per step but may end the path before the dear end of the front
        (``docs/performance.md``, "Outer loop (search)").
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
        space: SearchSpace | None = None,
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
            compat.set_trial_system_attr(compat.study_storage(study), trial, PROPOSAL_ATTR, proposal.key)
            # Another worker may have chosen the same set meanwhile (see _rival).
            rival = self._rival(study, space, proposal.key, trial.number)
            if not rival:
                return space.encode(proposal)
            excluded.add(proposal.key)
        return space.encode(proposal)

    def sample_independent(self, study: optuna.Study, trial: FrozenTrial, param_name: str, param_distribution: BaseDistribution) -> Any:
        return self._independent.sample_independent(study, trial, param_name, param_distribution)

    # ------------------------------------------------------------------ reading
    def _resolve_space(self, study: optuna.Study) -> SearchSpace | None:
        if self._space is None:
            for t in study.get_trials(deepcopy=False):
                if t.distributions:
                    self._space = space_from_distributions(t.distributions)
                    if self._space is not None:
                        break
        return self._space

    def _distributions(self, space: SearchSpace) -> Mapping[str, BaseDistribution]:
        """``space.distributions()`` built once per space: every trial asks for it."""
        if self._distributions_of is not space:
            self._distributions_of, self._space_distributions = space, space.distributions()
        return self._space_distributions

    def _decode(self, trial: FrozenTrial, space: SearchSpace) -> tuple[str, SensorSet] | None:
        """The trial's set: its ``config_key`` attribute's set, decoded from its parameters."""
        if not all(name in trial.params for name in self._distributions(space)):
            return None
        try:
            s = space.decode(trial.params)
        except Exception:  # parameters from another encoding: not ours to interpret
            return None
        return s.key, s

    def _finish(self, trial: FrozenTrial, space: SearchSpace) -> _Finished:
        """What a finished trial tells the sampler (read once: it never changes)."""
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

    def _sync(self, study: optuna.Study, space: SearchSpace) -> list[FrozenTrial]:
        """Read the trials finished since the last call into the caches; returns the unfinished ones.

        Workers finish trials in any order, so one may finish below a number
        already taken in: then the kept fields are rebuilt in trial-number
        order, as a read of every trial from scratch would give them.
        """
        study_id = (id(compat.study_storage(study)), compat.study_id(study))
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

    def _read(self, study: optuna.Study, space: SearchSpace, *, exclude_trial: int) -> _Seen:
        """What the study's trials say, without trial ``exclude_trial`` (the one being proposed for).

        Finished trials come from the caches (:meth:`_sync`); only the
        unfinished ones are read again, as their parameters and proposals
        may still be written.
        """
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

    def _rival(self, study: optuna.Study, space: SearchSpace, key: str, number: int) -> bool:
        """Whether another trial holds the same set (proposed, or already evaluated).

        Read after this trial's own proposal was written: of two workers that chose
        the same set at once, at least the later reader sees the other and yields
        (both may yield; each then proposes again without that set), so no set is
        evaluated twice while untried ones exist.
        """
        unfinished = self._sync(study, space)
        if any(n != number for n in self._holders.get(key, ())):
            return True
        for t in unfinished:
            if t.number != number and (t.system_attrs.get(PROPOSAL_ATTR) == key or t.user_attrs.get(ATTR_KEY) == key):
                return True
        return False

    # ---------------------------------------------------------------- proposing
    def _cached_moves(
        self, cache: dict[str, list[Neighbour]], moves: Callable[..., list[Neighbour]], s: SensorSet, space: SearchSpace
    ) -> list[Neighbour]:
        """``moves(s, space, catalog)`` once per set: a neighbourhood is asked for again and again."""
        out = cache.get(s.key)
        if out is None:
            out = moves(s, space, self._catalog)
            cache[s.key] = out
        return out

    def _neighbours(self, s: SensorSet, space: SearchSpace) -> list[Neighbour]:
        return self._cached_moves(self._neighbour_cache, neighbours, s, space)

    def _forward(self, s: SensorSet, space: SearchSpace) -> list[Neighbour]:
        return self._cached_moves(self._forward_cache, forward_neighbours, s, space)

    def _backward_moves(self, s: SensorSet, space: SearchSpace) -> list[Neighbour]:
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

    def _propose(self, seen: _Seen, space: SearchSpace, number: int, excluded: set[str]) -> SensorSet:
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

    def _pareto_step(self, seen: _Seen, space: SearchSpace, taken: set[str], rng: np.random.Generator) -> SensorSet | None:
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
