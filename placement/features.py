"""Characteristic values of every channel curve, vectorised over conditions.

A *channel* is one (position, response) signal over one revolution, sampled on the
angle grid ``τ`` (rad, contact centre at 0, entry at ``τ < 0``).  This module turns
each channel's curves, one per operating condition, into a feature vector of
**fixed length** with stable names ``"{position}.{response}.{feature}"``, the
characteristic values of the reference paper (Zhang et al. 2025, §5.1–5.2: ``h0``,
``h1 … h5``, ``S``, ``S1``, ``S2``) plus robust values that are defined on every
normal curve (sub-area extremes and means, contact-length estimates).

Windows: what the extraction may know
-------------------------------------
Features see only what a car measures (DESIGN.md, "measurable"): the channel's own
curve, the wheel spin ``Ω`` (``spin_rad_s``: a wheel-speed sensor; where a dataset
has none, :func:`measurable_geometry` derives it from speed and slip ratio with the
nominal rolling radius) and the tire's nominal geometry (liner radius ``R``,
``liner_radius_m``, by default :data:`~placement.names.NOMINAL_LINER_RADIUS_M`).
Lengths are arcs along the liner in mm, ``τ · R · 1000``.  Where the windows and
sub-area edges sit is set by a contact half-length ``a`` whose source is the
``windows`` mode:

``"estimated"`` (default, measurable)
    Two passes.  The curve is first read on the rated windows; the contact edges
    are located on the curve itself, by the cues :data:`LENGTH_CUES` lists for its
    response, and the curve is read again on windows of the half-length found.
    The cues follow the mechanism: in the patch the belt is flat against the road
    and it bends sharply at the entry and exit, so the radial acceleration ``A1``
    (curvature change times Ω²), the strains ``LE1 LE2 LE3`` (bending at the liner's
    offset from the neutral line), the radial displacement ``U1`` (the flat's
    edges are its steepest points) and the circumferential acceleration ``A2`` of
    the liner point (its sharp turns at entry and exit) show the edges at every
    position.  ``A3``, ``U2``, ``U3`` are shear- and translation-driven (the belt's
    rigid shift spreads over the revolution) and keep the rated windows.  Cues:
    ``peaks``, the outermost strong extrema before and after the centre (the
    ``contact_len`` rule), and ``slope``, the steepest points on either side (the
    ``contact_len_slope`` rule, outside the rated patch's middle quarter; the step between
    neighbouring samples there must exceed :data:`SLOPE_NOISE_FACTOR` · √2 σ, and
    a steepest point on its search interval's boundary is no edge).  The first cue that is found and plausible
    wins; plausible is a half-length within :data:`PLAUSIBLE_HALF_LENGTH` (0.4–1.6)
    rated half-lengths and a patch centre within :data:`MAX_CENTRE_OFFSET` (¼) of
    the half-length from ``τ = 0``.  A condition whose curve gives none (flat,
    noisy, implausible) keeps the rated windows and is counted ``rated_window``.
    The estimate is the patch *as this position sees it*: at the sidewalls and rims
    about 0.86 of the crown's true length (the footprint is shorter off the
    centre line), at the crown 0.95 (slopes) to 1.06 (peaks).  On the embedded
    model's extended design with measured noise the estimate correlates with the
    true 2a at 0.9–1.0 for these responses (``benchmarks/bench_windows.py``).
    Only the channel's own curve is read, so features stay cacheable per channel.
``"rated"`` (measurable)
    ``a`` = :data:`~placement.names.RATED_CONTACT_HALF_LENGTH_M` (74 mm: 2a = 148 mm
    at 4821 N and 0.24 MPa, the paper's Table 1) for every condition.
``"oracle"`` (not measurable; for comparison with earlier results only)
    ``a`` = the simulator's true ``contact_half_length_m`` (it tracks Fz with a
    correlation of 0.97: the windows hand the estimator the load); where it is
    unknown, ``|τ| ≤ FALLBACK_WINDOW_RAD`` and the sub-area features are NaN
    (``no_contact_length``).  The true length is never itself a feature
    (``window_half_len`` is NaN).

In ``"estimated"`` and ``"rated"`` modes nothing reads ``contact_half_length_m``,
``deflection_m`` or ``rolling_radius_m``: a dataset with true, constant or absent
(NaN) values there gives identical features.

* ground-deformation window: ``|τ| ≤ τ_w = f · a / R`` (at most π/2), with ``f`` from
  :data:`WINDOW_FACTOR` by response kind: 2.5 for accelerations and strains, whose
  structure sits at the contact edges, 6 for displacements, which reach broad
  extremes farther out (the embedded model's crown U2 peaks near ±4 a, ±55°, as
  the paper's Fig. 9 shows them beyond sub-areas A and C; a peak's prominence is
  measured inside the window, so the window must reach well past it);
* sub-areas: ``A`` entry ``[-τ_w, -a/R]``, ``B`` contact ``[-a/R, a/R]``, ``C`` exit
  ``[a/R, τ_w]``;
* baseline region: ``|τ| ≥ BASELINE_FROM_RAD`` (the quarter revolution around the top).

Feature table (``u`` is the channel's SI unit: m/s², log strain or m)

=====================  ======  =========================================================
name                   unit    meaning
=====================  ======  =========================================================
``h0``                 u       baseline: median over the baseline region (paper's h0,
                               "initial value" of crown U2)
``h1`` … ``h5``        u       values of the ``N_EXTREMA`` most prominent significant
                               extrema in the window, ordered by position (entry first),
                               sub-sample (3-point parabolic) interpolated; NaN where
                               fewer are found
``t1`` … ``t5``        mm      their positions, signed arc from the contact centre
``d12`` … ``d45``      mm      distance between consecutive extrema, ``t(k+1) − t(k)``
``n_extrema``          –       number of significant extrema in the window (all, not
                               only the five kept)
``S``                  mm      distance between the outermost kept extrema,
                               ``t_last − t_first`` (paper's S; needs ≥ 2 extrema)
``S1``                 mm      ``−t_first``: distance of the entry-side outermost extremum
                               to the contact centre (paper's S1)
``S2``                 mm      ``t_last``: distance of the exit-side outermost extremum
                               (paper's S2)
``max``, ``min``       u       largest and smallest value in the window (interpolated)
``max_at``, ``min_at`` mm      their positions
``ptp``                u       ``max − min``
``A_max`` … ``C_max``  u       largest value in sub-area A, B, C (interior extremum
                               interpolated, else the value at the sub-area's edge)
``A_max_at`` …         mm      its position
``A_min`` … ``C_min``  u       smallest value in each sub-area
``A_min_at`` …         mm      its position
``A_mean`` …           u       mean over each sub-area (exact integral of the
                               piecewise-linear curve between the exact boundaries)
``auc``                u·mm    ``∫ (y − h0) ds`` over the window, ``s`` the arc in mm
``contact_len``        mm      contact-length estimate from peaks: distance between the
                               outermost *strong* extremum (prominence at least
                               ``STRONG_FRACTION`` of the curve's largest) before and
                               after the centre; the peak-to-peak length of A1 / A2 /
                               LE2 in the literature (Cheli, Arat, Wei)
``contact_len_slope``  mm      contact-length estimate from slopes: distance between the
                               steepest points on the entry and on the exit side (the
                               edges of the flat patch in U1, LE curves)
``window_half_len``    mm      the contact half-length ``a`` the windows and sub-areas
                               of this curve were cut with: the curve's own estimate,
                               or 74 where it fell back (``rated_window``) and in
                               rated mode; NaN in oracle mode
``*_n``                –, mm   accelerations only: every amplitude feature above (h0…h5,
                               max, min, ptp, sub-area max/min/mean) divided by ``Ω²R``;
                               ``auc_n`` in mm
=====================  ======  =========================================================

Extremum detection
------------------
An extremum is *significant* when its topographic prominence within the window
(``scipy.signal.peak_prominences`` semantics; minima as maxima of ``−y``) is at least

    ``thr = max(NOISE_FACTOR · σ, REL_PROMINENCE · ptp_window, resolution)``

where ``σ`` is the curve's white-noise standard deviation — the caller's
``noise_sd`` or, by default, the robust estimate ``1.4826 · median|Δ²y| / √6`` over
the baseline region, where the clean curve is smooth so the second difference is
noise — and ``resolution`` a tiny per-kind floor (:data:`RESOLUTION`) that makes
round-off flat.  A curve whose window peak-to-peak does not exceed
``max(NOISE_FACTOR · σ, resolution)`` is *flat*.  The noise estimate assumes noise
that is white on the grid; a band-limited reading (sensor rate below the grid rate)
has correlated samples, so pass the sensor's ``noise_sd`` then.

The search runs in one C call for all conditions: the windows of every condition
(maxima of ``y`` and of ``−y``) are laid end to end, with a wall of a huge value
outside each condition's own window, so that no prominence walk leaves its own
window and each condition's result is exactly what a per-curve call would give.

NaN and warnings
----------------
Every feature that cannot be found is NaN, and the curve is counted under a reason:

``non_finite``        the curve holds ±inf: every feature NaN
``truncated``         NaN inside the window: every feature but ``h0`` NaN (NaN outside
                      the window is ignored)
``flat``              no structure above the noise: extrema, positions, distances and
                      contact lengths NaN (values, means and ``h0`` stay defined)
``fewer_extrema``     fewer than ``N_EXTREMA`` significant extrema: the empty slots NaN
``no_contact_peaks``  no strong extremum on the entry or on the exit side
``no_baseline``       no finite sample in the baseline region: ``h0``, ``auc`` NaN
``no_contact_length`` ``a`` unknown (oracle mode only): sub-area features NaN
``rated_window``      estimated mode: the curve showed no plausible contact length,
                      so it was read on the rated windows (no feature is NaN for it)
``no_radius``         ``R`` unknown: every mm feature NaN (``*_n`` too)
``no_spin``           ``Ω`` unknown: every ``*_n`` feature NaN

:func:`extract_channel` returns these counts and issues at most one
:class:`~placement.errors.FeatureWarning` per call summarising them
(``warn=False`` silences it for inner loops that keep the counts);
:func:`extract` issues one for the whole bank.
"""

from __future__ import annotations

import warnings
from collections import Counter
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.signal import find_peaks

from .errors import ConfigError, DataError, FeatureWarning
from .measurable import measurable_geometry
from .names import (
    NOMINAL_LINER_RADIUS_M,
    NOMINAL_ROLLING_RADIUS_M,
    POSITIONS,
    RATED_CONTACT_HALF_LENGTH_M,
    RESPONSE_KIND,
    RESPONSES,
)

__all__ = [
    "FeatureBank",
    "FeatureOptions",
    "extract",
    "extract_channel",
    "feature_names",
    "measurable_geometry",
    "WINDOW_MODES",
    "LENGTH_CUES",
    "PLAUSIBLE_HALF_LENGTH",
    "MAX_CENTRE_OFFSET",
    "SLOPE_NOISE_FACTOR",
    "N_EXTREMA",
    "WINDOW_FACTOR",
    "STRONG_FRACTION",
    "FALLBACK_WINDOW_RAD",
    "BASELINE_FROM_RAD",
    "NOISE_FACTOR",
    "REL_PROMINENCE",
    "RESOLUTION",
]

#: Extremum slots h1 … h5 per channel (the paper's largest count, right-sidewall A3).
N_EXTREMA = 5
#: Window half-width in contact half-lengths, by response kind (see the module docstring).
WINDOW_FACTOR: dict[str, float] = {"acceleration": 2.5, "strain": 2.5, "displacement": 6.0}
#: An extremum counts for ``contact_len`` when its prominence is at least this
#: fraction of the curve's largest: the contact edges, not the ripple beyond them.
STRONG_FRACTION = 0.25
#: Window half-width (rad) where the contact half-length is unknown.
FALLBACK_WINDOW_RAD = np.pi / 4
#: The baseline region is ``|τ| ≥ BASELINE_FROM_RAD``.
BASELINE_FROM_RAD = 0.75 * np.pi
#: Significance threshold in noise standard deviations.  White noise makes local
#: extrema whose prominence grows slowly with the number of samples a walk can
#: cover.  A single bump plus noise at 512 samples per revolution shows a spurious
#: extremum on about 0.3 % of curves at 8 σ in an acceleration window (7 σ: 3 %,
#: 6 σ: 12 %) and about 1 % in the 2.4 times longer displacement window; the price
#: is that structure below about 8 σ is not resolved (tests/test_features.py).
NOISE_FACTOR = 8.0
#: Significance floor as a fraction of the window's peak-to-peak, against the
#: ripple a clean model curve may carry from spectral differentiation.
REL_PROMINENCE = 0.01
#: Smallest structure taken as real, per response kind, in SI units: far below any
#: sensor's noise, far above round-off of physically zero channels.
RESOLUTION: dict[str, float] = {"acceleration": 1e-6, "strain": 1e-12, "displacement": 1e-12}

#: Where the windows and sub-area edges come from (see the module docstring).
WINDOW_MODES: tuple[str, ...] = ("estimated", "rated", "oracle")
#: Per response, the cues of its own curve that locate the contact edges, in order of
#: trust; a response not listed never shows the patch reliably and keeps the rated
#: windows in ``"estimated"`` mode.  ``"peaks"``: the outermost strong extrema before
#: and after the centre (``contact_len``); ``"slope"``: the steepest points on the entry
#: and exit side (``contact_len_slope``).  Why these (module docstring, "Windows"):
#: the belt is flat in the patch and bends sharply at its edges, which the radial
#: acceleration, the strains and the radial displacement of every position follow.
LENGTH_CUES: dict[str, tuple[str, ...]] = {
    "A1": ("slope", "peaks"),
    "A2": ("peaks", "slope"),
    "LE1": ("slope", "peaks"),
    "LE2": ("peaks", "slope"),
    "LE3": ("slope",),
    "U1": ("slope",),
}
#: An estimated half-length is plausible inside this range, in rated half-lengths
#: (30–118 mm for the 205/55 R16; the extended design's 47–100 mm at the crown, about
#: 40–86 mm as the sidewalls see it, lie inside).
PLAUSIBLE_HALF_LENGTH: tuple[float, float] = (0.4, 1.6)
#: ... and when the estimated patch centre is within this fraction of its
#: half-length of the contact centre (a slip angle shifts the patch a little, not more).
MAX_CENTRE_OFFSET = 0.25
#: A steepest point counts as a contact edge when its step between neighbouring
#: samples exceeds this many standard deviations of a white-noise difference
#: (√2 σ): the largest of ~150 such differences on one side of a window is about 3.
SLOPE_NOISE_FACTOR = 5.0

_MAD_TO_SD = 1.482602218505602  # 1 / Φ⁻¹(3/4): MAD of a normal to its σ
_D2_SD = np.sqrt(6.0)  # sd of a second difference of white noise, in σ
_WALL = np.finfo(np.float64).max / 4  # higher than any curve, finite to keep arithmetic quiet
_MIN_BASELINE_SAMPLES = 8

_AREAS = ("A", "B", "C")
_AMPLITUDE_AREA = [f"{area}_{stat}" for area in _AREAS for stat in ("max", "min", "mean")]


@dataclass(frozen=True)
class FeatureOptions:
    """Tunable constants of the extraction; the defaults are the module constants.

    Parameters
    ----------
    n_extrema : int
        Extremum slots ``h1 … h{n}`` (changes the feature names).
    window_factor : float, optional
        Window half-width in contact half-lengths; by default
        :data:`WINDOW_FACTOR` of the response kind.
    noise_factor : float
        Significance threshold in noise standard deviations.
    rel_prominence : float
        Significance floor as a fraction of the window peak-to-peak.
    """

    n_extrema: int = N_EXTREMA
    window_factor: float | None = None
    noise_factor: float = NOISE_FACTOR
    rel_prominence: float = REL_PROMINENCE

    def __post_init__(self) -> None:
        if int(self.n_extrema) != self.n_extrema or not 1 <= self.n_extrema <= 20:
            raise ConfigError(f"FeatureOptions.n_extrema must be an integer in 1..20, got {self.n_extrema!r}")
        if self.window_factor is not None and not (np.isfinite(self.window_factor) and self.window_factor > 1.0):
            raise ConfigError(f"FeatureOptions.window_factor must be finite and > 1 (contact half-lengths), got {self.window_factor!r}")
        if not (np.isfinite(self.noise_factor) and self.noise_factor > 0):
            raise ConfigError(f"FeatureOptions.noise_factor must be finite and > 0, got {self.noise_factor!r}")
        if not 0.0 <= self.rel_prominence < 1.0:
            raise ConfigError(f"FeatureOptions.rel_prominence must be in [0, 1), got {self.rel_prominence!r}")


_DEFAULT_OPTIONS = FeatureOptions()


def _base_names(k: int) -> tuple[list[str], list[str]]:
    """(all base feature names, the amplitude ones that get an ``_n`` twin)."""
    slots_h = [f"h{i}" for i in range(1, k + 1)]
    slots_t = [f"t{i}" for i in range(1, k + 1)]
    gaps = [f"d{i}{i + 1}" for i in range(1, k)]
    area = [f"{a}_{s}" for a in _AREAS for s in ("max", "max_at", "min", "min_at", "mean")]
    names = (
        ["h0"] + slots_h + slots_t + gaps + ["n_extrema", "S", "S1", "S2", "max", "max_at", "min", "min_at", "ptp"]
        + area + ["auc", "contact_len", "contact_len_slope", "window_half_len"]
    )
    amplitude = ["h0"] + slots_h + ["max", "min", "ptp"] + _AMPLITUDE_AREA + ["auc"]
    return names, amplitude


def feature_names(position: str, response: str, *, options: FeatureOptions | None = None) -> list[str]:
    """The feature names of one channel, in the column order of :func:`extract_channel`.

    Returns
    -------
    list of str
        ``"{position}.{response}.{feature}"``; 43 names, 62 for an acceleration
        (with the default five extremum slots).
    """
    _check_channel(position, response)
    names, amplitude = _base_names((options or _DEFAULT_OPTIONS).n_extrema)
    if RESPONSE_KIND[response] == "acceleration":
        names = names + [f"{a}_n" for a in amplitude]
    return [f"{position}.{response}.{f}" for f in names]


def _check_channel(position: str, response: str) -> None:
    if position not in POSITIONS:
        raise ConfigError(f"unknown position {position!r}; valid: {list(POSITIONS)}")
    if response not in RESPONSES:
        raise ConfigError(f"unknown response {response!r}; valid: {list(RESPONSES)}")


# ---------------------------------------------------------------------------- numerics
def _vertex(
    x0: np.ndarray, x1: np.ndarray, x2: np.ndarray, y0: np.ndarray, y1: np.ndarray, y2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Vertex of the parabola through three points (any spacing), shape of the inputs.

    The offset from ``x1`` is clipped to the bracketing interval, and a flat
    triple (plateau) keeps ``x1``.
    """
    h1 = x1 - x0
    h2 = x2 - x1
    s1 = (y1 - y0) / h1
    s2 = (y2 - y1) / h2
    curv = (s2 - s1) / (h1 + h2)  # half the second derivative
    slope = s1 + curv * h1  # first derivative at x1
    safe = np.where(curv != 0.0, curv, 1.0)
    off = np.where(curv != 0.0, -slope / (2.0 * safe), 0.0)
    off = np.clip(off, -h1, h2)
    return x1 + off, y1 + slope * off + curv * off * off


def _median_rows(v: np.ndarray) -> np.ndarray:
    """Median of each row of a finite (n, L) array; a full sort beats np.median's partition here."""
    v = np.sort(v, axis=1)
    length = v.shape[1]
    return 0.5 * (v[:, (length - 1) // 2] + v[:, length // 2])


def _records(u: np.ndarray) -> np.ndarray:
    """Record samples of each row of ``u`` (n, L): where its running max or min changes.

    Returns (n, K) with the records in order and NaN padding after them; ±inf and
    NaN samples are returned as +inf (a wall).  A prominence walk entering ``u`` at
    column 0 stops, and finds its minimum, at the same values on the records as on
    the whole row.
    """
    n, length = u.shape
    if length == 0:
        return np.full((n, 0), np.nan)
    u = np.where(np.isfinite(u), u, np.inf)
    hi = np.maximum.accumulate(u, axis=1)
    lo = np.minimum.accumulate(u, axis=1)
    change = np.ones((n, length), dtype=bool)
    change[:, 1:] = (hi[:, 1:] != hi[:, :-1]) | (lo[:, 1:] != lo[:, :-1])
    pos = np.cumsum(change, axis=1) - 1
    rec = np.full((n, int(pos[:, -1].max()) + 1), np.nan)
    rr, kk = np.nonzero(change)
    rec[rr, pos[rr, kk]] = u[rr, kk]
    return rec


def _interp_rows(x: np.ndarray, y: np.ndarray, xq: np.ndarray) -> np.ndarray:
    """Linear interpolation of each row of ``y`` (n, L) on the shared grid ``x`` (L,) at ``xq`` (n, q)."""
    j = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.size - 2)
    w = (xq - x[j]) / (x[j + 1] - x[j])
    rows = np.arange(y.shape[0])[:, None]
    return y[rows, j] + w * (y[rows, j + 1] - y[rows, j])


def _integral_rows(x: np.ndarray, y: np.ndarray, cum: np.ndarray, xq: np.ndarray) -> np.ndarray:
    """Exact integral of the piecewise-linear rows of ``y`` from ``x[0]`` to ``xq`` (n, q)."""
    j = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.size - 2)
    rows = np.arange(y.shape[0])[:, None]
    h = x[j + 1] - x[j]
    s = xq - x[j]
    y0 = y[rows, j]
    return cum[rows, j] + y0 * s + 0.5 * (y[rows, j + 1] - y0) * s * s / h


def _area_extreme(
    x: np.ndarray, ys: Sequence[np.ndarray], lo: np.ndarray, hi: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Largest value of each row of every ``sy`` in ``ys`` (each (n, L)) on each interval ``[lo, hi]`` (n, q).

    An interior discrete maximum that is a local maximum of the whole curve is
    refined by the 3-point parabola; the values at the interval's exact edges
    (linear interpolation) compete with it, so the result moves continuously with
    the bounds.  Returns, per ``sy``, (value, location in x's unit), each (n, q);
    NaN where a bound is NaN.  Pass ``-y`` for minima; the interval masks are
    built once for all of ``ys``.
    """
    finite = np.isfinite(lo) & np.isfinite(hi)
    lo0 = np.where(finite, lo, 0.0)
    hi0 = np.where(finite, hi, 0.0)
    inside = (x >= lo0[..., None]) & (x <= hi0[..., None])  # (n, q, L)
    q = lo.shape[1]
    results = []
    for sy in ys:
        n, length = sy.shape
        j = np.argmax(np.where(inside, sy[:, None, :], -np.inf), axis=2)
        jm = np.maximum(j - 1, 0)
        jp = np.minimum(j + 1, length - 1)
        rows = np.arange(n)[:, None]
        yc, ym, yp = sy[rows, j], sy[rows, jm], sy[rows, jp]
        interior = np.take_along_axis(inside, j[..., None], axis=2)[..., 0]
        interior &= (j > 0) & (j < length - 1) & (yc >= ym) & (yc >= yp)
        xv, vv = _vertex(x[jm], x[j], x[jp], ym, yc, yp)
        edge = _interp_rows(x, sy, np.concatenate([lo0, hi0], axis=1))
        cand_v = np.stack([np.where(interior, vv, -np.inf), edge[:, :q], edge[:, q:]])
        cand_x = np.stack([xv, lo0, hi0])
        best = np.argmax(cand_v, axis=0)[None]
        value = np.take_along_axis(cand_v, best, axis=0)[0]
        where = np.take_along_axis(cand_x, best, axis=0)[0]
        value[~finite] = np.nan
        where[~finite] = np.nan
        results.append((value, where))
    return results


# --------------------------------------------------------------------------- extraction
def extract_channel(
    curves: np.ndarray,
    *,
    position: str,
    response: str,
    angle: np.ndarray,
    derived: pd.DataFrame,
    noise_sd: float | np.ndarray | None = None,
    options: FeatureOptions | None = None,
    warn: bool = True,
    windows: str = "estimated",
) -> tuple[list[str], np.ndarray, Counter]:
    """Characteristic values of one channel's curves, all conditions at once.

    Parameters
    ----------
    curves : ndarray, shape (n_conditions, n_samples)
        The channel's response over one revolution per condition, SI units
        (m/s², log strain, m); float32 or float64; not modified.
    position, response : str
        The channel (vocabulary names); they prefix the feature names.
    angle : ndarray, shape (n_samples,)
        Wheel angle τ in rad, increasing, contact centre at 0, entry at τ < 0.
    derived : DataFrame
        Per-condition geometry, n_conditions rows (as in
        :attr:`placement.data.Signals.derived` or :func:`measurable_geometry`):
        ``spin_rad_s`` (NaN where unknown) and ``liner_radius_m`` (NaN: the nominal
        :data:`~placement.names.NOMINAL_LINER_RADIUS_M`, except in oracle mode);
        ``contact_half_length_m`` is read only with ``windows="oracle"``.
    noise_sd : float or ndarray of shape (n_conditions,), optional
        White-noise standard deviation of the curves in their unit, one for all or
        one per condition (an accelerometer's grows with Ω²R); by default estimated
        per curve from the baseline region (see the module docstring).  0 means
        noise-free.
    options : FeatureOptions, optional
        Tuning constants; the defaults reproduce the module constants.
    warn : bool
        Issue one :class:`FeatureWarning` summarising the NaN counts (default).
    windows : {"estimated", "rated", "oracle"}
        Where the window and sub-area edges come from (module docstring):
        estimated from this curve (default), the rated contact length, or the
        true ``contact_half_length_m`` (an oracle: the car does not know it).

    Returns
    -------
    names : list of str
        ``feature_names(position, response)``.
    values : ndarray, shape (n_conditions, n_features), float64
        NaN where a feature cannot be found.
    counts : collections.Counter
        Curves per NaN reason (``"flat"``, ``"fewer_extrema"``, …; see the module
        docstring).

    Raises
    ------
    ConfigError
        Unknown position, response or ``windows``, or a negative / non-finite ``noise_sd``.
    DataError
        Shapes of ``curves``, ``angle`` and ``derived`` disagree, ``angle`` is not
        increasing, or ``derived`` lacks a column.
    """
    opts = options or _DEFAULT_OPTIONS
    names = feature_names(position, response, options=opts)
    _check_windows(windows)
    y, x, a, radius, spin = _validate(curves, angle, derived, position, response, windows)
    if noise_sd is not None:
        sd = np.asarray(noise_sd, dtype=np.float64)
        if sd.shape not in ((), (y.shape[0],)) or not np.all(np.isfinite(sd) & (sd >= 0)):
            raise ConfigError(
                f"{position}.{response}: noise_sd must be a finite number >= 0 or one per condition ({y.shape[0]}), got {noise_sd!r}"
            )
        noise_sd = np.broadcast_to(sd, (y.shape[0],))
    with np.errstate(invalid="ignore", divide="ignore"):  # 0/0 only where the result is blanked to NaN
        if windows == "estimated" and response in LENGTH_CUES:
            values, counts = _extract_estimated(y, x, radius, spin, response, noise_sd, opts)
        else:
            values, counts, _ = _extract(y, x, a, radius, spin, RESPONSE_KIND[response], noise_sd, opts, oracle=windows == "oracle")
    if warn and counts:
        _warn({f"{position}.{response}:{k}": v for k, v in counts.items()}, len(y), stacklevel=3)
    return names, values, counts


def _check_windows(windows: str) -> None:
    if windows not in WINDOW_MODES:
        raise ConfigError(f"windows: unknown {windows!r}; use one of {list(WINDOW_MODES)} ('estimated' is measurable, 'oracle' is not)")


def _validate(
    curves: np.ndarray, angle: np.ndarray, derived: pd.DataFrame, position: str, response: str, windows: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Checked float64 curves and grid, and the geometry per condition the mode may read.

    Returns ``(y, x, a, radius, spin)``; ``a`` (m) is the true half-length in oracle
    mode and the rated one otherwise (the estimated mode starts from it).
    """
    where = f"{position}.{response}"
    y = np.asarray(curves)
    if y.ndim != 2:
        raise DataError(f"{where}: curves must have shape (n_conditions, n_samples), got {y.shape}")
    if not np.issubdtype(y.dtype, np.number):
        raise DataError(f"{where}: curves must be numeric, got dtype {y.dtype}")
    y = y.astype(np.float64, copy=False)
    x = np.asarray(angle, dtype=np.float64)
    if x.shape != (y.shape[1],):
        raise DataError(f"{where}: angle has shape {x.shape}, expected ({y.shape[1]},) to match the curves")
    if x.size < 8 or not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0):
        raise DataError(f"{where}: angle must be at least 8 finite, increasing values in rad")
    oracle = windows == "oracle"
    # The measurable modes never touch the true contact length: not even its column.
    cols = ("contact_half_length_m", "liner_radius_m", "spin_rad_s") if oracle else ("liner_radius_m", "spin_rad_s")
    missing = [c for c in cols if c not in getattr(derived, "columns", ())]
    if missing:
        raise DataError(f"{where}: derived lacks columns {missing}; pass Signals.derived or features.measurable_geometry(...)")
    if len(derived) != y.shape[0]:
        raise DataError(f"{where}: derived has {len(derived)} rows for {y.shape[0]} conditions")
    radius, spin = (derived[c].to_numpy(dtype=np.float64, na_value=np.nan) for c in ("liner_radius_m", "spin_rad_s"))
    if oracle:
        a = derived["contact_half_length_m"].to_numpy(dtype=np.float64, na_value=np.nan)
    else:
        a = np.full(y.shape[0], RATED_CONTACT_HALF_LENGTH_M)
        radius = np.where(np.isfinite(radius) & (radius > 0), radius, NOMINAL_LINER_RADIUS_M)
    return y, x, a, radius, spin


def _warn(counts: Mapping[str, int], n_conditions: int, *, stacklevel: int) -> None:
    total = sum(counts.values())
    detail = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    warnings.warn(
        f"features not found on {total} curve(s) of {n_conditions} condition(s), set to NaN: {detail}",
        FeatureWarning,
        stacklevel=stacklevel,
    )


def _extract(
    y_all: np.ndarray,
    x_all: np.ndarray,
    a: np.ndarray,
    radius: np.ndarray,
    spin: np.ndarray,
    kind: str,
    noise_sd: np.ndarray | None,
    opts: FeatureOptions,
    *,
    oracle: bool,
    want_edges: bool = False,
) -> tuple[np.ndarray, Counter, dict[str, np.ndarray]]:
    """Features of curves ``y_all`` (n, m) read on the windows of half-lengths ``a`` (m).

    Returns the values, the NaN counts and, with ``want_edges``, the contact-edge
    cues of each curve (:func:`_half_length_estimate` reads them): ``peaks_entry, peaks_exit,
    slope_entry, slope_exit`` in rad (NaN where not found), ``slope_step`` the
    smaller of the two steepest steps between neighbouring samples,
    ``edge_thr`` the step a real edge must exceed, in the curve's unit, and
    ``slope_interior`` whether both steepest points lie inside their intervals.
    """
    n, m = y_all.shape
    k = opts.n_extrema
    counts: Counter = Counter()
    base, amplitude = _base_names(k)
    col = {name: i for i, name in enumerate(base)}
    out = np.full((n, len(base)), np.nan)
    if n == 0:
        return _with_normalised(out, col, amplitude, kind, spin, radius, counts), counts, {}

    # ---- curve health: inf poisons everything, NaN only what it touches.
    if np.isfinite(y_all).all():
        has_inf = has_nan = np.zeros(n, dtype=bool)
    else:
        has_inf = np.isinf(y_all).any(axis=1)
        has_nan = np.isnan(y_all).any(axis=1)
        if has_inf.any():
            y_all = np.where(has_inf[:, None], 0.0, y_all)  # a copy; those rows end all-NaN

    # ---- geometry per condition.
    known_a = np.isfinite(a) & (a > 0) & np.isfinite(radius) & (radius > 0)
    half = np.where(known_a, a / np.where(known_a, radius, 1.0), np.nan)  # a/R in rad
    factor = WINDOW_FACTOR[kind] if opts.window_factor is None else opts.window_factor
    tau_w = np.where(known_a, np.minimum(factor * np.nan_to_num(half), np.pi / 2), FALLBACK_WINDOW_RAD)
    mm = 1e3 * np.where(np.isfinite(radius) & (radius > 0), radius, np.nan)  # mm per rad

    # ---- baseline and noise from the baseline region (two contiguous blocks of the grid).
    i1 = int(np.searchsorted(x_all, -BASELINE_FROM_RAD, side="right"))
    i2 = int(np.searchsorted(x_all, BASELINE_FROM_RAD, side="left"))
    blocks = [blk for blk in (y_all[:, :i1], y_all[:, i2:]) if blk.shape[1] > 0]
    h0 = np.full(n, np.nan)
    sigma = np.full(n, np.nan)
    if sum(blk.shape[1] for blk in blocks) >= _MIN_BASELINE_SAMPLES:
        yf = np.concatenate(blocks, axis=1) if len(blocks) > 1 else blocks[0]
        want_sigma = noise_sd is None
        if want_sigma:
            # second differences only between neighbours inside one block
            d2 = np.abs(np.concatenate([blk[:, 2:] - 2.0 * blk[:, 1:-1] + blk[:, :-2] for blk in blocks], axis=1))
        clean = ~has_nan
        if clean.all():
            h0 = _median_rows(yf)
            if want_sigma and d2.shape[1]:
                sigma = _median_rows(d2)
        else:
            h0[clean] = _median_rows(yf[clean])
            if want_sigma and d2.shape[1]:
                sigma[clean] = _median_rows(d2[clean])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows stay NaN
                h0[~clean] = np.nanmedian(yf[~clean], axis=1)
                if want_sigma and d2.shape[1]:
                    sigma[~clean] = np.nanmedian(d2[~clean], axis=1)
        sigma *= _MAD_TO_SD / _D2_SD
    if noise_sd is not None:
        sigma = np.array(noise_sd, dtype=np.float64)
    else:
        no_sigma = ~np.isfinite(sigma) & ~has_inf
        if no_sigma.any():
            # no usable baseline region (a partial-revolution export): the whole curve
            d2 = np.abs(np.diff(y_all[no_sigma], n=2, axis=1))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                sigma[no_sigma] = np.nanmedian(d2, axis=1) * _MAD_TO_SD / _D2_SD
    sigma = np.nan_to_num(sigma, nan=0.0)

    # ---- the window slice: the union of every condition's window, plus two samples
    # each side, so that neighbours and slope midpoints bracket every window edge.
    lo_i = max(int(np.searchsorted(x_all, -tau_w.max(), side="left")) - 2, 0)
    hi_i = min(int(np.searchsorted(x_all, tau_w.max(), side="right")) + 2, m)
    x = x_all[lo_i:hi_i]
    y = y_all[:, lo_i:hi_i]
    length = x.size
    own = np.abs(x)[None, :] <= tau_w[:, None]
    nan_in_window = np.isnan(np.where(own, y, 0.0)).any(axis=1) if has_nan.any() else np.zeros(n, bool)
    bad = has_inf | nan_in_window
    if bad.any() or has_nan.any():
        y = np.where(np.isfinite(y), y, 0.0)  # placeholders; bad rows are blanked below
    own &= ~bad[:, None]

    # ---- window statistics and significance threshold.
    yw_hi = np.where(own, y, -np.inf).max(axis=1)
    yw_lo = np.where(own, y, np.inf).min(axis=1)
    ptp_w = yw_hi - yw_lo
    scale = np.maximum(np.abs(yw_hi), np.abs(yw_lo))
    floor = np.maximum(1e-12 * np.where(np.isfinite(scale), scale, 0.0), RESOLUTION[kind])
    noise_thr = np.maximum(opts.noise_factor * sigma, floor)
    thr = np.maximum(noise_thr, opts.rel_prominence * ptp_w)
    flat = ~bad & (ptp_w <= noise_thr)
    search = own & ~flat[:, None]

    # ---- significant extrema: maxima of y and of −y in one C call.
    # Prominence is measured on the whole revolution (a broad peak near the window
    # edge is still a peak); extrema are kept only inside each condition's own
    # window.  Beyond the slice a prominence walk depends only on the running
    # maximum and minimum from the slice edge outward, so each side is compressed
    # to its record samples (where either changes): the same walk for every peak
    # height, on a few samples instead of hundreds.  Missing samples end a walk
    # like the end of the record.
    left = _records(y_all[:, :lo_i][:, ::-1])[:, ::-1]
    right = _records(y_all[:, hi_i:])
    mid_seg = y_all[:, lo_i:hi_i]
    skip = bad | flat
    k_l, k_r = left.shape[1], right.shape[1]
    stride = k_l + length + k_r + 1
    z = np.full((2 * n, stride), _WALL)
    for half_rows, sign in ((slice(0, n), 1.0), (slice(n, 2 * n), -1.0)):
        zz = z[half_rows]
        zz[:, :k_l] = np.where(np.isfinite(left), sign * left, _WALL)
        zz[:, k_l : k_l + length] = np.where(np.isnan(mid_seg) | skip[:, None], _WALL, sign * mid_seg)
        zz[:, k_l + length : stride - 1] = np.where(np.isfinite(right), sign * right, _WALL)
    thr_flat = np.repeat(np.concatenate([thr, thr]), stride)
    with warnings.catch_warnings():
        # the wall's own plateaus have prominence 0; they are dropped just below
        warnings.filterwarnings("ignore", message="some peaks have a prominence of 0")
        peaks, props = find_peaks(z.ravel(), prominence=thr_flat, wlen=2 * stride + 1)
    prom = props["prominences"]
    prow, pcol = np.divmod(peaks, stride)
    pcol -= k_l
    keep = (pcol >= 0) & (pcol < length)
    keep[keep] &= search[prow[keep] % n, pcol[keep]]
    prow, pcol, prom = prow[keep], pcol[keep], prom[keep]
    r = prow % n
    px, pv = _vertex(x[pcol - 1], x[pcol], x[pcol + 1], y[r, pcol - 1], y[r, pcol], y[r, pcol + 1])
    n_found = np.bincount(r, minlength=n)

    # the k most prominent per condition, then ordered by position
    order = np.lexsort((-prom, r))
    r_s = r[order]
    first = np.searchsorted(r_s, np.arange(n))
    rank = np.arange(r_s.size) - first[r_s]
    top = order[rank < k]
    top = top[np.lexsort((px[top], r[top]))]
    r_t = r[top]
    slot = np.arange(r_t.size) - np.searchsorted(r_t, np.arange(n))[r_t]
    h_slots = np.full((n, k), np.nan)
    t_slots = np.full((n, k), np.nan)
    h_slots[r_t, slot] = pv[top]
    t_slots[r_t, slot] = px[top]
    n_kept = np.minimum(n_found, k)

    rows = np.arange(n)
    out[:, col["h0"]] = np.where(has_inf, np.nan, h0)
    out[:, col["h1"] : col["h1"] + k] = h_slots
    t_mm = t_slots * mm[:, None]
    out[:, col["t1"] : col["t1"] + k] = t_mm
    if k > 1:
        out[:, col["d12"] : col["d12"] + k - 1] = np.diff(t_mm, axis=1)
    out[:, col["n_extrema"]] = np.where(bad, np.nan, n_found)
    two = n_kept >= 2
    t_first = t_mm[:, 0]
    t_last = t_mm[rows, np.maximum(n_kept - 1, 0)]
    out[:, col["S"]] = np.where(two, t_last - t_first, np.nan)
    out[:, col["S1"]] = np.where(two, -t_first, np.nan)
    out[:, col["S2"]] = np.where(two, t_last, np.nan)

    # ---- window and sub-area extremes, means, area under the curve.
    wl, wh = -tau_w, tau_w
    lo = np.column_stack([wl, wl, -half, half])  # window, A, B, C
    hi = np.column_stack([wh, -half, half, wh])
    extremes = _area_extreme(x, (y, -y), lo, hi)
    for stat, sign, (v, loc) in (("max", 1.0, extremes[0]), ("min", -1.0, extremes[1])):
        v = sign * v
        for i, area in enumerate(("", "A_", "B_", "C_")):
            out[:, col[f"{area}{stat}"]] = v[:, i]
            out[:, col[f"{area}{stat}_at"]] = loc[:, i] * mm
    out[:, col["ptp"]] = out[:, col["max"]] - out[:, col["min"]]
    cum = np.zeros_like(y)
    np.cumsum(0.5 * (y[:, 1:] + y[:, :-1]) * np.diff(x), axis=1, out=cum[:, 1:])
    edges = np.column_stack([wl, -half, half, wh])
    integ = _integral_rows(x, y, cum, np.nan_to_num(edges))
    for i, area in enumerate(_AREAS):
        width = edges[:, i + 1] - edges[:, i]
        out[:, col[f"{area}_mean"]] = (integ[:, i + 1] - integ[:, i]) / width  # NaN without a
    out[:, col["auc"]] = (integ[:, 3] - integ[:, 0] - h0 * 2.0 * tau_w) * mm

    # ---- contact-length estimates.
    # outermost strong extremum on each side of the centre: the contact edges
    strongest = np.zeros(n)
    np.maximum.at(strongest, r, prom)
    strong = prom >= STRONG_FRACTION * strongest[r]
    t_entry = np.full(n, np.inf)
    t_exit = np.full(n, -np.inf)
    sel = strong & (px < 0)
    np.minimum.at(t_entry, r[sel], px[sel])
    sel = strong & (px > 0)
    np.maximum.at(t_exit, r[sel], px[sel])
    t_entry[~np.isfinite(t_entry)] = np.nan
    t_exit[~np.isfinite(t_exit)] = np.nan
    out[:, col["contact_len"]] = (t_exit - t_entry) * mm
    no_peaks = ~bad & ~flat & ~(np.isfinite(t_entry) & np.isfinite(t_exit))

    slope = np.abs(np.diff(y, axis=1)) / np.diff(x)
    mid = 0.5 * (x[1:] + x[:-1])
    inner = np.where(known_a, 0.5 * np.nan_to_num(half), 0.0)  # skip the patch's middle half
    steep = _area_extreme(mid, (slope,), np.column_stack([-tau_w, inner]), np.column_stack([-inner, tau_w]))[0][1]
    out[:, col["contact_len_slope"]] = (steep[:, 1] - steep[:, 0]) * mm
    # The oracle length is never itself a feature: only its windows are oracle.
    out[:, col["window_half_len"]] = np.nan if oracle else 1e3 * a
    edges: dict[str, np.ndarray] = {}
    if want_edges:
        # The edge search skips only the patch's middle quarter: read on rated
        # windows, a short patch's edges lie inside the feature's middle half.
        usable = ~bad & ~flat
        step = float(np.median(np.diff(x_all)))
        inner = 0.5 * inner
        steep_val, steep = _area_extreme(mid, (slope,), np.column_stack([-tau_w, inner]), np.column_stack([-inner, tau_w]))[0]
        edges = {
            "peaks_entry": np.where(usable, t_entry, np.nan),
            "peaks_exit": np.where(usable, t_exit, np.nan),
            "slope_entry": np.where(usable, steep[:, 0], np.nan),
            "slope_exit": np.where(usable, steep[:, 1], np.nan),
            "slope_step": np.where(usable, np.minimum(steep_val[:, 0], steep_val[:, 1]) * step, np.nan),
            # a steepest point on its search interval's boundary is the interval's, not an edge
            "slope_interior": usable
            & (np.minimum(-steep[:, 0], steep[:, 1]) > inner + step)
            & (np.maximum(-steep[:, 0], steep[:, 1]) < tau_w - step),
            "edge_thr": np.maximum(SLOPE_NOISE_FACTOR * np.sqrt(2.0) * sigma, floor),
        }

    # ---- blank what the curve's defects make unknowable, and count.
    window_cols = [i for name, i in col.items() if name != "h0"]
    locate_cols = [col[nm] for nm in base if nm.startswith(("h", "t", "d", "S")) and nm != "h0"]
    locate_cols += [col[nm] for nm in base if nm.endswith("_at") or nm.startswith("contact_len")]
    if flat.any():
        out[np.ix_(flat, locate_cols)] = np.nan
    if bad.any():
        out[np.ix_(bad, window_cols)] = np.nan
    if has_inf.any():
        out[has_inf] = np.nan
    if not known_a.all():
        area_cols = [i for name, i in col.items() if name[:2] in ("A_", "B_", "C_")]
        out[np.ix_(~known_a, area_cols)] = np.nan
    no_base = ~has_inf & ~np.isfinite(h0)
    out[no_base, col["auc"]] = np.nan

    counts["non_finite"] = int(has_inf.sum())
    counts["truncated"] = int((nan_in_window & ~has_inf).sum())
    counts["flat"] = int(flat.sum())
    counts["fewer_extrema"] = int((~bad & ~flat & (n_found < k)).sum())
    counts["no_contact_peaks"] = int(no_peaks.sum())
    counts["no_baseline"] = int(no_base.sum())
    ok = ~has_inf
    counts["no_contact_length"] = int((ok & ~(np.isfinite(a) & (a > 0))).sum())
    counts["no_radius"] = int((ok & ~np.isfinite(mm)).sum())
    values = _with_normalised(out, col, amplitude, kind, spin, radius, counts, ok)
    counts = Counter({key: v for key, v in counts.items() if v})
    return values, counts, edges


def _half_length_estimate(edges: Mapping[str, np.ndarray], cues: Sequence[str], radius: np.ndarray) -> np.ndarray:
    """Contact half-length (m) from a curve's own edges, NaN where no cue is plausible.

    The first cue of ``cues`` that is found and plausible wins: both edges found
    (a slope edge must also step by more than ``edge_thr`` and lie inside its
    search interval, which skips the patch's middle quarter), the half-length
    within :data:`PLAUSIBLE_HALF_LENGTH` rated half-lengths and the patch centre
    within :data:`MAX_CENTRE_OFFSET` half-lengths of the contact centre.
    """
    lo, hi = (f * RATED_CONTACT_HALF_LENGTH_M for f in PLAUSIBLE_HALF_LENGTH)
    result = np.full(radius.shape, np.nan)
    for cue in cues:
        entry, exit_ = edges[f"{cue}_entry"], edges[f"{cue}_exit"]
        half = 0.5 * (exit_ - entry) * radius
        centre = 0.5 * (exit_ + entry) * radius
        ok = np.isfinite(half) & (half >= lo) & (half <= hi) & (np.abs(centre) <= MAX_CENTRE_OFFSET * half)
        if cue == "slope":
            ok &= (edges["slope_step"] > edges["edge_thr"]) & edges["slope_interior"]
        take = ok & np.isnan(result)
        result[take] = half[take]
    return result


def _extract_estimated(
    y: np.ndarray,
    x: np.ndarray,
    radius: np.ndarray,
    spin: np.ndarray,
    response: str,
    noise_sd: np.ndarray | None,
    opts: FeatureOptions,
) -> tuple[np.ndarray, Counter]:
    """Two passes: rated windows, the curve's own contact length, its windows.

    Conditions whose curve gives no plausible length keep the first pass (rated
    windows) and are counted under ``rated_window``.  Each condition's result
    depends on its own curve only, so the second pass runs on the others alone.
    """
    kind = RESPONSE_KIND[response]
    rated = np.full(y.shape[0], RATED_CONTACT_HALF_LENGTH_M)
    values, counts, edges = _extract(y, x, rated, radius, spin, kind, noise_sd, opts, oracle=False, want_edges=True)
    if y.shape[0] == 0:
        return values, counts
    a = _half_length_estimate(edges, LENGTH_CUES[response], radius)
    found = np.isfinite(a)
    fell_back = int((~found).sum())
    if found.all() or not found.any():
        # One pass of either kind covers every row; its counts are the rows' own.
        if found.any():
            values, counts, _ = _extract(y, x, a, radius, spin, kind, noise_sd, opts, oracle=False)
    else:
        # Counts are totals over rows: re-read both groups to keep each row's own.
        counts = Counter()
        for rows, half in ((np.flatnonzero(found), a), (np.flatnonzero(~found), rated)):
            sd = None if noise_sd is None else noise_sd[rows]
            part, part_counts, _ = _extract(y[rows], x, half[rows], radius[rows], spin[rows], kind, sd, opts, oracle=False)
            values[rows] = part
            counts += part_counts
    if fell_back:
        counts["rated_window"] = fell_back
    return values, counts


def _with_normalised(
    out: np.ndarray,
    col: Mapping[str, int],
    amplitude: Sequence[str],
    kind: str,
    spin: np.ndarray,
    radius: np.ndarray,
    counts: Counter,
    ok: np.ndarray | None = None,
) -> np.ndarray:
    """Append the ``*_n`` twins (amplitude / Ω²R) for an acceleration channel."""
    if kind != "acceleration":
        return out
    centripetal = spin * spin * radius  # m/s²
    valid = np.isfinite(centripetal) & (centripetal > 0)
    if ok is not None:
        counts["no_spin"] += int((ok & ~valid).sum())
    scale = np.where(valid, 1.0 / np.where(valid, centripetal, 1.0), np.nan)
    normalised = out[:, [col[nm] for nm in amplitude]] * scale[:, None]
    return np.concatenate([out, normalised], axis=1)


# ------------------------------------------------------------------------------ the bank
@dataclass(frozen=True, eq=False)
class FeatureBank:
    """Every channel's characteristic values for every condition of a study.

    Built once per study by :func:`extract`; the inner loop gathers columns.

    Parameters
    ----------
    names : tuple of str
        ``"{position}.{response}.{feature}"``, one per column.
    values : ndarray, shape (n_conditions, n_features), float64
        NaN where a feature could not be found.
    channels : list of (position, response)
        The channels, in column order.
    warning_counts : dict of str to int
        Curves per ``"{position}.{response}:{reason}"`` that produced NaN.
    """

    names: tuple[str, ...]
    values: np.ndarray
    channels: list[tuple[str, str]]
    warning_counts: dict[str, int] = field(default_factory=dict)
    _index: dict[str, int] = field(init=False, repr=False)
    _by_channel: dict[tuple[str, str], np.ndarray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        names = tuple(self.names)
        values = np.asarray(self.values, dtype=np.float64)
        if values.ndim != 2 or values.shape[1] != len(names):
            raise DataError(f"FeatureBank: values of shape {values.shape} for {len(names)} names")
        index = {nm: i for i, nm in enumerate(names)}
        if len(index) != len(names):
            dup = next(nm for nm in names if names.count(nm) > 1)
            raise DataError(f"FeatureBank: duplicate feature name {dup!r}")
        channels = [(str(p), str(r)) for p, r in self.channels]
        by_channel: dict[tuple[str, str], list[int]] = {ch: [] for ch in channels}
        for i, nm in enumerate(names):
            p, r, _ = nm.split(".", 2)
            if (p, r) not in by_channel:
                raise DataError(f"FeatureBank: feature {nm!r} belongs to no listed channel")
            by_channel[(p, r)].append(i)
        values = values.copy()
        values.setflags(write=False)  # shared by every trial of a study: read-only
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "channels", channels)
        object.__setattr__(self, "warning_counts", dict(self.warning_counts))
        object.__setattr__(self, "_index", index)
        object.__setattr__(self, "_by_channel", {ch: np.asarray(ix, dtype=np.intp) for ch, ix in by_channel.items()})

    def __len__(self) -> int:
        """Number of conditions (rows), as for :class:`placement.data.Signals`."""
        return self.values.shape[0]

    @property
    def n_features(self) -> int:
        return self.values.shape[1]

    def columns_of(self, position: str, response: str) -> np.ndarray:
        """Column indices (int, ascending) of one channel's features."""
        try:
            return self._by_channel[(position, response)].copy()
        except KeyError:
            raise ConfigError(
                f"FeatureBank has no channel {position}.{response}; extract it first (channels: {len(self.channels)})"
            ) from None

    def indices(self, names: Iterable[str]) -> np.ndarray:
        """Column indices of the named features."""
        out = []
        for nm in names:
            try:
                out.append(self._index[nm])
            except KeyError:
                raise ConfigError(f"FeatureBank has no feature {nm!r}; names are '{{position}}.{{response}}.{{feature}}'") from None
        return np.asarray(out, dtype=np.intp)

    def select(self, names: Iterable[str]) -> np.ndarray:
        """Values of the named features, shape (n_conditions, len(names)), a copy."""
        return self.values[:, self.indices(names)]

    def frame(self) -> pd.DataFrame:
        """The bank as a DataFrame: one row per condition, one column per feature."""
        return pd.DataFrame(self.values, columns=list(self.names))

    @property
    def nan_counts(self) -> dict[str, int]:
        """Number of NaN conditions per feature name (every feature listed)."""
        return dict(zip(self.names, np.isnan(self.values).sum(axis=0).tolist()))

    def subset(self, rows: Iterable[int] | np.ndarray) -> "FeatureBank":
        """The bank restricted to some condition rows (indices or boolean mask)."""
        idx = np.asarray(rows)
        return FeatureBank(self.names, self.values[idx], self.channels, self.warning_counts)


def extract(
    signals: "Signals",  # noqa: F821  (placement.data.Signals; not imported to keep this module light)
    *,
    channels: list[tuple[str, str]] | None = None,
    noise_sd: Mapping[str, float] | None = None,
    options: FeatureOptions | None = None,
    windows: str = "estimated",
) -> FeatureBank:
    """Characteristic values of every channel of a study, once.

    Parameters
    ----------
    signals : placement.data.Signals
        The study's curves (n_conditions × positions × responses × samples).
    channels : list of (position, response), optional
        Channels to extract, in this order; all of ``signals.channels`` by default.
    noise_sd : mapping, optional
        Noise standard deviation per ``"{position}.{response}"`` or per response
        (``{"A1": 2.0}``), the channel key taking precedence; unlisted channels
        estimate their own (see the module docstring).
    options : FeatureOptions, optional
    windows : {"estimated", "rated", "oracle"}
        Window source (module docstring); use the inner loop's
        (``EvaluatorSettings.windows``) so that indices and features agree.
        Spin and liner radius come from :func:`measurable_geometry` in every mode.

    Returns
    -------
    FeatureBank
        One :class:`FeatureWarning` summarises the NaN counts of all channels.

    Raises
    ------
    ConfigError
        A channel is not in ``signals``, a ``noise_sd`` key names nothing, or an
        unknown ``windows``.
    """
    _check_windows(windows)
    available = set(signals.channels)
    wanted = list(signals.channels) if channels is None else [(str(p), str(r)) for p, r in channels]
    for p, r in wanted:
        _check_channel(p, r)
        if (p, r) not in available:
            raise ConfigError(f"channel {p}.{r} is not in the signals; available positions {list(signals.positions)}, responses {list(signals.responses)}")
    if len(set(wanted)) != len(wanted):
        raise ConfigError("extract: channels lists a channel twice")
    noise = dict(noise_sd or {})
    known_keys = {f"{p}.{r}" for p, r in wanted} | {r for _, r in wanted}
    stray = sorted(set(noise) - known_keys)
    if stray:
        raise ConfigError(f"noise_sd keys {stray} match no extracted channel; use '{{position}}.{{response}}' or a response name")
    geometry = measurable_geometry(signals.derived, signals.conditions)
    if windows == "oracle":
        geometry = signals.derived.assign(**{c: geometry[c].to_numpy() for c in geometry.columns})
    names: list[str] = []
    blocks: list[np.ndarray] = []
    counts: dict[str, int] = {}
    for p, r in wanted:
        sd = noise.get(f"{p}.{r}", noise.get(r))
        nm, vals, cnt = extract_channel(
            signals.sel(p, r), position=p, response=r, angle=signals.angle, derived=geometry,
            noise_sd=sd, options=options, warn=False, windows=windows,
        )
        names += nm
        blocks.append(vals)
        counts.update({f"{p}.{r}:{k}": v for k, v in cnt.items()})
    values = np.concatenate(blocks, axis=1) if blocks else np.empty((len(signals), 0))
    if counts:
        _warn(counts, len(signals), stacklevel=2)
    return FeatureBank(tuple(names), values, wanted, counts)
