"""Pure helpers of benchmarks/bench_search.py: hypervolume, error axis, sampler specs, projection."""

from __future__ import annotations

import importlib.util
import itertools
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from placement import search
from placement.config import SpaceConfig
from placement.errors import ConfigError
from placement.sensors import Placement, SensorSet

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_search.py"
_spec = importlib.util.spec_from_file_location("bench_search", _PATH)
assert _spec is not None and _spec.loader is not None
bench = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("bench_search", bench)  # dataclasses resolve annotations through sys.modules
_spec.loader.exec_module(bench)


def _grid_volume(points: np.ndarray, ref: np.ndarray) -> int:
    """Number of unit cells inside ``ref`` dominated by an integer point set (brute force)."""
    axes = [range(int(r)) for r in ref]
    count = 0
    for cell in itertools.product(*axes):
        # the cell [c, c+1) is dominated when some point is <= c in every objective
        if any(np.all(p <= np.array(cell)) for p in points):
            count += 1
    return count


def test_hypervolume_2d_hand_computed() -> None:
    # (1, 3) and (2, 1) against (4, 4): boxes 3·1 = 3 and 2·3 = 6, overlap [2, 4]×[3, 4] = 2 → 7
    pts = np.array([[1.0, 3.0], [2.0, 1.0]])
    assert bench.hypervolume_2d(pts, [4.0, 4.0]) == pytest.approx(7.0, abs=1e-12)
    # a dominated point, a duplicate, a NaN row and a point beyond the reference add nothing
    more = np.vstack([pts, [[3.0, 3.0], [2.0, 1.0], [np.nan, 0.0], [0.5, 5.0]]])
    assert bench.hypervolume_2d(more, [4.0, 4.0]) == pytest.approx(7.0, abs=1e-12)
    assert bench.hypervolume_2d(np.empty((0, 2)), [1.0, 1.0]) == 0.0


def test_hypervolume_3d_hand_computed() -> None:
    # two boxes against (2, 2, 2): (0, 0, 1) dominates 2·2·1 = 4, (1, 1, 0) dominates 1·1·2 = 2,
    # overlap 1·1·1 = 1 → 5
    pts = np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    assert bench.hypervolume(pts, [2.0, 2.0, 2.0]) == pytest.approx(5.0, abs=1e-12)
    with pytest.raises(ValueError, match="2 or 3 objectives"):
        bench.hypervolume(np.zeros((1, 4)), [1.0] * 4)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 7), st.integers(0, 7)), min_size=0, max_size=12))
def test_hypervolume_2d_matches_grid_count(raw: list[tuple[int, int]]) -> None:
    pts = np.array(raw, dtype=float).reshape(-1, 2)
    ref = np.array([8.0, 8.0])
    assert bench.hypervolume_2d(pts, ref) == pytest.approx(_grid_volume(pts, ref), abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4), st.integers(0, 4)), min_size=1, max_size=8))
def test_hypervolume_3d_matches_grid_count(raw: list[tuple[int, int, int]]) -> None:
    pts = np.array(raw, dtype=float)
    ref = np.array([5.0, 5.0, 5.0])
    assert bench.hypervolume(pts, ref) == pytest.approx(_grid_volume(pts, ref), abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 10), st.floats(0, 10)), min_size=1, max_size=15), st.integers(0, 14))
def test_hypervolume_monotone_in_points(raw: list[tuple[float, float]], k: int) -> None:
    # a subset never dominates more than the whole set (what "fraction of the exhaustive front" relies on)
    pts = np.array(raw)
    ref = [11.0, 11.0]
    assert bench.hypervolume_2d(pts[: k + 1], ref) <= bench.hypervolume_2d(pts, ref) + 1e-9


def test_error_axis() -> None:
    np.testing.assert_allclose(bench.error_axis(np.array([1.0, 10.0, 0.1]), "log"), [0.0, 1.0, -1.0])
    m = np.array([2.0, 3.0])
    out = bench.error_axis(m, "linear")
    np.testing.assert_array_equal(out, m)
    out[0] = 99.0
    assert m[0] == 2.0  # the caller's array is not aliased
    assert bench.error_axis(np.array([0.0]), "log")[0] == -np.inf
    with pytest.raises(ValueError, match="scale"):
        bench.error_axis(m, "sqrt")


def test_parse_sampler_spec() -> None:
    assert bench.parse_sampler_spec("tpe") == ("tpe", {})
    assert bench.parse_sampler_spec("nsga2:pop=20,mut=0.1") == ("nsga2", {"pop": 20, "mut": 0.1})
    assert not bench.budget_dependent("nsga2:pop=20") and bench.budget_dependent("nsga2:mut=0.1")
    for bad in ("cmaes", "tpe:pop=3", "nsga2:pop=1", "nsga2:mut=2", "nsga2:foo=1", "nsga2:pop=x"):
        with pytest.raises(ConfigError, match="--samplers"):
            bench.parse_sampler_spec(bad)


def test_project_onto_reduced_space() -> None:
    space = search.SearchSpace.from_config(SpaceConfig(**bench.REDUCED_SPACE))
    model3 = SensorSet.from_responses({"sidewall_r": ["A1", "A3"], "sidewall_l": ["U3"], "crown": ["U2"]})
    got = bench.project(model3, space)
    assert got is not None
    assert got.key == "sidewall_l:displacement:23x1|crown:displacement:23x1|sidewall_r:accelerometer:13x1"
    # a strain gauge has no cell in the space: dropped; nothing left gives None
    assert bench.project(SensorSet((Placement("crown", "strain_gauge", (1,), 1),)), space) is None
    # a count above the limit is clipped
    two = SensorSet((Placement("crown", "accelerometer", (1, 3), 2),))
    assert bench.project(two, space).key == "crown:accelerometer:13x1"  # type: ignore[union-attr]


def test_run_metrics_front_on_pool_scored_on_validation() -> None:
    rows = {
        "a": {"cost": 10.0, "mre": 5.0, "mre_validation": 10.0},
        "b": {"cost": 20.0, "mre": 1.0, "mre_validation": 1.0},
        "c": {"cost": 30.0, "mre": 2.0, "mre_validation": 0.1},  # dominated on the pool score: not on the front
        "d": {"cost": 60.0, "mre": float("nan"), "mre_validation": 0.5},
    }
    ref = (100.0, 2.0)
    got = bench.run_metrics(["a", "b", "c", "d", "a"], rows, 10, ref)
    # (10, log 10 = 1) and (20, log 1 = 0) against (100, 2): 90·1 + 80·1 = 170
    assert got["hv"] == pytest.approx(170.0, abs=1e-9)
    assert got["n_evals"] == 4 and got["n_front_50"] == 2
    assert got["best_50"] == pytest.approx(1.0) and got["best_200"] == pytest.approx(1.0)
    # only the first distinct set counted
    assert bench.run_metrics(["a", "b"], rows, 1, ref)["hv"] == pytest.approx(90.0, abs=1e-9)


def test_full_mode_quick_on_the_tiny_study(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    study = Path(__file__).resolve().parents[1] / "studies" / "tiny.yaml"
    code = bench.main(["--landscape", "full", "--quick", "--study", str(study), "--methods", "greedy", "greedy_fb", "local", "random",
                       "--cache-dir", str(tmp_path)])
    assert code == 0
    out = capsys.readouterr().out
    for method in ("greedy", "greedy_fb", "local", "random"):
        assert any(line.startswith(method + " ") for line in out.splitlines()), method
    curve = out.split("after n distinct evaluations")[1].split("\n\n")[0].splitlines()[2:]
    pct = [float(v) for line in curve for v in line.split()[1:]]
    assert pct and all(0.0 <= v <= 100.0 + 1e-6 for v in pct), "a subset never exceeds the best-known front"
    # a rerun is answered from the cached runs and evaluations
    assert bench.main(["--quick", "--study", str(study), "--methods", "local", "--cache-dir", str(tmp_path), "--report-only"]) == 0
