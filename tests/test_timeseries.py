"""Tests of :mod:`placement.timeseries` on a synthetic rig log made from the embedded model.

The known answer: four conditions simulated with ``TireModel().simulate(n_samples=512)``
are played revolution after revolution at their own spin (time = angle / Ω), with a
speed ramp and two short transitions between them (curves, spin and condition channels
blend linearly in angle, so the log is continuous), one revolution dropped, encoder
jitter, additive sensor and hub noise, and a sampling rate unrelated to the grid.  The
curves between grid points are the trigonometric interpolant of the model's 512 samples,
so the model's own curves are the exact answer at the grid.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest
from scipy.signal import resample

from placement.data import Signals
from placement.errors import DataError
from placement.names import FORCES
from placement.tire import TireModel
from placement.timeseries import TimeSeriesResult, detect_passages, read_time_series

N_SAMPLES = 512
FS_HZ = 14_713.0  # unrelated to any revolution's sample count
ENCODER_ZERO_DEG = 123.4  # encoder reading at the contact centre
ENCODER_JITTER_DEG = 0.05
NOISE_SHARE = 0.002  # sensor noise σ as a share of the channel's peak-to-peak
HUB_NOISE_N = 20.0
POSITIONS = ("sidewall_l", "crown", "shoulder_r")
RESPONSES = ("A1", "A2", "A3", "LE2", "U2")  # vocabulary order, as Signals keeps them
CONDITIONS = pd.DataFrame(
    {
        "speed_kmh": [40.0, 70.0, 70.0, 70.0],
        "slip_angle_deg": [0.0, 0.0, 2.0, 0.0],
        "slip_ratio": [0.0, 0.0, 0.0, 0.05],
    }
)
# (condition or (from, to) for a transition, revolutions played).  The first and the last
# revolution are cut short by the log's ends; one revolution of condition 2 is dropped.
SCHEDULE: list[tuple[int | tuple[int, int], int]] = [(0, 9), ((0, 1), 6), (1, 8), ((1, 2), 3), (2, 9), ((2, 3), 3), (3, 9)]
DROPPED = 8 + 6 + 8 + 3 + 4  # played revolution index lost to a gap in the log
EXPECTED_REVOLUTIONS = [8, 8, 8, 8]  # with the encoder
EXPECTED_REVOLUTIONS_PASSAGES = [8, 8, 6, 8]  # without: the gap also breaks the passage intervals beside it

CHANNELS = {f"{p}.{r}": f"{p}_{r}".lower() for p in POSITIONS for r in RESPONSES}
FORCE_MAP = {"Fx": "hub_fx", "Fy": "hub_fy", "Fz": "hub_fz"}
CONDITION_MAP = {"speed_kmh": "v_kmh", "slip_angle_deg": "alpha_deg", "slip_ratio": "kappa", "load_N": "load"}


@dataclass(frozen=True)
class SyntheticLog:
    frame: pd.DataFrame
    truth: Signals
    peak_to_peak: np.ndarray  # (n_positions, n_responses)


def _played(rng: np.random.Generator) -> SyntheticLog:
    truth = TireModel().simulate(CONDITIONS, n_samples=N_SAMPLES, dtype=np.float64).subset(range(4))
    truth = Signals(
        values=truth.sel(list(POSITIONS), list(RESPONSES)),
        angle=truth.angle,
        conditions=truth.conditions,
        forces=truth.forces,
        derived=truth.derived,
        positions=POSITIONS,
        responses=RESPONSES,
    )
    n_cond = len(truth)
    flat = truth.values.reshape(n_cond, -1, N_SAMPLES)
    up = 16
    fine = resample(flat, N_SAMPLES * up, axis=-1)  # trigonometric interpolant of the grid samples
    fine_tau = -np.pi + 2 * np.pi * np.arange(N_SAMPLES * up) / (N_SAMPLES * up)

    # Per played revolution: start and end condition (equal when steady) and the blend.
    rev_from, rev_to, rev_w0, rev_w1 = [], [], [], []
    for what, count in SCHEDULE:
        a, b = (what, what) if isinstance(what, int) else what
        for j in range(count):
            rev_from.append(a)
            rev_to.append(b)
            rev_w0.append(j / count if a != b else 0.0)
            rev_w1.append((j + 1) / count if a != b else 0.0)
    rev_from, rev_to = np.array(rev_from), np.array(rev_to)
    rev_w0, rev_w1 = np.array(rev_w0), np.array(rev_w1)
    n_rev = rev_from.size

    def blend(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r = np.clip(np.floor((phi + np.pi) / (2 * np.pi)).astype(int), 0, n_rev - 1)
        frac = (phi + np.pi) / (2 * np.pi) - r
        w = rev_w0[r] + (rev_w1[r] - rev_w0[r]) * frac
        return r, w, rev_from[r], rev_to[r]

    start, stop = -np.pi + 0.3, 2 * np.pi * n_rev - np.pi - 0.3
    phi_f = np.linspace(start, stop, n_rev * 4096)
    _, w_f, a_f, b_f = blend(phi_f)
    spin = truth.derived["spin_rad_s"].to_numpy()
    omega_f = (1 - w_f) * spin[a_f] + w_f * spin[b_f]
    t_f = np.r_[0.0, np.cumsum(np.diff(phi_f) * 0.5 * (1 / omega_f[1:] + 1 / omega_f[:-1]))]
    t = np.arange(0.0, t_f[-1], 1 / FS_HZ)
    phi = np.interp(t, t_f, phi_f)
    r, w, a, b = blend(phi)
    tau = phi - 2 * np.pi * r
    wave = np.empty((t.size, flat.shape[1]))
    for ch in range(flat.shape[1]):
        at = np.stack([np.interp(tau, fine_tau, fine[c, ch], period=2 * np.pi) for c in range(n_cond)])
        wave[:, ch] = (1 - w) * at[a, np.arange(t.size)] + w * at[b, np.arange(t.size)]
    p2p = np.ptp(truth.values, axis=(0, 3))
    wave += rng.normal(size=wave.shape) * NOISE_SHARE * p2p.reshape(-1)

    cols: dict[str, np.ndarray] = {"time": t}
    for k, (pos, resp) in enumerate((p, q) for p in POSITIONS for q in RESPONSES):
        cols[CHANNELS[f"{pos}.{resp}"]] = wave[:, k]
    for name, col in FORCE_MAP.items():
        true = truth.forces[name].to_numpy()
        cols[col] = (1 - w) * true[a] + w * true[b] + rng.normal(scale=HUB_NOISE_N, size=t.size)
    noise = {"speed_kmh": 0.1, "slip_angle_deg": 0.02, "slip_ratio": 0.0005, "load_N": HUB_NOISE_N}
    for name, col in CONDITION_MAP.items():
        true = truth.conditions[name].to_numpy()
        cols[col] = (1 - w) * true[a] + w * true[b] + rng.normal(scale=noise[name], size=t.size)
    encoder = np.degrees(phi) + ENCODER_ZERO_DEG + rng.normal(scale=ENCODER_JITTER_DEG, size=t.size)
    cols["encoder_deg"] = np.mod(encoder, 360.0)
    frame = pd.DataFrame(cols)
    centre = 2 * np.pi * DROPPED
    hole = (phi > centre - np.pi + 0.5) & (phi < centre + np.pi - 0.5)
    return SyntheticLog(frame=frame.loc[~hole].reset_index(drop=True), truth=truth, peak_to_peak=p2p)


@pytest.fixture(scope="module")
def log() -> SyntheticLog:
    return _played(np.random.default_rng(20240611))


def _read(frame: pd.DataFrame | str, **kwargs: object) -> TimeSeriesResult:
    options: dict[str, object] = dict(
        conditions=CONDITION_MAP, encoder="encoder_deg", encoder_offset_deg=ENCODER_ZERO_DEG, n_samples=N_SAMPLES
    )
    options.update(kwargs)
    return read_time_series(frame, CHANNELS, FORCE_MAP, **options)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def result(log: SyntheticLog) -> TimeSeriesResult:
    return _read(log.frame, keep_revolutions=True)


def _relative_errors(values: np.ndarray, truth: np.ndarray, p2p: np.ndarray) -> tuple[float, float]:
    """Worst max-abs and worst RMS error over the channels, as shares of each channel's p2p."""
    err = (values - truth) / p2p[..., None]
    return float(np.abs(err).max()), float(np.sqrt((err**2).mean(axis=-1)).max())


def _excess_over_shift(values: np.ndarray, truth: Signals, p2p: np.ndarray, *, share: float, shift_rad: float) -> float:
    """Largest error beyond ``share`` of the channel's p2p plus what an angle shift of
    ``shift_rad`` changes the true curve by, as a share of the channel's p2p; ≤ 0 when
    the curves match that well.

    An origin found from the passages is only as good as the dip's symmetry about the
    contact centre; this bound holds whatever the curve's shape (sharp A2 peaks included).
    """
    slope = np.gradient(truth.values, truth.angle, axis=-1)
    allowed = share * p2p[..., None] + np.abs(slope) * shift_rad
    return float(((np.abs(values - truth.values) - allowed) / p2p[..., None]).max())


# ------------------------------------------------------------------- known answer
def test_conditions_and_revolutions_are_found(result: TimeSeriesResult) -> None:
    assert len(result.signals) == 4
    assert result.n_revolutions.tolist() == EXPECTED_REVOLUTIONS
    assert result.signals.meta["n_revolutions"] == EXPECTED_REVOLUTIONS
    # No condition is formed inside the ramp or the transitions: every kept segment's
    # revolutions are played at one steady condition.
    assert result.segments["kept"].sum() == 4
    # The first played revolution is cut short by the log's start and not listed.
    revs = result.revolutions.set_index("revolution")
    assert not revs.loc[DROPPED - 1, "complete"]
    assert revs.loc[[DROPPED - 2, DROPPED], "condition"].tolist() == [2, 2]


def test_conditions_match_the_played_ones(result: TimeSeriesResult, log: SyntheticLog) -> None:
    got, truth = result.signals, log.truth
    np.testing.assert_allclose(got.conditions["speed_kmh"], truth.conditions["speed_kmh"], atol=0.02)
    np.testing.assert_allclose(got.conditions["slip_angle_deg"], truth.conditions["slip_angle_deg"], atol=0.005)
    np.testing.assert_allclose(got.conditions["slip_ratio"], truth.conditions["slip_ratio"], atol=2e-4)
    np.testing.assert_allclose(got.derived["spin_rad_s"], truth.derived["spin_rad_s"], rtol=2e-4)
    np.testing.assert_allclose(got.derived["rolling_radius_m"], truth.derived["rolling_radius_m"], rtol=1e-3)
    assert got.meta["defaulted"] == ["pressure_MPa", "friction"]
    assert got.conditions["pressure_MPa"].tolist() == [0.24] * 4


def test_forces_match(result: TimeSeriesResult, log: SyntheticLog) -> None:
    # 20 N hub noise averaged over ≥ 8 revolutions of ≥ 1400 samples: well under 5 N.
    np.testing.assert_allclose(result.signals.forces[list(FORCES)], log.truth.forces[list(FORCES)], atol=5.0)


def test_per_revolution_curves_match_the_model(result: TimeSeriesResult, log: SyntheticLog) -> None:
    used = result.revolutions["condition"].to_numpy()
    assert result.revolution_values is not None
    worst_max, worst_rms = 0.0, 0.0
    for rev in np.flatnonzero(used >= 0):
        m, r = _relative_errors(result.revolution_values[rev], log.truth.values[used[rev]], log.peak_to_peak)
        worst_max, worst_rms = max(worst_max, m), max(worst_rms, r)
    # Measured over three seeds: max 0.9–1.3 %, RMS 0.21 % of the channel's p2p (sensor
    # noise σ = 0.2 %, encoder jitter 0.05°); 1.1 % with a sharp ±1500 m/s² A2 peak.
    assert worst_max < 0.02
    assert worst_rms < 0.005


def test_mean_curves_and_spread(result: TimeSeriesResult, log: SyntheticLog) -> None:
    worst_max, worst_rms = _relative_errors(result.signals.values, log.truth.values, log.peak_to_peak)
    # Measured: max 0.3–0.4 %, RMS 0.07 % (noise / √8 plus resampling; 0.05 % without
    # noise and jitter).
    assert worst_max < 0.01
    assert worst_rms < 0.002
    # The spread is the sensor noise seen through the resampling: σ at the samples,
    # a little less between them.
    ratio = result.spread.mean(axis=(0, 3)) / (NOISE_SHARE * log.peak_to_peak)
    assert np.all((ratio > 0.6) & (ratio < 1.2)), ratio
    assert result.spread.shape == result.signals.values.shape


def test_encoder_origin_estimated_from_passages(log: SyntheticLog) -> None:
    estimated = _read(log.frame, encoder_offset_deg=None)
    origin = estimated.signals.meta["angle_origin"]
    assert origin["method"] == "encoder, origin from passages"
    # Measured: 0.008° off (the crown A1 dip is centred to ≈ 3e-4 rad under slip).
    assert abs(origin["encoder_offset_deg"] - ENCODER_ZERO_DEG) < 0.03
    assert estimated.n_revolutions.tolist() == EXPECTED_REVOLUTIONS
    assert _excess_over_shift(estimated.signals.values, log.truth, log.peak_to_peak, share=0.005, shift_rad=np.radians(0.03)) < 0


def test_without_encoder_passages_from_crown_a1(log: SyntheticLog) -> None:
    got = _read(log.frame.drop(columns="encoder_deg"), encoder=None)
    assert got.signals.meta["angle_origin"]["method"] == "passages"
    assert got.n_revolutions.tolist() == EXPECTED_REVOLUTIONS_PASSAGES
    # Measured with the liner-point tire model: max 1.9 % of p2p (the sharp crown A2
    # edge peaks, where the A1 dip's midpoint is a few 1e-4 rad off the contact
    # centre), RMS 0.16 %; the origin bound is 7e-4 rad (0.04°).
    assert _excess_over_shift(got.signals.values, log.truth, log.peak_to_peak, share=0.005, shift_rad=7e-4) < 0
    assert _relative_errors(got.signals.values, log.truth.values, log.peak_to_peak)[1] < 0.005
    np.testing.assert_allclose(got.signals.derived["spin_rad_s"], log.truth.derived["spin_rad_s"], rtol=2e-4)
    np.testing.assert_allclose(got.signals.forces[list(FORCES)], log.truth.forces[list(FORCES)], atol=5.0)


def test_detect_passages_one_per_revolution(log: SyntheticLog) -> None:
    frame = log.frame
    times = detect_passages(frame["time"].to_numpy(), frame["crown_a1"].to_numpy())
    played = sum(n for _, n in SCHEDULE)
    assert times.size == played - 1  # the dropped revolution has no passage


def test_user_windows(log: SyntheticLog, result: TimeSeriesResult) -> None:
    spans = result.signals.meta["time_span_s"]
    got = _read(log.frame, windows=[(a - 1e-3, b + 1e-3) for a, b in spans])
    assert got.n_revolutions.tolist() == EXPECTED_REVOLUTIONS
    np.testing.assert_allclose(got.signals.values, result.signals.values)


# ------------------------------------------------------------------- file formats
def test_csv_round_trip(log: SyntheticLog, result: TimeSeriesResult, tmp_path: pytest.TempPathFactory) -> None:
    path = tmp_path / "rig.csv"  # type: ignore[operator]
    log.frame.to_csv(path, index=False, float_format="%.10g")
    got = _read(str(path))
    assert got.n_revolutions.tolist() == EXPECTED_REVOLUTIONS
    np.testing.assert_allclose(got.signals.values, result.signals.values, atol=1e-6 * log.peak_to_peak.max())
    assert got.signals.meta["log"] == str(path)


def test_mdf4_round_trip(log: SyntheticLog, result: TimeSeriesResult, tmp_path: pytest.TempPathFactory) -> None:
    asammdf = pytest.importorskip("asammdf", reason="asammdf not installed (pip install 'placement[mdf]')")
    path = tmp_path / "rig.mf4"  # type: ignore[operator]
    t = log.frame["time"].to_numpy()
    mdf = asammdf.MDF(version="4.10")
    fast = [asammdf.Signal(log.frame[c].to_numpy(), t, name=c) for c in log.frame.columns if c != "time" and not c.startswith("hub_")]
    # Hub forces on a slower raster of their own, as a separate logger group would.
    slow = [asammdf.Signal(log.frame[c].to_numpy()[::10], t[::10], name=c) for c in FORCE_MAP.values()]
    mdf.append(fast)
    mdf.append(slow)
    mdf.save(path, overwrite=True)
    mdf.close()
    got = _read(str(path))
    assert got.n_revolutions.tolist() == EXPECTED_REVOLUTIONS
    np.testing.assert_allclose(got.signals.values, result.signals.values, atol=1e-9 * log.peak_to_peak.max())
    np.testing.assert_allclose(got.signals.forces, result.signals.forces, atol=5.0)


def test_mdf_without_asammdf_says_how_to_install(tmp_path: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "rig.mf4"  # type: ignore[operator]
    path.write_bytes(b"MDF     4.10    ")
    monkeypatch.setitem(sys.modules, "asammdf", None)  # makes `import asammdf` fail
    with pytest.raises(DataError, match=r"rig\.mf4: reading MDF needs asammdf; pip install 'placement\[mdf\]'"):
        _read(str(path))


# ------------------------------------------------------------------- validation
def test_missing_channel_is_named(log: SyntheticLog, tmp_path: pytest.TempPathFactory) -> None:
    path = tmp_path / "short.csv"  # type: ignore[operator]
    log.frame.iloc[:2000].drop(columns="crown_a2").to_csv(path, index=False)
    with pytest.raises(DataError, match=r"short\.csv: no channel 'crown_a2' \(fix the channel mapping or the export\)"):
        _read(str(path))


def test_missing_time_column_is_named(log: SyntheticLog) -> None:
    with pytest.raises(DataError, match=r"log: no time column 't_s' \(pass time= with its name\)"):
        _read(log.frame, time="t_s")


def test_non_monotonic_time(log: SyntheticLog) -> None:
    frame = log.frame.copy()
    frame.loc[1000, "time"] = frame.loc[998, "time"]
    with pytest.raises(DataError, match=r"log: time column 'time' is not increasing at row 1001 .* sort the log"):
        _read(frame)


def test_nan_run_raises_or_drops(log: SyntheticLog) -> None:
    frame = log.frame.copy()
    t = frame["time"].to_numpy()
    first = int(np.searchsorted(t, 0.5))
    frame.loc[first : first + 4, "crown_u2"] = np.nan
    with pytest.raises(DataError, match=r"log: channel 'crown_u2' has a run of 5 NaN samples from t = 0\.5.*nan_policy='drop'"):
        _read(frame)
    dropped = _read(frame, nan_policy="drop")
    assert dropped.n_revolutions.tolist() == [EXPECTED_REVOLUTIONS[0] - 1, *EXPECTED_REVOLUTIONS[1:]]


def test_too_few_revolutions(log: SyntheticLog) -> None:
    short = log.frame.loc[log.frame["time"] < 0.6]
    with pytest.raises(DataError, match=r"log: only 2 complete revolutions in the log \(need min_revolutions = 5\)"):
        _read(short)


def test_no_segment_long_enough(log: SyntheticLog) -> None:
    with pytest.raises(DataError, match=r"no steady segment of min_revolutions = 9 revolutions; the longest has 8 .*lower min_revolutions"):
        _read(log.frame, min_revolutions=9)


def test_window_shorter_than_minimum(log: SyntheticLog, result: TimeSeriesResult) -> None:
    a, _ = result.signals.meta["time_span_s"][1]
    with pytest.raises(DataError, match=r"window 0 \(t = .*\) holds 2 complete revolutions, fewer than min_revolutions = 5"):
        _read(log.frame, windows=[(a - 1e-3, a + 0.21)])


def test_window_across_a_ramp_is_not_steady(log: SyntheticLog, result: TimeSeriesResult) -> None:
    (a, _), (_, b) = result.signals.meta["time_span_s"][:2]
    with pytest.raises(DataError, match=r"window 0 .* is not steady: \w+ varies beyond its tolerance"):
        _read(log.frame, windows=[(a, b)])


def test_channel_grid_must_be_complete(log: SyntheticLog) -> None:
    partial = {k: v for k, v in CHANNELS.items() if k != "crown.A2"}
    with pytest.raises(DataError, match=r"channels: crown\.A2 is not mapped"):
        read_time_series(log.frame, partial, FORCE_MAP, encoder="encoder_deg")


def test_unknown_channel_key(log: SyntheticLog) -> None:
    with pytest.raises(DataError, match=r"channels: 'crwn\.A1' is not 'position\.response'"):
        read_time_series(log.frame, {"crwn.A1": "crown_a1"}, FORCE_MAP)


def test_unmapped_force(log: SyntheticLog) -> None:
    with pytest.raises(DataError, match=r"forces: Fy is not mapped"):
        read_time_series(log.frame, CHANNELS, {"Fx": "hub_fx", "Fz": "hub_fz"})


def test_bad_option_value(log: SyntheticLog) -> None:
    with pytest.raises(DataError, match=r"encoder_unit must be one of \['deg', 'rad'\], got 'grad'"):
        _read(log.frame, encoder_unit="grad")
