"""Rig and vehicle time-series logs turned into per-revolution :class:`~placement.data.Signals`.

A rig or a logging vehicle records channels against *time*; ``placement`` works on
curves over *one revolution* at steady operating conditions.  :func:`read_time_series`
bridges the two: it finds the wheel angle, cuts the log into revolutions, resamples each
onto the angle grid, groups steady revolutions into conditions and returns their mean
curves, forces and conditions as a :class:`Signals`, with the revolution-to-revolution
spread beside it (:class:`TimeSeriesResult`).

What the log must contain
-------------------------
A CSV file (one column per channel plus a time column, default name ``time``, in s),
an MDF4 file (``.mf4``/``.mdf``, read with ``asammdf``: ``pip install placement[mdf]``;
channels on different rasters are interpolated linearly onto the raster of the densest
sensor channel), or a :class:`pandas.DataFrame` with the same columns.  All values in SI
units as :class:`Signals` stores them (m/s², log strain, m), forces in N and the
condition channels in the units their names say (``speed_kmh`` in km/h,
``pressure_MPa`` in MPa, ``slip_angle_deg`` in degrees, ``load_N`` in N, ``slip_ratio``
and ``friction`` dimensionless).

* **Sensor channels**, mapped ``{"crown.A1": "acc_crown_rad", ...}`` (position and
  response from :mod:`placement.names`).  The mapping must cover every response at every
  position it names (a :class:`Signals` is a position × response grid); all sensors are
  taken to sit at the same circumferential angle of the tire.
* **Hub forces** ``{"Fx": ..., "Fy": ..., "Fz": ...}`` in N.  ``Fz`` may be left out if
  a ``load_N`` condition channel is mapped (then ``Fz`` is the load), and ``load_N``
  defaults to ``Fz``.
* **Condition channels** (optional) ``{"speed_kmh": ..., "pressure_MPa": ...,
  "slip_ratio": ..., "slip_angle_deg": ..., "load_N": ..., "friction": ...}``.  Columns
  not mapped take ``defaults`` or else the rated values of
  :data:`placement.names.RATED_CONDITIONS`, and are listed in ``meta["defaulted"]``.
* **Wheel angle**: either an encoder channel (``encoder=``, in ``encoder_unit`` "deg" or
  "rad", wrapped to one turn or unwrapped, counting in either direction: it is unwrapped,
  turned to increase, and smoothed with a Savitzky–Golay filter of order 2 a quarter
  revolution long (``encoder_smoothing_rev``), which is exact for constant acceleration
  and averages encoder jitter and quantisation), or none, in which case the angle comes from the *contact passages*
  seen on one channel (``passage=``, default ``crown.A1``).

Angle origin
------------
``τ = 0`` is the moment the sensors pass the centre of the contact patch, entry at
``τ < 0`` (the :class:`Signals` convention); a revolution runs from ``τ = −π`` to ``π``
about its passage and is resampled onto ``τ_k = −π + 2πk/N`` (``n_samples = N``, the
grid of :func:`placement.tire.geometry.angle_grid`).

* With an encoder: ``τ = φ_enc − φ₀``, where ``φ₀`` is the encoder reading at which the
  sensors pass the contact centre.  Give it as ``encoder_offset_deg`` if you know it (the
  encoder's index mark relative to the sensor, measured on the rig); otherwise it is
  estimated as the circular mean, over all passages in the log, of the encoder reading at
  the detected passages.
* Without an encoder: each passage gets ``φ = 2πk`` and the angle between passages is
  interpolated in time by a cubic spline through the passages (the same as a straight
  line at steady spin, and exact when the spin changes steadily, so the revolutions
  beside a ramp stay aligned).  A revolution is
  used only if both passage intervals it spans are free of time gaps and lie within
  0.7–1.4 × the median of the five intervals around them (a missed or a spurious passage
  breaks that).
* Passage detection: on the chosen channel (``passage_polarity="dip"`` for the contact
  dip of crown A1, where the radial acceleration falls from Ω²R to ≈ 0; ``"peak"`` for a
  channel whose once-per-revolution feature is a maximum), every extremum whose
  prominence exceeds a quarter of the channel's local range (max − min over a centred
  1 s window, so that logs at very different speeds work) and that lies within a tenth
  of that range of the local extreme is one passage; its time is the
  midpoint of the feature at half its prominence, interpolated between samples.  The
  contact centre is taken to lie ``passage_offset_deg`` after that midpoint (0 for a
  symmetric dip).  The window must be longer than the slowest revolution (8 km/h for a
  0.3 m radius).  In a fast speed ramp the top of a slow revolution may pass for a dip
  next to fast ones; the interval check above then drops those revolutions, which a ramp
  would not make a condition of anyway.

Steady conditions: the grouping rule
------------------------------------
Every complete revolution gets the mean of each force and condition channel over the
revolution and its spin ``Ω = 2π / duration``.  Revolutions are then taken in time order
(revolutions lost to a gap, a NaN or a broken passage interval are skipped, neither
counted nor breaking a segment) and grouped greedily: a segment grows while, for every
quantity, ``max − min`` over the segment stays within its tolerance (absolute, in the
quantity's unit; for the spin relative to its mean); the revolution that breaks it starts
the next segment.  Segments of at least ``min_revolutions`` revolutions become
conditions; shorter ones (ramps, transients) are dropped and listed in
:attr:`TimeSeriesResult.segments` with ``kept = False``.  Default tolerances are in
:data:`DEFAULT_TOLERANCES` (e.g. 1 km/h, 0.2°, 100 N, 1 % of the spin); pass
``tolerances={...}`` to change some.  Alternatively pass ``windows=[(t0, t1), ...]``
(s): each window is one condition made of the complete revolutions inside it; it must
hold ``min_revolutions`` and be steady by the same tolerances, or a :class:`DataError`
says why.

Outputs
-------
:class:`TimeSeriesResult` with

* ``signals``: a :class:`Signals`, one row per condition: the mean curve of its
  revolutions, forces and conditions as segment means, ``derived["spin_rad_s"]`` the
  measured mean spin, ``rolling_radius_m = V(1 + κ)/Ω`` when speed is mapped (NaN
  otherwise), ``liner_radius_m`` as given, contact length and deflection NaN;
  ``meta`` records the source, the angle origin, the tolerances, the revolutions and
  time span per condition;
* ``spread``: the revolution-to-revolution standard deviation per sample (ddof = 1),
  the same shape and units as ``signals.values``; ``n_revolutions`` per condition;
* ``segments`` and ``revolutions``: tables of every segment and every revolution;
* ``revolution_values`` (with ``keep_revolutions=True``): every revolution's resampled
  curves, shape (n_revolutions, n_positions, n_responses, n_samples).

Every user error (missing channel, time not increasing, NaN in a channel with
``nan_policy="raise"``, too few revolutions, no steady segment long enough, a window
too short or not steady) is a one-line :class:`DataError` naming the file, the channel
and the fix.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline
from scipy.ndimage import maximum_filter1d, minimum_filter1d
from scipy.signal import find_peaks, peak_widths, savgol_filter

from .data import Signals
from .errors import DataError
from .names import CONDITION_COLUMNS, DERIVED_COLUMNS, FORCES, POSITIONS, RATED_CONDITIONS, RESPONSES

__all__ = [
    "read_time_series",
    "load_log",
    "TimeSeriesResult",
    "detect_passages",
    "encoder_angle",
    "passage_angle",
    "DEFAULT_TOLERANCES",
]

#: Largest spread (max − min over a segment of revolution means) of each quantity that
#: still counts as one steady condition; absolute in the quantity's unit, ``spin``
#: relative to the segment's mean spin.
DEFAULT_TOLERANCES: dict[str, float] = {
    "slip_ratio": 0.005,
    "slip_angle_deg": 0.2,
    "load_N": 100.0,
    "pressure_MPa": 0.005,
    "speed_kmh": 1.0,
    "friction": 0.05,
    "Fx": 100.0,
    "Fy": 100.0,
    "Fz": 100.0,
    "spin": 0.01,
}

# Liner radius under the crown of the embedded 205/55 R16 (PHYSICS.md), the default
# for a log that does not say.
_RB_M = 0.3035

# A time step longer than this multiple of the median step is a gap in the log.
_GAP_FACTOR = 1.5
# Passage detection: least prominence and greatest distance from the local extreme, as
# shares of the local range, and the window of that range (s); see the module docstring.
_PASSAGE_SHARE = 0.25
_PASSAGE_DEPTH = 0.1
_PASSAGE_WINDOW_S = 1.0
# Samples of the local interpolation polynomial (6: quintic, 0.05 % of p2p on the
# model's curves at 15 kHz and 70 km/h; 4, cubic, gives 0.16 %).
_STENCIL = 6
# Accepted passage interval relative to the median of the five around it.
_INTERVAL_RANGE = (0.7, 1.4)

@dataclass(frozen=True, eq=False)
class TimeSeriesResult:
    """What :func:`read_time_series` returns.

    Attributes
    ----------
    signals : Signals
        Mean curve, segment-mean forces and conditions, measured spin per condition.
    spread : ndarray, shape (n_conditions, n_positions, n_responses, n_samples)
        Revolution-to-revolution standard deviation per sample (ddof = 1), in the units
        of ``signals.values``.
    n_revolutions : ndarray of int, shape (n_conditions,)
        Revolutions averaged into each condition.
    segments : DataFrame
        One row per steady segment found (or window given): ``segment, condition``
        (−1 if dropped), ``kept, n_revolutions, t_start_s, t_end_s, first_revolution,
        last_revolution, broken_by`` (the quantity that ended the segment, "" at the end
        of the log).
    revolutions : DataFrame
        One row per revolution cut from the log: ``revolution, t_start_s, t_end_s,
        complete`` (no gap, NaN or broken passage interval), ``segment, condition``
        (−1 if none), ``spin_rad_s`` and the revolution mean of every force and mapped
        condition channel.
    revolution_values : ndarray or None
        With ``keep_revolutions=True``: the resampled curves of every revolution in
        ``revolutions`` (NaN where not complete), shape (n_revolutions, n_positions,
        n_responses, n_samples).
    """

    signals: Signals
    spread: np.ndarray
    n_revolutions: np.ndarray
    segments: pd.DataFrame
    revolutions: pd.DataFrame
    revolution_values: np.ndarray | None = None


# --------------------------------------------------------------------------- reading
def load_log(source: str | os.PathLike | pd.DataFrame, names: Sequence[str], *, time: str = "time") -> pd.DataFrame:
    """Read the named channels of a log into a frame with the time column first.

    Parameters
    ----------
    source : path or DataFrame
        ``.csv`` (one column per channel), ``.mf4``/``.mdf`` (MDF4 through ``asammdf``)
        or a frame with the columns.
    names : sequence of str
        Log channel names to read.
    time : str, keyword-only
        Name of the time column in s (CSV and DataFrame; MDF uses its own time base).

    Returns
    -------
    DataFrame
        Columns ``time`` then ``names``, float64.

    Raises
    ------
    DataError
        Missing file or channel, unreadable file, ``asammdf`` not installed.
    """
    names = list(dict.fromkeys(names))
    if isinstance(source, pd.DataFrame):
        frame, where = source, "log"
        return _select(frame, [time, *names], where, time)
    path = Path(source)
    if not path.is_file():
        raise DataError(f"{path}: no such log file; give the path of a .csv or .mf4 export")
    if path.suffix.lower() in (".mf4", ".mdf", ".dat"):
        return _read_mdf(path, names, time)
    try:
        frame = pd.read_csv(path, usecols=lambda c: c in set(names) | {time})
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise DataError(f"{path}: unreadable CSV ({exc})") from None
    return _select(frame, [time, *names], str(path), time)


def _select(frame: pd.DataFrame, columns: list[str], where: str, time: str) -> pd.DataFrame:
    for col in columns:
        if col not in frame.columns:
            what = "time column" if col == time else "channel"
            hint = "pass time= with its name" if col == time else "fix the channel mapping or the export"
            raise DataError(f"{where}: no {what} {col!r} ({hint}); the log has {_preview(frame.columns)}")
    out = pd.DataFrame({c: pd.to_numeric(frame[c], errors="coerce").to_numpy(dtype=float) for c in columns})
    return out.rename(columns={time: "time"}) if time != "time" else out


def _preview(columns: Sequence[str], n: int = 8) -> str:
    cols = [str(c) for c in columns]
    return str(cols[:n])[:-1] + (f", … {len(cols) - n} more]" if len(cols) > n else "]")


def _read_mdf(path: Path, names: list[str], time: str) -> pd.DataFrame:
    try:
        from asammdf import MDF  # optional extra; imported here so the package works without it
    except ImportError:
        raise DataError(f"{path}: reading MDF needs asammdf; pip install 'placement[mdf]' (or pip install asammdf)") from None
    try:
        mdf = MDF(str(path))
    except Exception as exc:  # asammdf raises many types for a bad file
        raise DataError(f"{path}: unreadable MDF ({exc.__class__.__name__}: {exc})") from None
    try:
        known = set(mdf.channels_db)
        missing = [n for n in names if n not in known]
        if missing:
            raise DataError(
                f"{path}: no channel {missing[0]!r} (fix the channel mapping or the export); the log has {_preview(sorted(known))}"
            )
        series = {n: mdf.get(n) for n in names}
    finally:
        mdf.close()
    # The densest raster is the sensors'; slower channels (forces, conditions) are
    # interpolated onto it, which is what a logger's own resampling would do.
    base = max(series.values(), key=lambda s: len(s.timestamps)).timestamps.astype(float)
    out = {"time": base}
    for name, sig in series.items():
        stamps, samples = sig.timestamps.astype(float), np.asarray(sig.samples, dtype=float)
        same = len(stamps) == len(base) and np.array_equal(stamps, base)
        if same:
            out[name] = samples
            continue
        # Hold the end values for one step of the slower raster (its last sample may
        # precede the fast raster's last by up to a step); beyond that it is unknown.
        held = np.interp(base, stamps, samples)
        step = float(np.median(np.diff(stamps))) if stamps.size > 1 else 0.0
        held[(base < stamps[0] - step) | (base > stamps[-1] + step)] = np.nan
        out[name] = held
    return pd.DataFrame(out)


# --------------------------------------------------------------------------- angle
def _gaps(time: np.ndarray) -> np.ndarray:
    """Boolean per step (length n − 1): True where the step is a gap in the log."""
    dt = np.diff(time)
    return dt > _GAP_FACTOR * np.median(dt)


def _keep_rows(breaks: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The break flags (length m − 1) of the kept rows: a removed row is a hole no
    revolution may span, like a gap."""
    idx = np.flatnonzero(keep)
    before = np.r_[0, np.cumsum(breaks)]
    return (before[idx[1:]] - before[idx[:-1]] > 0) | (np.diff(idx) > 1)


def _blocks(breaks: np.ndarray) -> list[slice]:
    """Contiguous sample ranges between the steps flagged in ``breaks`` (length n − 1)."""
    edges = np.flatnonzero(breaks) + 1
    starts = np.r_[0, edges]
    stops = np.r_[edges, breaks.size + 1]
    return [slice(int(a), int(b)) for a, b in zip(starts, stops)]


def encoder_angle(
    time: np.ndarray, raw: np.ndarray, *, unit: Literal["deg", "rad"] = "deg", smoothing_rev: float = 0.25
) -> np.ndarray:
    """Unwrapped, increasing, smoothed wheel angle from an encoder channel.

    Parameters
    ----------
    time : ndarray, shape (n,)
        Sample times in s, increasing.
    raw : ndarray, shape (n,)
        Encoder reading in ``unit``, wrapped to one turn or unwrapped, either direction.
    unit : {"deg", "rad"}, keyword-only
    smoothing_rev : float, keyword-only
        Length of the Savitzky–Golay window (order 2) in revolutions; 0 for none.  Longer
        averages more jitter (σ / √samples) but bends the angle where the spin changes
        abruptly (a ramp's start and end); a quarter revolution keeps that bend out of
        the next revolution's contact patch.

    Returns
    -------
    ndarray, shape (n,)
        Angle in rad.  Across a gap in the log the number of whole turns lost is
        estimated from the spin before the gap.
    """
    phi = np.radians(raw) if unit == "deg" else np.asarray(raw, dtype=float).copy()
    gaps = _gaps(time)
    blocks = _blocks(gaps)
    for block in blocks:
        phi[block] = np.unwrap(phi[block])
    sign = 1.0 if np.median(np.diff(phi[blocks[0]])) >= 0 else -1.0
    phi *= sign
    out = np.empty_like(phi)
    for i, block in enumerate(blocks):
        seg = phi[block]
        n = seg.size
        step = np.median(np.diff(seg)) if n > 1 else 0.0
        window = int(smoothing_rev * 2 * np.pi / step) if step > 0 else 0
        window = min(window, n if n % 2 else n - 1)
        window -= 1 - window % 2  # odd
        if window >= 5:
            # Order 2 is exact for constant angular acceleration.
            seg = savgol_filter(seg, window, 2, mode="interp")
        if i > 0:
            prev = out[blocks[i - 1]]
            k = max(2, min(50, prev.size // 10))
            spin = (prev[-1] - prev[-k]) / (time[blocks[i - 1]][-1] - time[blocks[i - 1]][-k])
            expected = prev[-1] + spin * (time[block][0] - time[blocks[i - 1]][-1])
            seg = seg + 2 * np.pi * np.round((expected - seg[0]) / (2 * np.pi))
        out[block] = seg
    return out


def detect_passages(time: np.ndarray, x: np.ndarray, *, polarity: Literal["dip", "peak"] = "dip") -> np.ndarray:
    """Times of the once-per-revolution feature (the contact passage) of a channel.

    Parameters
    ----------
    time : ndarray, shape (n,)
        Sample times in s.
    x : ndarray, shape (n,)
        The channel (e.g. crown A1, whose contact dip marks the passage); NaN samples
        are ignored.
    polarity : {"dip", "peak"}, keyword-only
        Whether the feature is a minimum or a maximum.

    Returns
    -------
    ndarray, shape (n_passages,)
        Midpoint times in s of each feature at half its prominence.
    """
    y = -np.asarray(x, dtype=float) if polarity == "dip" else np.asarray(x, dtype=float).copy()
    finite = np.isfinite(y)
    if not finite.all():
        y[~finite] = np.nanmedian(y)
    dt = float(np.median(np.diff(time)))
    width = max(3, int(round(_PASSAGE_WINDOW_S / dt)))
    top = maximum_filter1d(y, width, mode="nearest")
    local = top - minimum_filter1d(y, width, mode="nearest")
    # Prominent *and* near the extreme: the crown A1 dip reaches ≈ 0 while the top of
    # the wheel, also prominent against the deep troughs beside the dip, stays near Ω²R.
    peaks, props = find_peaks(y, height=top - _PASSAGE_DEPTH * local, prominence=_PASSAGE_SHARE * local)
    if peaks.size == 0:
        return np.empty(0)
    _, _, left, right = peak_widths(y, peaks, rel_height=0.5, prominence_data=(props["prominences"], props["left_bases"], props["right_bases"]))
    return np.interp(0.5 * (left + right), np.arange(time.size), time)


def passage_angle(time: np.ndarray, passages: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Wheel angle interpolated linearly between passages, and which intervals are sound.

    Parameters
    ----------
    time : ndarray, shape (n,)
        Sample times in s.
    passages : ndarray, shape (m,)
        Passage times in s, increasing (``φ = 2πk`` at passage k).

    Returns
    -------
    angle : ndarray, shape (n,)
        rad; a cubic spline through the passages within each run of sound intervals,
        straight lines across unsound ones, extrapolated linearly outside the first and
        last passage.
    sound : ndarray of bool, shape (m − 1,)
        Interval k (passage k to k + 1) holds no gap in the log and lasts 0.7–1.4 × the
        median of the five intervals around it.
    """
    k = 2 * np.pi * np.arange(passages.size)
    intervals = np.diff(passages)
    padded = np.pad(intervals, 2, mode="edge")
    local = np.median(np.lib.stride_tricks.sliding_window_view(padded, 5), axis=1)
    ratio = intervals / local
    sound = (ratio > _INTERVAL_RANGE[0]) & (ratio < _INTERVAL_RANGE[1])
    gap_steps = np.flatnonzero(_gaps(time))
    if gap_steps.size:
        which = np.searchsorted(passages, time[gap_steps], side="right") - 1
        inside = (which >= 0) & (which < intervals.size)
        sound[which[inside]] = False
    angle = np.interp(time, passages, k)
    # Within each run of sound intervals a cubic spline through the passages replaces the
    # straight lines: the same where the spin is steady, and exact for a steadily
    # changing spin, which keeps the revolutions beside a ramp aligned.
    breaks = np.flatnonzero(~sound)
    for first, last in zip(np.r_[0, breaks + 1], np.r_[breaks, intervals.size]):
        if last - first >= 2:
            run = slice(int(first), int(last) + 1)
            inside = (time >= passages[run][0]) & (time <= passages[run][-1])
            angle[inside] = CubicSpline(passages[run], k[run])(time[inside])
    # Linear extrapolation at the ends with the first and last interval's spin.
    if passages.size >= 2:
        before, after = time < passages[0], time > passages[-1]
        angle[before] = (time[before] - passages[0]) * 2 * np.pi / intervals[0]
        angle[after] = k[-1] + (time[after] - passages[-1]) * 2 * np.pi / intervals[-1]
    return angle, sound


# --------------------------------------------------------------------------- cutting
def _local_lagrange(x: np.ndarray, y: np.ndarray, targets: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """Local Lagrange interpolation of ``y`` (n, n_ch) at ``targets`` (m,), rows ``lo:hi``.

    A polynomial through the :data:`_STENCIL` samples around each target, all within
    one contiguous block: exact to high order for a signal sampled a few times per grid
    step, and it touches only the samples next to the grid points (a global spline over
    a long log costs far more).  Returns shape (m, n_ch).
    """
    half = _STENCIL // 2
    j = np.searchsorted(x, targets, side="right") - half  # first point of the stencil
    j = np.clip(j, lo, hi - _STENCIL)
    xs = x[j[:, None] + np.arange(_STENCIL)]  # (m, stencil)
    d = targets[:, None] - xs
    out = np.zeros((targets.size, y.shape[1]))
    for i in range(_STENCIL):
        w = np.ones(targets.size)
        for k in range(_STENCIL):
            if k != i:
                w *= d[:, k] / (xs[:, i] - xs[:, k])
        out += w[:, None] * y[j + i]
    return out


def _cut(
    time: np.ndarray,
    phi: np.ndarray,
    curves: np.ndarray,
    scalars: np.ndarray,
    breaks: np.ndarray,
    centres: np.ndarray,
    grid: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Resample the sensor channels of each revolution onto the grid.

    ``curves`` (n, n_ch) and ``scalars`` (n, n_sc) are the log's sensor and
    force/condition columns; ``breaks`` (n − 1) flags the steps a revolution may not
    span; ``centres`` (n_rev,) the angle of each revolution's passage.  Returns the
    curves (n_rev, n_ch, n_grid), the revolution means of the scalars (n_rev, n_sc), the
    start and end times (s) and whether each revolution is complete.
    """
    n_rev = centres.size
    lo, hi = centres - np.pi, centres + np.pi
    block_id = np.r_[0, np.cumsum(breaks)]
    i0 = np.searchsorted(phi, lo, side="left")  # first sample inside
    i1 = np.searchsorted(phi, hi, side="left")  # first sample past the end
    complete = (i0 > 0) & (i1 < phi.size) & (i1 - i0 > 8)
    safe0, safe1 = np.clip(i0 - 1, 0, phi.size - 1), np.clip(i1, 0, phi.size - 1)
    complete &= block_id[safe0] == block_id[safe1]
    out = np.full((n_rev, curves.shape[1], grid.size), np.nan)
    for block in _blocks(breaks):
        mine = np.flatnonzero(complete & (safe0 >= block.start) & (safe1 < block.stop))
        if mine.size == 0 or block.stop - block.start < _STENCIL:
            continue
        targets = (centres[mine, None] + grid[None, :]).ravel()
        at = _local_lagrange(phi, curves, targets, block.start, block.stop)
        out[mine] = at.reshape(mine.size, grid.size, -1).transpose(0, 2, 1)
    csum = np.vstack([np.zeros((1, scalars.shape[1])), np.cumsum(scalars, axis=0)])
    count = np.maximum(i1 - i0, 1)[:, None]
    means = (csum[np.clip(i1, 0, phi.size)] - csum[np.clip(i0, 0, phi.size)]) / count
    t_lo = np.interp(lo, phi, time)
    t_hi = np.interp(hi, phi, time)
    return out, means, t_lo, t_hi, complete


# --------------------------------------------------------------------------- grouping
def _spread_exceeds(block: np.ndarray, spin: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """Per quantity, whether max − min over the rows of ``block`` exceeds ``tol``.

    ``block`` (m, q) holds the scalar quantities; ``spin`` (m,) is judged relative to
    its mean with the last entry of ``tol``.
    """
    span = np.nanmax(block, axis=0) - np.nanmin(block, axis=0)
    rel = (spin.max() - spin.min()) / spin.mean()
    return np.r_[span > tol[:-1], rel > tol[-1]]


def _group(quantities: np.ndarray, spin: np.ndarray, tol: np.ndarray, names: list[str]) -> list[tuple[int, int, str]]:
    """Greedy steady segments over the rows (complete revolutions, time order).

    ``quantities`` (m, q) are the revolution means, ``spin`` (m,) in rad/s, ``tol``
    (q + 1,) the tolerances with the spin's (relative) last.  Returns
    ``(first_row, stop_row, broken_by)`` per segment.
    """
    segments: list[tuple[int, int, str]] = []
    n = spin.size
    start = 0
    # Running extremes make one pass enough: the rule only needs max − min.
    lo, hi = quantities[0].copy(), quantities[0].copy()
    s_lo = s_hi = s_sum = float(spin[0])
    for i in range(1, n):
        q, w = quantities[i], float(spin[i])
        new_lo, new_hi = np.fmin(lo, q), np.fmax(hi, q)
        n_lo, n_hi, n_sum = min(s_lo, w), max(s_hi, w), s_sum + w
        bad = np.r_[(new_hi - new_lo) > tol[:-1], (n_hi - n_lo) / (n_sum / (i - start + 1)) > tol[-1]]
        if bad.any():
            segments.append((start, i, names[int(np.flatnonzero(bad)[0])]))
            start = i
            lo, hi = q.copy(), q.copy()
            s_lo = s_hi = s_sum = w
        else:
            lo, hi, s_lo, s_hi, s_sum = new_lo, new_hi, n_lo, n_hi, n_sum
    segments.append((start, n, ""))
    return segments


# --------------------------------------------------------------------------- main
def _parse_channels(channels: Mapping[object, str]) -> tuple[tuple[str, ...], tuple[str, ...], dict[tuple[str, str], str]]:
    parsed: dict[tuple[str, str], str] = {}
    for key, name in channels.items():
        pos, _, resp = key.partition(".") if isinstance(key, str) else (key[0], ".", key[1])  # type: ignore[index]
        if pos not in POSITIONS or resp not in RESPONSES:
            raise DataError(
                f"channels: {key!r} is not 'position.response'; positions are {list(POSITIONS)}, responses {list(RESPONSES)}"
            )
        parsed[(pos, resp)] = str(name)
    if not parsed:
        raise DataError("channels: map at least one sensor, e.g. {'crown.A1': 'acc_crown_rad'}")
    positions = tuple(p for p in POSITIONS if any(k[0] == p for k in parsed))
    responses = tuple(r for r in RESPONSES if any(k[1] == r for k in parsed))
    for p in positions:
        for r in responses:
            if (p, r) not in parsed:
                raise DataError(
                    f"channels: {p}.{r} is not mapped; a Signals is a position × response grid, "
                    f"so map {p}.{r} or drop the other {r} / {p} channels"
                )
    return positions, responses, parsed


def _check_time(t: np.ndarray, where: str, name: str) -> None:
    bad = ~np.isfinite(t)
    if bad.any():
        raise DataError(f"{where}: time column {name!r} has a missing value at row {int(np.flatnonzero(bad)[0]) + 1}; fix the export")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = int(back[0])
        raise DataError(
            f"{where}: time column {name!r} is not increasing at row {i + 2} (t = {t[i]:.6g} s then {t[i + 1]:.6g} s); "
            "sort the log, drop duplicate stamps or fix the logger's clock"
        )


def _nan_rows(frame: pd.DataFrame, names: Sequence[str], where: str, policy: str) -> np.ndarray:
    """Rows with a NaN in any used channel; raises on the first NaN run with ``policy="raise"``."""
    values = frame[list(names)].to_numpy()
    nan = np.isnan(values)
    if policy == "raise" and nan.any():
        col = int(np.flatnonzero(nan.any(axis=0))[0])
        rows = np.flatnonzero(nan[:, col])
        run_end = rows[0] + int(np.argmax(np.diff(np.r_[rows, rows[-1] + 2]) != 1))
        t = frame["time"].to_numpy()
        raise DataError(
            f"{where}: channel {names[col]!r} has a run of {run_end - rows[0] + 1} NaN samples from t = {t[rows[0]]:.6g} s "
            f"({rows.size} NaN in all); fill it, cut it from the log, or pass nan_policy='drop' to drop the revolutions it touches"
        )
    return nan.any(axis=1)


def read_time_series(
    log: str | os.PathLike | pd.DataFrame,
    channels: Mapping[object, str],
    forces: Mapping[str, str],
    *,
    conditions: Mapping[str, str] | None = None,
    time: str = "time",
    encoder: str | None = None,
    encoder_unit: Literal["deg", "rad"] = "deg",
    encoder_offset_deg: float | None = None,
    encoder_smoothing_rev: float = 0.25,
    passage: str = "crown.A1",
    passage_polarity: Literal["dip", "peak"] = "dip",
    passage_offset_deg: float = 0.0,
    n_samples: int = 512,
    min_revolutions: int = 5,
    tolerances: Mapping[str, float] | None = None,
    windows: Sequence[tuple[float, float]] | None = None,
    nan_policy: Literal["raise", "drop"] = "raise",
    defaults: Mapping[str, float] | None = None,
    liner_radius_m: float = _RB_M,
    keep_revolutions: bool = False,
) -> TimeSeriesResult:
    """Per-revolution :class:`Signals` from a time-series log (see the module docstring).

    Parameters
    ----------
    log : path or DataFrame
        ``.csv``, ``.mf4``/``.mdf`` (needs ``asammdf``) or a frame of columns.
    channels : mapping
        ``"position.response"`` (or ``(position, response)``) → log channel name.
    forces : mapping
        ``"Fx"``, ``"Fy"``, ``"Fz"`` → log channel name (N); ``Fz`` optional when
        ``load_N`` is in ``conditions``.
    conditions : mapping, keyword-only
        Condition column (``names.CONDITION_COLUMNS``) → log channel name.
    time : str, keyword-only
        Time column of a CSV or frame, s.
    encoder : str, keyword-only
        Encoder channel; None to take the angle from the passages.
    encoder_unit : {"deg", "rad"}, keyword-only
    encoder_offset_deg : float, keyword-only
        Encoder reading (deg) at which the sensors pass the contact centre; None to
        estimate it from the passages.
    encoder_smoothing_rev : float, keyword-only
        Window of the encoder smoothing in revolutions (see :func:`encoder_angle`).
    passage : str, keyword-only
        Channel whose once-per-revolution feature marks the passage: a key of
        ``channels`` or a log channel name.
    passage_polarity : {"dip", "peak"}, keyword-only
    passage_offset_deg : float, keyword-only
        Angle from the detected feature's midpoint to the contact centre, deg.
    n_samples : int, keyword-only
        Samples per revolution of the output grid ``τ_k = −π + 2πk/N``.
    min_revolutions : int, keyword-only
        Fewest revolutions a condition is made of (≥ 2, for the spread).
    tolerances : mapping, keyword-only
        Overrides of :data:`DEFAULT_TOLERANCES`.
    windows : sequence of (t0, t1), keyword-only
        Explicit condition windows in s instead of the automatic grouping.
    nan_policy : {"raise", "drop"}, keyword-only
        A NaN in a used channel is an error, or drops the revolutions it touches.
    defaults : mapping, keyword-only
        Values for condition columns not mapped (else the rated values).
    liner_radius_m : float, keyword-only
        Liner radius under the crown, m (for arc lengths downstream).
    keep_revolutions : bool, keyword-only
        Also return every revolution's curves.

    Returns
    -------
    TimeSeriesResult

    Raises
    ------
    DataError
        One line naming the file or channel and the fix (see the module docstring).
    """
    where = str(log) if not isinstance(log, pd.DataFrame) else "log"
    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 16:
        raise DataError(f"read_time_series: n_samples must be an integer >= 16, got {n_samples!r}")
    if isinstance(min_revolutions, bool) or not isinstance(min_revolutions, (int, np.integer)) or min_revolutions < 2:
        raise DataError(f"read_time_series: min_revolutions must be an integer >= 2 (the spread needs two), got {min_revolutions!r}")
    for option, value, allowed in (
        ("encoder_unit", encoder_unit, ("deg", "rad")),
        ("passage_polarity", passage_polarity, ("dip", "peak")),
        ("nan_policy", nan_policy, ("raise", "drop")),
    ):
        if value not in allowed:
            raise DataError(f"read_time_series: {option} must be one of {list(allowed)}, got {value!r}")
    positions, responses, sensor_map = _parse_channels(channels)
    conditions = dict(conditions or {})
    unknown = [k for k in conditions if k not in CONDITION_COLUMNS] + [k for k in forces if k not in FORCES]
    if unknown:
        raise DataError(f"read_time_series: unknown force or condition {unknown[0]!r}; forces are {list(FORCES)}, conditions {list(CONDITION_COLUMNS)}")
    need = ["Fx", "Fy"] + ([] if "load_N" in conditions else ["Fz"])
    lacking = [f for f in need if f not in forces]
    if lacking:
        raise DataError(f"forces: {lacking[0]} is not mapped; map the hub force channel {lacking[0]} (Fz may be replaced by a load_N condition channel)")
    tol = {**DEFAULT_TOLERANCES, **dict(tolerances or {})}
    bad_tol = [k for k in tol if k not in DEFAULT_TOLERANCES]
    if bad_tol:
        raise DataError(f"tolerances: unknown quantity {bad_tol[0]!r}; known: {list(DEFAULT_TOLERANCES)}")

    pair = tuple(passage.split(".", 1))
    if pair in sensor_map:
        passage_name = sensor_map[pair]  # type: ignore[index]
    elif len(pair) == 2 and pair[0] in POSITIONS and pair[1] in RESPONSES:
        raise DataError(f"passage: {passage} is not in channels; map it, or name the log channel to detect passages on with passage=")
    else:
        passage_name = passage
    needs_passages = encoder is None or encoder_offset_deg is None
    sensor_names = [sensor_map[(p, r)] for p in positions for r in responses]
    scalar_keys = [f for f in FORCES if f in forces] + [c for c in CONDITION_COLUMNS if c in conditions]
    scalar_names = [forces[k] if k in FORCES else conditions[k] for k in scalar_keys]
    extra = ([encoder] if encoder else []) + ([passage_name] if needs_passages else [])
    frame = load_log(log, sensor_names + scalar_names + extra, time=time)
    t = frame["time"].to_numpy()
    _check_time(t, where, time)
    used = list(dict.fromkeys(sensor_names + scalar_names + ([encoder] if encoder else [])))
    nan = _nan_rows(frame, used, where, nan_policy)
    breaks = _gaps(t)
    if nan.any():
        breaks = _keep_rows(breaks, ~nan)
        frame = frame.loc[~nan].reset_index(drop=True)
        t = frame["time"].to_numpy()

    # Wheel angle and revolution centres.
    origin: dict[str, object]
    sound_rev: np.ndarray | None = None
    if encoder:
        phi = encoder_angle(t, frame[encoder].to_numpy(), unit=encoder_unit, smoothing_rev=encoder_smoothing_rev)
        if encoder_offset_deg is None:
            passages = detect_passages(t, frame[passage_name].to_numpy(), polarity=passage_polarity)
            if passages.size == 0:
                raise DataError(f"{where}: no contact passage found on channel {passage_name!r}; give encoder_offset_deg or another passage channel")
            at = np.interp(passages, t, phi) + np.radians(passage_offset_deg)
            phi0 = float(np.angle(np.mean(np.exp(1j * at))))
            origin = {"method": "encoder, origin from passages", "encoder_offset_deg": float(np.degrees(phi0) % 360.0), "passages": int(passages.size)}
        else:
            phi0 = float(np.radians(encoder_offset_deg))
            origin = {"method": "encoder, origin given", "encoder_offset_deg": float(encoder_offset_deg) % 360.0}
        first = np.ceil((phi[0] - phi0 + np.pi) / (2 * np.pi))
        last = np.floor((phi[-1] - phi0 - np.pi) / (2 * np.pi))
        centres = phi0 + 2 * np.pi * np.arange(first, last + 1)
    else:
        passages = detect_passages(t, frame[passage_name].to_numpy(), polarity=passage_polarity)
        if passages.size < 3:
            raise DataError(
                f"{where}: found {passages.size} contact passages on channel {passage_name!r} (need 3 or more); "
                "check passage= and passage_polarity=, or map an encoder"
            )
        passages = passages + np.radians(passage_offset_deg) * np.diff(passages).mean() / (2 * np.pi)
        phi, sound = passage_angle(t, passages)
        centres = 2 * np.pi * np.arange(1, passages.size - 1)
        sound_rev = sound[:-1] & sound[1:]
        origin = {"method": "passages", "passage_channel": passage_name, "passages": int(passages.size)}
    keep = phi > np.maximum.accumulate(np.r_[-np.inf, phi[:-1]])
    if not keep.all():
        # Standstill or a backwards step: those samples carry no angle; drop them and
        # let no revolution span the hole.
        breaks = _keep_rows(breaks, keep)
        t, phi = t[keep], phi[keep]
        frame = frame.loc[keep].reset_index(drop=True)

    grid = -np.pi + 2 * np.pi * np.arange(n_samples) / n_samples
    curves, means, t_lo, t_hi, complete = _cut(
        t, phi, np.ascontiguousarray(frame[sensor_names].to_numpy()), frame[scalar_names].to_numpy(), breaks, centres, grid
    )
    if sound_rev is not None:
        complete &= sound_rev
    spin = 2 * np.pi / (t_hi - t_lo)
    n_complete = int(complete.sum())
    if n_complete < min_revolutions:
        raise DataError(
            f"{where}: only {n_complete} complete revolutions in the log (need min_revolutions = {min_revolutions}); "
            "log longer, remove gaps or NaN, or lower min_revolutions"
        )

    rows = np.flatnonzero(complete)
    tol_vec = np.array([tol[k] for k in scalar_keys] + [tol["spin"]])
    qnames = scalar_keys + ["spin"]
    if windows is None:
        raw_segments = _group(means[rows], spin[rows], tol_vec, qnames)
    else:
        raw_segments = []
        for i, (w0, w1) in enumerate(windows):
            inside = np.flatnonzero((t_lo[rows] >= w0) & (t_hi[rows] <= w1))
            if inside.size < min_revolutions:
                raise DataError(
                    f"{where}: window {i} (t = {w0:g}–{w1:g} s) holds {inside.size} complete revolutions, fewer than "
                    f"min_revolutions = {min_revolutions}; widen the window or lower min_revolutions"
                )
            bad = _spread_exceeds(means[rows[inside]], spin[rows[inside]], tol_vec)
            if bad.any():
                q = qnames[int(np.flatnonzero(bad)[0])]
                raise DataError(
                    f"{where}: window {i} (t = {w0:g}–{w1:g} s) is not steady: {q} varies beyond its tolerance "
                    f"{tol[q]:g}; narrow the window or pass tolerances={{{q!r}: ...}}"
                )
            raw_segments.append((int(inside[0]), int(inside[-1]) + 1, ""))

    segment_of = np.full(centres.size, -1)
    condition_of = np.full(centres.size, -1)
    seg_rows = []
    kept: list[np.ndarray] = []
    for s, (a, b, broken) in enumerate(raw_segments):
        members = rows[a:b]
        segment_of[members] = s
        ok = members.size >= min_revolutions
        if ok:
            condition_of[members] = len(kept)
            kept.append(members)
        seg_rows.append(
            {
                "segment": s,
                "condition": len(kept) - 1 if ok else -1,
                "kept": ok,
                "n_revolutions": int(members.size),
                "t_start_s": float(t_lo[members[0]]),
                "t_end_s": float(t_hi[members[-1]]),
                "first_revolution": int(members[0]),
                "last_revolution": int(members[-1]),
                "broken_by": broken,
            }
        )
    segments = pd.DataFrame(seg_rows)
    if not kept:
        longest = segments.loc[segments["n_revolutions"].idxmax()]
        raise DataError(
            f"{where}: no steady segment of min_revolutions = {min_revolutions} revolutions; the longest has "
            f"{longest['n_revolutions']} (t = {longest['t_start_s']:.3g}–{longest['t_end_s']:.3g} s, ended by "
            f"{longest['broken_by'] or 'the end of the log'}); hold conditions steadier, widen tolerances or lower min_revolutions"
        )

    shape = (len(positions), len(responses), n_samples)
    mean_curves = np.stack([curves[m].mean(axis=0) for m in kept]).reshape(len(kept), *shape)
    spread = np.stack([curves[m].std(axis=0, ddof=1) for m in kept]).reshape(len(kept), *shape)
    seg_means = np.stack([means[m].mean(axis=0) for m in kept])
    seg_spin = np.array([spin[m].mean() for m in kept])
    scalars = pd.DataFrame(seg_means, columns=scalar_keys)
    if "Fz" not in scalars:
        scalars["Fz"] = scalars["load_N"]
    fill = {**RATED_CONDITIONS, **dict(defaults or {})}
    cond_frame = pd.DataFrame(
        {c: scalars[c] if c in scalars else (scalars["Fz"] if c == "load_N" else np.full(len(kept), float(fill[c]))) for c in CONDITION_COLUMNS}
    )
    defaulted = [c for c in CONDITION_COLUMNS if c not in conditions and not (c == "load_N" and "Fz" in forces)]
    rolling = (
        cond_frame["speed_kmh"].to_numpy() / 3.6 * (1 + cond_frame["slip_ratio"].to_numpy()) / seg_spin
        if "speed_kmh" in conditions
        else np.full(len(kept), np.nan)
    )
    derived = pd.DataFrame(
        {
            "contact_half_length_m": np.nan,
            "deflection_m": np.nan,
            "spin_rad_s": seg_spin,
            "rolling_radius_m": rolling,
            "liner_radius_m": float(liner_radius_m),
        },
        index=range(len(kept)),
    )[list(DERIVED_COLUMNS)]
    n_rev = np.array([m.size for m in kept])
    meta = {
        "source": "placement.timeseries.read_time_series",
        "log": where,
        "channels": {f"{p}.{r}": sensor_map[(p, r)] for p in positions for r in responses},
        "angle_origin": origin,
        "tolerances": {k: tol[k] for k in qnames},
        "min_revolutions": int(min_revolutions),
        "n_revolutions": n_rev.tolist(),
        "time_span_s": [[float(t_lo[m[0]]), float(t_hi[m[-1]])] for m in kept],
        "defaulted": defaulted,
        "spread": "TimeSeriesResult.spread (std per sample across revolutions, ddof=1)",
    }
    signals = Signals(
        values=mean_curves,
        angle=grid,
        conditions=cond_frame,
        forces=scalars[list(FORCES)],
        derived=derived,
        positions=positions,
        responses=responses,
        meta=meta,
    )
    revolutions = pd.DataFrame(
        {
            "revolution": np.arange(centres.size),
            "t_start_s": t_lo,
            "t_end_s": t_hi,
            "complete": complete,
            "segment": segment_of,
            "condition": condition_of,
            "spin_rad_s": spin,
            **{k: means[:, i] for i, k in enumerate(scalar_keys)},
        }
    )
    values = curves.reshape(centres.size, *shape) if keep_revolutions else None
    return TimeSeriesResult(
        signals=signals, spread=spread, n_revolutions=n_rev, segments=segments, revolutions=revolutions, revolution_values=values
    )
