"""Sparse moves, the greedy path and the local-search sampler (placement.search.moves, placement.search.samplers)."""

from __future__ import annotations

import math
import multiprocessing
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placement import columns, pareto, search
from placement.search import moves
from placement.search.samplers import greedy, local
from placement.config import AXIS_SUBSETS, SpaceConfig, parse_config
from placement.search.moves import Neighbour, neighbours
from placement.search.samplers.local import LocalSearchSampler
from placement.names import POSITIONS
from placement.sensors import Placement, SensorCatalog, SensorSet

CATALOG = SensorCatalog()
TYPES = ("accelerometer", "displacement", "strain_gauge")

optuna.logging.set_verbosity(optuna.logging.ERROR)


# --------------------------------------------------------------------- strategies


@st.composite
def spaces(draw: Any) -> search.SearchSpace:
    positions = draw(st.lists(st.sampled_from(POSITIONS), min_size=1, max_size=4, unique=True))
    types = draw(st.lists(st.sampled_from(TYPES), min_size=1, max_size=3, unique=True))
    axes = {t: draw(st.lists(st.sampled_from(AXIS_SUBSETS), min_size=1, max_size=7, unique=True)) for t in types}
    max_count = draw(st.integers(1, 3))
    return search.SearchSpace.from_config(SpaceConfig(positions=positions, types=types, axes=axes, max_count=max_count))


@st.composite
def space_and_set(draw: Any) -> tuple[search.SearchSpace, SensorSet]:
    space = draw(spaces())
    placements = []
    for p, t in space.cells:
        if draw(st.booleans()):
            axes = draw(st.sampled_from(space.axes[t]))
            placements.append(Placement(p, t, tuple(int(a) for a in axes), draw(st.integers(1, space.max_count[p]))))
    return space, SensorSet(tuple(placements))


def _cells(s: SensorSet) -> dict[tuple[str, str], Placement]:
    return {(p.position, p.sensor): p for p in s}


def _differs_by(origin: SensorSet, n: Neighbour) -> bool:
    """Whether ``n`` is exactly its move away from ``origin`` (everything else unchanged)."""
    a, b = _cells(origin), _cells(n.sensor_set)
    gone = {k: v for k, v in a.items() if b.get(k) != v}
    new = {k: v for k, v in b.items() if a.get(k) != v}
    kind = n.move.kind
    if kind == "add":
        return not gone and len(new) == 1 and next(iter(new)) not in a and len(next(iter(new.values())).axes) >= 1 and next(iter(new.values())).count == 1
    if kind == "remove":
        return not new and len(gone) == 1
    if len(gone) != 1 or len(new) != 1:
        return False
    (ka, pa), (kb, pb) = next(iter(gone.items())), next(iter(new.items()))
    sa, sb = set(pa.axes), set(pb.axes)
    if kind in ("add_axis", "remove_axis", "swap_axis", "count+1", "count-1"):
        if ka != kb:
            return False
        if kind == "add_axis":
            return sa < sb and len(sb - sa) == 1 and pa.count == pb.count
        if kind == "remove_axis":
            return sb < sa and len(sa - sb) == 1 and pa.count == pb.count
        if kind == "swap_axis":
            return len(sa) == len(sb) and len(sa ^ sb) == 2 and pa.count == pb.count
        return pa.axes == pb.axes and pb.count - pa.count == (1 if kind == "count+1" else -1)
    if kind == "move":
        return ka[1] == kb[1] and ka[0] != kb[0] and pa.axes == pb.axes and pa.count == pb.count and kb not in a
    if kind == "retype":
        return ka[0] == kb[0] and ka[1] != kb[1] and pa.axes == pb.axes and pa.count == pb.count and kb not in a
    return False


# ------------------------------------------------------------------- move properties


@settings(max_examples=150, deadline=None)
@given(space_and_set())
def test_neighbours_are_valid_single_moves_in_cost_order(case: tuple[search.SearchSpace, SensorSet]) -> None:
    space, origin = case
    out = neighbours(origin, space, CATALOG)
    keys = [n.sensor_set.key for n in out]
    assert len(keys) == len(set(keys)), "each neighbour once"
    assert origin.key not in keys
    costs = [n.cost for n in out]
    assert costs == sorted(costs), "cheapest first"
    for n in out:
        space.encode(n.sensor_set)  # raises ConfigError outside the space
        assert len(n.sensor_set) >= 1, "never the empty set"
        assert n.cost == pytest.approx(n.sensor_set.cost(CATALOG), abs=1e-9)
        assert _differs_by(origin, n), (origin.key, n.move, n.sensor_set.key)


@settings(max_examples=100, deadline=None)
@given(space_and_set())
def test_forward_moves_cost_more_backward_less(case: tuple[search.SearchSpace, SensorSet]) -> None:
    space, origin = case
    c0 = origin.cost(CATALOG)
    fwd = moves.forward_neighbours(origin, space, CATALOG)
    bwd = moves.backward_neighbours(origin, space, CATALOG)
    assert all(n.move.kind in moves.FORWARD_KINDS and n.cost > c0 for n in fwd)
    assert all(n.move.kind in moves.BACKWARD_KINDS and n.cost < c0 for n in bwd)
    # every one-sensor addition exists: one per empty cell and allowed smallest axis subset
    empty = [c for c in space.cells if c not in _cells(origin)]
    assert sum(n.move.kind == "add" for n in fwd) >= len(empty)


def test_neighbour_kinds_on_a_known_set() -> None:
    space = search.SearchSpace.from_config(SpaceConfig(positions=["crown", "sidewall_r"], types=["accelerometer", "strain_gauge"], max_count=2))
    s = SensorSet((Placement("crown", "accelerometer", (1, 3), 1),))
    by_kind: dict[str, list[str]] = {}
    for n in neighbours(s, space, CATALOG):
        by_kind.setdefault(n.move.kind, []).append(n.sensor_set.key)
    # 3 empty cells x 3 single axes
    assert len(by_kind["add"]) == 9
    assert "remove" not in by_kind  # removing the only placement leaves the empty set
    assert by_kind["add_axis"] == ["crown:accelerometer:123x1"]
    assert sorted(by_kind["remove_axis"]) == ["crown:accelerometer:1x1", "crown:accelerometer:3x1"]
    assert sorted(by_kind["swap_axis"]) == ["crown:accelerometer:12x1", "crown:accelerometer:23x1"]
    assert by_kind["count+1"] == ["crown:accelerometer:13x2"]
    assert by_kind["move"] == ["sidewall_r:accelerometer:13x1"]
    assert by_kind["retype"] == ["crown:strain_gauge:13x1"]


def test_single_sensor_sets_and_random_sparse() -> None:
    space = search.SearchSpace.from_config(SpaceConfig(max_count=2))
    singles = moves.single_sensor_sets(space, CATALOG)
    assert len(singles) == 7 * 3 * 3 and all(len(s) == 1 and len(s.placements[0].axes) == 1 for s in singles)
    rng = np.random.default_rng(0)
    for _ in range(50):
        s = moves.random_sparse_set(space, rng)
        assert 1 <= len(s) <= 3 and all(p.count == 1 for p in s)
        space.encode(s)


def test_non_dominated_mask_and_efficiency() -> None:
    pts = np.array([[1.0, 5.0], [2.0, 3.0], [2.0, 3.0], [3.0, 4.0], [4.0, 1.0]])
    np.testing.assert_array_equal(pareto.non_dominated_mask(pts), [True, True, False, False, True])
    assert greedy.efficiency(10.0, 0.0, 1.0, 10.0) == pytest.approx(0.1, abs=1e-12)
    assert greedy.efficiency(1.0, 0.0, 10.0, 10.0) == pytest.approx(-0.1, abs=1e-12)
    assert greedy.efficiency(1.0, 0.0, float("nan"), 10.0) == -math.inf


@settings(max_examples=60, deadline=None)
@given(space_and_set())
def test_added_channels_by_key_is_added_channels_per_neighbour(case: tuple[search.SearchSpace, SensorSet]) -> None:
    space, origin = case
    fwd = moves.forward_neighbours(origin, space, CATALOG)
    by_key = greedy.added_channels_by_key(origin, fwd, CATALOG)
    assert by_key == {n.key: greedy.added_channels(origin, n.sensor_set, CATALOG) for n in fwd}
    assert all(by_key[n.key] for n in fwd), "a forward move adds a channel"


def test_greedy_state_replays_the_path() -> None:
    space = search.SearchSpace.from_config(SpaceConfig(positions=["crown"], types=["accelerometer"], max_count=1))
    # the first step needs every single sensor
    state = greedy.greedy_forward_state({}, space, CATALOG)
    assert state.proposal is not None and state.proposal.key == "crown:accelerometer:1x1" and not state.path
    scores = {"crown:accelerometer:1x1": 10.0, "crown:accelerometer:2x1": 20.0, "crown:accelerometer:3x1": 5.0}
    state = greedy.greedy_forward_state(scores, space, CATALOG, pending=["crown:accelerometer:13x1"])
    assert [s.key for s in state.path] == ["crown:accelerometer:3x1"]
    assert state.proposal is not None and state.proposal.key == "crown:accelerometer:23x1"
    scores.update({"crown:accelerometer:23x1": 6.0})
    assert greedy.greedy_forward_state(scores, space, CATALOG, pending=["crown:accelerometer:13x1"]).waiting
    scores.update({"crown:accelerometer:13x1": 5.5})
    assert greedy.greedy_forward_state(scores, space, CATALOG).finished  # no addition lowers 5 %


# -------------------------------------------------------------------- the sampler


SMALL = SpaceConfig(positions=["sidewall_l", "crown", "sidewall_r"], types=["accelerometer", "displacement"],
                    axes={"accelerometer": ["1", "3", "13"], "displacement": ["2", "3", "23"]}, max_count=1)


def _information(space: search.SearchSpace, seed: int = 7) -> dict[tuple[str, str], np.ndarray]:
    """Per channel (position, response) a fixed, random information weight for each of two forces."""
    rng = np.random.default_rng(seed)
    out = {}
    for p, t in space.cells:
        for a in "123":
            out[(p, f"{CATALOG[t].symbol}{a}")] = rng.gamma(0.6, 1.0, size=2)
    return out


def synthetic_mre(s: SensorSet, info: dict[tuple[str, str], np.ndarray]) -> float:
    """A cheap deterministic error landscape: diminishing returns per force, a small penalty per channel."""
    if not len(s):
        return math.nan
    w = sum((info[(p, r)] * math.sqrt(c) for p, r, c in s.channels(CATALOG)), np.zeros(2))
    chans = len(s.channels(CATALOG))
    return float(np.mean(60.0 / (1.0 + 3.0 * w**1.5)) * (1.0 + 0.02 * chans))


class SyntheticObjective:
    """Objective of the flat encoding on :func:`synthetic_mre` (sets the attributes the sampler reads)."""

    def __init__(self, space: search.SearchSpace) -> None:
        self.space = space
        self.info = _information(space)

    def __call__(self, trial: optuna.Trial) -> tuple[float, float]:
        s = self.space.suggest(trial)
        trial.set_user_attr(columns.ATTR_KEY, s.key)
        m = synthetic_mre(s, self.info)
        trial.set_user_attr(columns.ATTR_FEASIBLE, bool(math.isfinite(m)))
        trial.set_user_attr("mre", None if not math.isfinite(m) else m)
        return s.cost(CATALOG), m


def _keys(study: optuna.Study) -> list[str]:
    return [t.user_attrs[columns.ATTR_KEY] for t in study.get_trials(deepcopy=False) if columns.ATTR_KEY in t.user_attrs]


def _study(storage: Any, space: search.SearchSpace, seed: int, name: str = "s") -> optuna.Study:
    return optuna.create_study(study_name=name, storage=storage, directions=["minimize", "minimize"],
                               sampler=LocalSearchSampler(space, CATALOG, seed=seed), load_if_exists=True)


def test_make_sampler_and_config_accept_local() -> None:
    space = search.SearchSpace.from_config(SMALL)
    sampler = search.make_sampler("local", seed=3, n_trials=10, space=space, catalog=CATALOG)
    assert isinstance(sampler, LocalSearchSampler)
    cfg = parse_config({"name": "x", "search": {"sampler": "local"}}, check_data=False)
    assert cfg.search.sampler == "local"


@pytest.mark.parametrize("backend", ["memory", "journal"])
def test_sampler_on_storages_never_repeats(backend: str, tmp_path: Path) -> None:
    space = search.SearchSpace.from_config(SMALL)
    storage: Any = (
        optuna.storages.InMemoryStorage()
        if backend == "memory"
        else optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(tmp_path / "j.log")))
    )
    study = _study(storage, space, seed=0)
    study.optimize(SyntheticObjective(space), n_trials=80)
    keys = _keys(study)
    assert len(keys) == 80 and len(set(keys)) == 80
    # the first trials are the single sensors, cheapest first
    singles = [s.key for s in moves.single_sensor_sets(space, CATALOG)]
    assert keys[: len(singles)] == singles


def test_two_samplers_sharing_one_study_interleaved() -> None:
    space = search.SearchSpace.from_config(SMALL)
    storage = optuna.storages.InMemoryStorage()
    a = _study(storage, space, seed=1)
    b = optuna.load_study(study_name="s", storage=storage, sampler=LocalSearchSampler(space, CATALOG, seed=2))
    objective = SyntheticObjective(space)
    for _ in range(40):
        # both ask before either tells: each must see the other's pending proposal
        ta, tb = a.ask(), b.ask()
        va, vb = objective(ta), objective(tb)
        a.tell(ta, va)
        b.tell(tb, vb)
    keys = _keys(a)
    assert len(keys) == 80 and len(set(keys)) == 80


def _worker(path: str, seed: int, n: int) -> None:
    space = search.SearchSpace.from_config(SMALL)
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(path))
    study = optuna.load_study(study_name="s", storage=storage, sampler=LocalSearchSampler(space, CATALOG, seed=seed))
    study.optimize(SyntheticObjective(space), n_trials=n)


def test_two_processes_sharing_a_journal_study(tmp_path: Path) -> None:
    space = search.SearchSpace.from_config(SMALL)
    path = str(tmp_path / "j.log")
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(path))
    _study(storage, space, seed=0)
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_worker, args=(path, seed, 40)) for seed in (1, 2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=300)
        assert p.exitcode == 0
    keys = _keys(optuna.load_study(study_name="s", storage=storage))
    assert len(keys) == 80 and len(set(keys)) == 80, f"{80 - len(set(keys))} duplicate proposals"


def _read_from_scratch(trials: list[optuna.trial.FrozenTrial], space: search.SearchSpace, exclude_trial: int) -> Any:
    """The sampler's reading of a study's trials (in number order), as it was before it kept finished ones."""
    decode = LocalSearchSampler(space, CATALOG)._decode
    seen = local._Seen({}, {}, {}, {})
    for t in trials:
        if t.number == exclude_trial:
            continue
        finished = t.state in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL)
        decoded = decode(t, space)
        key = t.user_attrs.get(columns.ATTR_KEY) or (decoded[0] if decoded else None)
        if key is None and not finished:
            key = t.system_attrs.get(local.PROPOSAL_ATTR)
        if key is None:
            continue
        if decoded is not None and decoded[0] == key:
            seen.sets.setdefault(key, decoded[1])
        if not finished:
            if t.state in (optuna.trial.TrialState.RUNNING, optuna.trial.TrialState.WAITING):
                seen.pending[key] = min(seen.pending.get(key, t.number), t.number)
            continue
        feasible = t.state == optuna.trial.TrialState.COMPLETE and t.values is not None and bool(t.user_attrs.get(columns.ATTR_FEASIBLE, True))
        feasible = feasible and all(float(c) <= 0 for c in t.constraints.values())
        mre = local._combined_mre(t) if feasible else math.inf
        if key not in seen.scores or mre < seen.scores[key]:
            seen.scores[key] = mre
        if feasible and t.values is not None and all(math.isfinite(v) for v in t.values):
            seen.values.setdefault(key, tuple(float(v) for v in t.values))
    for key in seen.scores:
        seen.pending.pop(key, None)
    return seen


def _rival_from_scratch(trials: list[optuna.trial.FrozenTrial], key: str, number: int) -> bool:
    return any(
        t.number != number and (t.system_attrs.get(local.PROPOSAL_ATTR) == key or t.user_attrs.get(columns.ATTR_KEY) == key)
        for t in trials
    )


@pytest.mark.parametrize("seed, shuffled", [(seed, False) for seed in range(6)] + [(seed, True) for seed in range(6, 8)])
def test_kept_reading_equals_a_reading_from_scratch_when_trials_finish_out_of_order(seed: int, shuffled: bool) -> None:
    """Trials of a few repeated sets start and finish in random order (as with several workers),
    some infeasible, failed, pruned or over a constraint, some with a key their parameters do not
    decode to; after every change one sampler's kept reading equals a reading of every trial.
    ``shuffled``: the study lists its trials out of number order, which no optuna storage does."""
    space = search.SearchSpace.from_config(SMALL)
    rng = np.random.default_rng(seed)
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=optuna.samplers.RandomSampler(seed=seed))
    sampler = LocalSearchSampler(space, CATALOG, seed=seed)
    pool = [space.decode(space.encode(s)) for s in moves.single_sensor_sets(space, CATALOG)[:4]]
    storage = study._storage
    running: list[optuna.Trial] = []
    n_out_of_order = 0
    listing = study.get_trials

    def out_of_order(deepcopy: bool = True, states: Any = None) -> list[optuna.trial.FrozenTrial]:
        trials = listing(deepcopy=deepcopy, states=states)
        return [trials[i] for i in rng.permutation(len(trials))]

    if shuffled:
        study.get_trials = out_of_order  # type: ignore[method-assign]

    def check() -> None:
        trials = listing(deepcopy=False)
        numbers = [t.number for t in trials]
        for exclude in {-1, *(int(rng.choice(numbers)) for _ in range(2) if numbers)}:
            kept, fresh = sampler._read(study, space, exclude_trial=exclude), _read_from_scratch(trials, space, exclude)
            assert kept == fresh
            # the order of values decides which of two identical points the front keeps
            assert list(kept.values) == list(fresh.values)
        for key in [s.key for s in pool] + ["nowhere"]:
            number = int(rng.choice(numbers)) if numbers else -1
            assert sampler._rival(study, space, key, number) == _rival_from_scratch(trials, key, number)

    for _ in range(70):
        if running and (len(running) >= 5 or rng.random() < 0.45):
            trial = running.pop(int(rng.integers(len(running))))
            n_out_of_order += any(t.number < trial.number for t in running)
            s = space.decode(trial.params) if len(trial.params) == len(space.distributions()) else None
            other = str(rng.choice([p.key for p in pool]))
            key = other if s is None or rng.random() < 0.15 else s.key
            if s is not None or rng.random() < 0.5:
                trial.set_user_attr(columns.ATTR_KEY, key)
            mre = float(rng.choice([1.0, 2.0, 3.0]))
            trial.set_user_attr("mre", mre if rng.random() < 0.9 else None)
            trial.set_user_attr(columns.ATTR_FEASIBLE, bool(rng.random() < 0.85))
            if rng.random() < 0.2:
                trial.set_constraint("budget", float(rng.choice([-1.0, 1.0])))
            fate = rng.random()
            if fate < 0.1:
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
            elif fate < 0.15:
                study.tell(trial, state=optuna.trial.TrialState.PRUNED)
            else:
                study.tell(trial, [s.cost(CATALOG) if s is not None else 1.0, mre])
        else:
            if rng.random() < 0.5:
                study.enqueue_trial(space.encode(pool[int(rng.integers(len(pool)))]))
            if rng.random() < 0.1:  # one left waiting: its parameters are not set yet
                study.enqueue_trial(space.encode(pool[0]))
            trial = study.ask()
            if rng.random() < 0.8:  # the proposal is written before the parameters (and may differ)
                storage.set_trial_system_attr(trial._trial_id, local.PROPOSAL_ATTR, str(rng.choice([p.key for p in pool])))
            if rng.random() < 0.9:
                space.suggest(trial)
            running.append(trial)
        check()
    assert n_out_of_order > 5, "the scenario must finish trials out of order"


def test_space_is_read_from_the_trials_when_not_given() -> None:
    space = search.SearchSpace.from_config(SMALL)
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=LocalSearchSampler(None, CATALOG, seed=0))
    study.enqueue_trial(space.encode(SensorSet((Placement("crown", "displacement", (2, 3), 1),))))
    study.optimize(SyntheticObjective(space), n_trials=20)
    keys = _keys(study)
    assert len(set(keys)) == 20 and keys[1] == moves.single_sensor_sets(space, CATALOG)[0].key


# ------------------------------------------------------------------ search quality


def _log_hv(points: list[tuple[float, float]], ref: tuple[float, float]) -> float:
    p = np.array(points, dtype=float).reshape(-1, 2)
    p = p[np.isfinite(p).all(axis=1)]
    p = p[pareto.non_dominated_mask(p)]
    q = np.column_stack([p[:, 0], np.log10(p[:, 1])])
    q = q[(q[:, 0] < ref[0]) & (q[:, 1] < ref[1])]
    q = q[np.lexsort((q[:, 1], q[:, 0]))]
    best = np.minimum.accumulate(q[:, 1]) if len(q) else q[:, 1]
    upper = np.concatenate(([ref[1]], best[:-1])) if len(q) else best
    return float(np.sum((ref[0] - q[:, 0]) * np.maximum(upper - best, 0.0)))


def test_local_search_reaches_the_exhaustive_front_ahead_of_random() -> None:
    """4 095 sets; in 150 trials (3.7 % of the space) local search reaches >= 99.5 % of the
    exhaustive log-hypervolume on every seed (measured: 99.99 %), and beats random search's
    mean by more than 2 points (random measured 91-96 %)."""
    space = search.SearchSpace.from_config(SMALL)
    info = _information(space)
    every = [(s.cost(CATALOG), synthetic_mre(s, info)) for s in space.enumerate()]
    assert len(every) == 4095
    ref = (1.1 * max(c for c, _ in every), math.log10(100.0))
    hv_star = _log_hv(every, ref)
    budget = 150
    local, rand = [], []
    for seed in range(3):
        for sampler, out in ((LocalSearchSampler(space, CATALOG, seed=seed), local), (optuna.samplers.RandomSampler(seed=seed), rand)):
            study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
            study.optimize(SyntheticObjective(space), n_trials=budget)
            pts = [tuple(t.values) for t in study.trials if t.values is not None]
            out.append(_log_hv(pts, ref) / hv_star)
    assert min(local) >= 0.995, local
    assert np.mean(local) > np.mean(rand) + 0.02, (local, rand)


def _drive(space: search.SearchSpace, table: dict[str, float], default: float, **options: Any) -> tuple[greedy.GreedyState, list[str]]:
    """Run the greedy state machine to its end, scoring each proposal from ``table`` (else ``default``)."""
    scores: dict[str, float] = {}
    asked: list[str] = []
    for _ in range(500):
        state = greedy.greedy_forward_state(scores, space, CATALOG, **options)
        if state.proposal is None:
            return state, asked
        asked.append(state.proposal.key)
        scores[state.proposal.key] = table.get(state.proposal.key, default)
    raise AssertionError("greedy path did not end")


def test_greedy_backward_steps_drop_a_redundant_sensor() -> None:
    space = search.SearchSpace.from_config(SpaceConfig(positions=["crown", "sidewall_r", "rim_r"], types=["accelerometer"], max_count=1))
    a, b, c = "crown:accelerometer:1x1", "sidewall_r:accelerometer:3x1", "rim_r:accelerometer:1x1"
    ab, abc, bc = f"{a}|{b}", f"{a}|{b}|{c}", f"{b}|{c}"
    table = {a: 10.0, ab: 5.0, abc: 1.0, bc: 0.9}
    forward, _ = _drive(space, table, 50.0)
    assert [s.key for s in forward.path] == [a, ab, abc] and forward.finished
    back, asked = _drive(space, table, 50.0, backward=lambda s: moves.backward_neighbours(s, space, CATALOG))
    # after reaching a+b+c the backward step finds that dropping crown A1 is better (0.9 % <= 1 %)
    assert [s.key for s in back.path][:4] == [a, ab, abc, bc] and back.finished
    assert len(asked) == len(set(asked))


def test_greedy_lazy_steps_evaluate_width_candidates() -> None:
    space = search.SearchSpace.from_config(SpaceConfig(positions=["crown", "sidewall_r", "rim_r"], types=["accelerometer"], max_count=1))
    a = "crown:accelerometer:1x1"
    full, asked_full = _drive(space, {a: 10.0}, 50.0)
    lazy, asked_lazy = _drive(space, {a: 10.0}, 50.0, width=3)
    n_singles = len(moves.single_sensor_sets(space, CATALOG))
    n_step2 = len(moves.forward_neighbours(SensorSet.from_responses({"crown": ["A1"]}), space, CATALOG))
    assert [s.key for s in full.path] == [s.key for s in lazy.path] == [a]
    assert len(asked_full) == n_singles + n_step2 and len(asked_lazy) == n_singles + 3
