"""Sensitivity maps of the tire: S_i of every (position, sub-area, response) to the operating conditions.

The paper's Section 4 divides the ground deformation area of the inner liner into
7 transverse positions × 3 circumferential sub-areas and asks, for each of the 9
responses, how much of the response's variance each input (slip ratio, slip angle)
explains: 189 outputs.  This module defines the sub-areas on the angle grid, reduces
each channel to one scalar per sub-area and run, and hands the 189 columns to MDRM.

Sub-area windows (angle ``τ`` in rad, contact centre 0, entry ``τ < 0``)
-------------------------------------------------------------------------
* contact angle ``θ_c = a / R`` with ``a`` the contact half-length and ``R`` the liner
  radius (``Signals.derived``): the paper's ``D2D3``;
* deformation angles ``θ_d⁻`` (entry) and ``θ_d⁺`` (exit), the paper's ``D1`` and ``D4``:
  by default where the belt's bending deformation has died out, measured on the crown
  radial acceleration ``A1`` (for an inextensible belt, ``A1 − Ω²R`` is the curvature
  change the road imposes): the outermost angle on each side at which
  ``|A1(τ) − A1_far|`` still exceeds ``decay`` (5 %) of its peak, ``A1_far`` being the
  median over the upper half of the wheel (``|τ| ≥ π/2``).  Displacements are not
  used because they carry the rigid belt translation under Fx and Fy, which spreads
  over the whole revolution.  Without a crown ``A1`` channel, ``θ_d = 2 θ_c``.  A float
  ``theta_d`` (rad) fixes it instead.  ``θ_d`` is kept at least two grid steps beyond
  ``θ_c`` so the A and C windows are never empty; with the embedded tire at the rated
  point (5 % slip, 4°) this gives ``θ_c ≈ 14°`` and ``θ_d ≈ 50°`` on both sides;
* ``A``: ``−θ_d⁻ ≤ τ < −θ_c``,  ``B``: ``|τ| ≤ θ_c``,  ``C``: ``θ_c < τ ≤ θ_d⁺``.

The same angular windows are used for all 7 positions (the paper's unfolded plane,
Figure 5).  By default (``windows="centre"``) every run is read on the windows of
the design's centre run, like FE nodes fixed on the liner, so that an index measures
how the response changes and not how the window moves; ``windows="per_run"`` uses
each run's own contact and deformation angles instead.

Scalar per sub-area: ``"mean"`` (default) over the window, ``"rms"``, or ``"peak"``,
the signed value of largest magnitude.

True geometry, on purpose: this map is a report of the model's (or the FE solver's)
own design runs, reproducing the paper's Figures 7–8 on the FE geometry, so its
sub-areas are cut at the true contact length (``contact_half_length_m``, an oracle a
car does not have).  It never feeds the estimator: the per-feature indices the inner
loop selects by (``evaluate.feature_indices``) use the measurable feature windows of
:mod:`placement.features` instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from ..data import Signals
from ..errors import ConfigError, DataError
from ..names import CONDITION_COLUMNS, POSITIONS, RATED_CONDITIONS, RESPONSES, SUB_AREAS
from .distributions import Uniform
from .mdrm import Design, MDRMResult, analyze, design

__all__ = [
    "CLASS_THRESHOLDS",
    "STATISTICS",
    "EXTRA_INPUTS",
    "tire_inputs",
    "area_angles",
    "area_windows",
    "area_statistics",
    "classify",
    "sensitivity_map",
    "simulate_design",
    "SensitivityMap",
]

#: The paper's classes: high ``S ≥ 0.8``, moderate ``0.6 < S < 0.8``, low ``S ≤ 0.6``.
CLASS_THRESHOLDS: tuple[float, float] = (0.6, 0.8)

#: Scalar reductions of a channel over a sub-area window.
STATISTICS: tuple[str, ...] = ("mean", "peak", "rms")

#: Ranges of the optional inputs (uniform), our choice around the rated point:
#: load ±20 %, pressure 0.20–0.28 MPa, speed 40–100 km/h, friction 0.6–1.0.
EXTRA_INPUTS: dict[str, tuple[float, float]] = {
    "load_N": (0.8 * RATED_CONDITIONS["load_N"], 1.2 * RATED_CONDITIONS["load_N"]),
    "pressure_MPa": (0.20, 0.28),
    "speed_kmh": (40.0, 100.0),
    "friction": (0.6, 1.0),
}


def tire_inputs(*extra: str) -> dict[str, Uniform]:
    """The paper's inputs, slip ratio U(0, 0.10) and slip angle U(0°, 8°), plus optional ones.

    Parameters
    ----------
    *extra : str
        Any of ``load_N, pressure_MPa, speed_kmh, friction`` (ranges in :data:`EXTRA_INPUTS`).

    Returns
    -------
    dict of str to Uniform
    """
    unknown = [e for e in extra if e not in EXTRA_INPUTS]
    if unknown:
        raise ConfigError(f"tire_inputs: unknown extra inputs {unknown}; choose from {list(EXTRA_INPUTS)}")
    out: dict[str, Uniform] = {"slip_ratio": Uniform(0.0, 0.10), "slip_angle_deg": Uniform(0.0, 8.0)}
    for e in extra:
        out[e] = Uniform(*EXTRA_INPUTS[e])
    return out


def area_angles(signals: Signals, *, theta_d: float | None = None, decay: float = 0.05) -> pd.DataFrame:
    """Contact and deformation angles of every condition.

    Parameters
    ----------
    signals : Signals
        Needs ``derived.contact_half_length_m`` and ``derived.liner_radius_m``.
    theta_d : float, optional, keyword-only
        Fixed deformation angle in rad (both sides); default from the crown ``A1``
        decay rule (module docstring).
    decay : float, keyword-only
        Fraction of the peak deformation that marks its end (0 < decay < 1).

    Returns
    -------
    DataFrame, shape (n_conditions, 3)
        ``theta_c, theta_d_entry, theta_d_exit`` in rad (all positive).

    Raises
    ------
    DataError
        Contact half-length or liner radius missing (NaN) or not positive.
    """
    if not 0 < decay < 1:
        raise ConfigError(f"decay={decay!r}: need 0 < decay < 1 (fraction of the peak deformation)")
    a = signals.derived["contact_half_length_m"].to_numpy()
    R = signals.derived["liner_radius_m"].to_numpy()
    bad = ~(np.isfinite(a) & np.isfinite(R) & (a > 0) & (R > 0))
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise DataError(
            f"Signals.derived row {row}: contact_half_length_m={a[row]!r}, liner_radius_m={R[row]!r}; "
            "the sub-areas need both (> 0): add them to conditions.csv"
        )
    tau = signals.angle
    step = float(np.median(np.diff(tau))) if tau.size > 1 else 0.0
    theta_c = a / R
    n = len(signals)
    if theta_d is not None:
        if not (np.isfinite(theta_d) and theta_d > 0):
            raise ConfigError(f"theta_d={theta_d!r}: need a positive angle in rad")
        entry = np.full(n, float(theta_d))
        exit_ = entry.copy()
    elif "crown" in signals.positions and "A1" in signals.responses:
        u = np.asarray(signals.sel("crown", "A1"), dtype=float)  # (n, n_samples)
        far = np.abs(tau) >= 0.5 * np.pi
        base = np.median(u[:, far], axis=1) if far.any() else u[:, [0, -1]].mean(axis=1)
        dev = np.abs(u - base[:, None])
        big = dev > decay * dev.max(axis=1, keepdims=True)
        neg, pos = tau < 0, tau > 0
        # Outermost sample on each side still above the threshold: the envelope, not the
        # first zero crossing of a damped bending wave.
        entry = np.max(np.where(big & neg, -tau, 0.0), axis=1)
        exit_ = np.max(np.where(big & pos, tau, 0.0), axis=1)
    else:
        entry = 2.0 * theta_c
        exit_ = entry.copy()
    floor = theta_c + 2.0 * step
    return pd.DataFrame(
        {
            "theta_c": theta_c,
            "theta_d_entry": np.maximum(entry, floor),
            "theta_d_exit": np.maximum(exit_, floor),
        }
    )


def area_windows(
    signals: Signals,
    *,
    theta_d: float | None = None,
    decay: float = 0.05,
    reference: int | None = None,
    angles: Any = None,
) -> np.ndarray:
    """Boolean masks of the sub-areas A, B, C on the angle grid.

    Parameters
    ----------
    signals : Signals
    theta_d, decay
        As in :func:`area_angles`.
    reference : int, optional, keyword-only
        Use the windows of this condition row for every condition (fixed windows);
        default: each condition its own.
    angles : mapping or Series, optional, keyword-only
        ``theta_c, theta_d_entry, theta_d_exit`` (rad) to use for every condition, e.g.
        ``SensitivityMap.angles.iloc[0]``, so that other runs (a Monte Carlo sample)
        are read on exactly the windows of a map.  Overrides the other options.

    Returns
    -------
    ndarray of bool, shape (n_conditions, 3, n_samples)
        Axis 1 in ``names.SUB_AREAS`` order (A entry, B contact, C exit).
    """
    if angles is not None:
        try:
            row = np.array([float(angles[k]) for k in ("theta_c", "theta_d_entry", "theta_d_exit")])
        except (KeyError, TypeError, ValueError):
            raise ConfigError("angles: give theta_c, theta_d_entry, theta_d_exit in rad (e.g. SensitivityMap.angles.iloc[0])") from None
        if not (np.all(np.isfinite(row)) and row[0] > 0 and np.all(row[1:] > row[0])):
            raise ConfigError(f"angles={row.tolist()}: need 0 < theta_c < theta_d_entry, theta_d_exit")
        ang = pd.DataFrame(np.repeat(row[None], len(signals), axis=0), columns=["theta_c", "theta_d_entry", "theta_d_exit"])
        reference = None
    else:
        ang = area_angles(signals, theta_d=theta_d, decay=decay)
    if reference is not None:
        if not 0 <= reference < len(signals):
            raise ConfigError(f"reference={reference!r}: need a condition row in 0…{len(signals) - 1}")
        ang = pd.DataFrame(np.repeat(ang.iloc[[reference]].to_numpy(), len(signals), axis=0), columns=ang.columns)
    tc = ang["theta_c"].to_numpy()[:, None]
    td_in = ang["theta_d_entry"].to_numpy()[:, None]
    td_out = ang["theta_d_exit"].to_numpy()[:, None]
    tau = signals.angle[None, :]
    A = (tau >= -td_in) & (tau < -tc)
    B = np.abs(tau) <= tc
    C = (tau > tc) & (tau <= td_out)
    return np.stack([A, B, C], axis=1)


def _reduce(values: np.ndarray, masks: np.ndarray, statistic: str) -> np.ndarray:
    """values (n, P, R, K), masks (n, 3, K) -> (n, P, 3, R)."""
    m = masks.astype(values.dtype if values.dtype.kind == "f" else float)
    count = m.sum(axis=2)  # (n, 3)
    if statistic == "mean":
        out = np.einsum("nprk,nak->npar", values, m, optimize=True) / count[:, None, :, None]
    elif statistic == "rms":
        out = np.sqrt(np.einsum("nprk,nak->npar", values * values, m, optimize=True) / count[:, None, :, None])
    else:  # peak: signed value of largest magnitude inside the window
        mag = np.abs(values)[:, :, :, None, :]  # (n, P, R, 1, K)
        masked = np.where(masks[:, None, None, :, :], mag, -np.inf)  # (n, P, R, 3, K)
        idx = np.argmax(masked, axis=4)  # (n, P, R, 3)
        out = np.take_along_axis(values[:, :, :, None, :], idx[..., None], axis=4)[..., 0]
        out = np.moveaxis(out, 3, 2)  # (n, P, 3, R)
    return out


def area_statistics(
    signals: Signals,
    statistic: str = "mean",
    *,
    masks: np.ndarray | None = None,
    theta_d: float | None = None,
    decay: float = 0.05,
    reference: int | None = None,
    chunk: int = 64,
) -> pd.DataFrame:
    """One scalar per run and (position, sub-area, response).

    Parameters
    ----------
    signals : Signals
    statistic : {"mean", "peak", "rms"}
        Reduction over each window ("peak": signed value of largest magnitude).
    masks : ndarray of bool, shape (n_conditions, 3, n_samples), optional, keyword-only
        Precomputed :func:`area_windows`; otherwise computed with ``theta_d``, ``decay``, ``reference``.
    chunk : int, keyword-only
        Conditions reduced at a time, to bound memory for large Monte-Carlo samples.

    Returns
    -------
    DataFrame, shape (n_conditions, n_positions · 3 · n_responses)
        Columns a MultiIndex ``(position, sub_area, response)``, position-major in
        vocabulary order: 189 columns for a full Signals.  Units those of the response.
    """
    if statistic not in STATISTICS:
        raise ConfigError(f"statistic={statistic!r}: choose one of {list(STATISTICS)}")
    n, K = len(signals), signals.n_samples
    if masks is None:
        masks = area_windows(signals, theta_d=theta_d, decay=decay, reference=reference)
    masks = np.asarray(masks, dtype=bool)
    if masks.shape != (n, len(SUB_AREAS), K):
        raise DataError(f"area_statistics: masks of shape {masks.shape}, expected {(n, len(SUB_AREAS), K)}")
    empty = ~masks.any(axis=2)
    if empty.any():
        row, area = np.argwhere(empty)[0]
        raise DataError(f"area_statistics: sub-area {SUB_AREAS[area]} of condition {row} has no samples; use more samples per revolution")
    P, R = len(signals.positions), len(signals.responses)
    out = np.empty((n, P, len(SUB_AREAS), R))
    for lo in range(0, n, max(1, int(chunk))):
        hi = min(n, lo + max(1, int(chunk)))
        out[lo:hi] = _reduce(np.asarray(signals.values[lo:hi], dtype=float), masks[lo:hi], statistic)
    columns = pd.MultiIndex.from_product([signals.positions, SUB_AREAS, signals.responses], names=["position", "sub_area", "response"])
    return pd.DataFrame(out.reshape(n, -1), columns=columns)


def classify(S: Any) -> np.ndarray:
    """The paper's sensitivity class of each index: "high", "moderate", "low", or "undefined" (NaN).

    Parameters
    ----------
    S : array_like
        Indices.

    Returns
    -------
    ndarray of str, same shape as ``S``
    """
    s = np.asarray(S, dtype=float)
    lo, hi = CLASS_THRESHOLDS
    out = np.where(s >= hi, "high", np.where(s > lo, "moderate", "low")).astype(object)
    out[np.isnan(s)] = "undefined"
    return out


@dataclass(frozen=True, eq=False)
class SensitivityMap:
    """MDRM indices of every (position, sub-area, response) of the tire.

    Attributes
    ----------
    result : MDRMResult
        Indices over the 189 outputs (output names ``"position/sub_area/response"``).
    columns : MultiIndex
        ``(position, sub_area, response)`` of each output, in result order.
    statistic : str
        Window reduction used.
    Y : DataFrame, shape (n_runs, n_outputs)
        The scalar responses of every design run (:func:`area_statistics`).
    angles : DataFrame, shape (n_runs, 3)
        ``theta_c, theta_d_entry, theta_d_exit`` of the windows used, in rad.
    """

    result: MDRMResult
    columns: pd.MultiIndex
    statistic: str
    Y: pd.DataFrame
    angles: pd.DataFrame

    @property
    def inputs(self) -> tuple[str, ...]:
        """Input names."""
        return self.result.inputs

    def to_frame(self) -> pd.DataFrame:
        """The sensitivity.csv table: one row per (position, sub-area, response, input).

        Columns ``position, sub_area, response, input, S, S_total, S_additive, class,
        h0, rho, theta, cv, sign_changes, interaction, status, method``.
        """
        frame = self.result.to_frame()
        n_in = len(self.result.inputs)
        keys = np.asarray(list(self.columns), dtype=object)
        frame.insert(0, "response", np.repeat([k[2] for k in keys], n_in))
        frame.insert(0, "sub_area", np.repeat([k[1] for k in keys], n_in))
        frame.insert(0, "position", np.repeat([k[0] for k in keys], n_in))
        frame = frame.drop(columns="output")
        frame.insert(frame.columns.get_loc("S_additive") + 1, "class", classify(frame["S"].to_numpy()))
        return frame

    def table(self, value: str = "S", *, input: str | None = None) -> pd.DataFrame:
        """Wide view for one input: rows (position, sub_area), columns responses.

        Parameters
        ----------
        value : str
            A numeric column of :meth:`to_frame` ("S", "S_total", "S_additive", …).
        input : str, optional
            Input name (default the first).
        """
        name = self.inputs[0] if input is None else input
        if name not in self.inputs:
            raise ConfigError(f"input={name!r}: not among {list(self.inputs)}")
        frame = self.to_frame()
        if value not in frame.columns:
            raise ConfigError(f"value={value!r}: not a column of the map; choose from {list(frame.columns[4:])}")
        part = frame[frame["input"] == name]
        wide = part.pivot(index=["position", "sub_area"], columns="response", values=value)
        order = pd.MultiIndex.from_product(
            [[p for p in POSITIONS if p in set(part["position"])], list(SUB_AREAS)], names=["position", "sub_area"]
        )
        return wide.reindex(order)[[r for r in RESPONSES if r in wide.columns]]


def simulate_design(
    design_: Design, model: Any = None, *, n_samples: int = 512, signals: Signals | None = None
) -> Signals:
    """The signals at a design's runs: simulated by ``model``, or ``signals`` checked.

    A study needs the design runs twice (the per-feature indices that select features
    and the 21-area map for the report); simulating them once and passing ``signals``
    to :func:`sensitivity_map` and ``evaluate.feature_indices`` avoids the second run.

    Parameters
    ----------
    design_ : Design
        From :func:`placement.sensitivity.design`.
    model : TireModel-like or callable, optional
        ``model.simulate(conditions, n_samples=n_samples) -> Signals`` or
        ``model(conditions) -> Signals``; ``conditions`` has the columns
        ``names.CONDITION_COLUMNS``, one row per run.  Unused when ``signals`` is given.
    n_samples : int, keyword-only
        Samples per revolution asked of ``model.simulate``.
    signals : Signals, optional, keyword-only
        Signals already simulated or measured at the runs, in the design's order.

    Raises
    ------
    ConfigError
        Neither a usable model nor signals.
    DataError
        Signals whose rows are not the design runs.
    """
    conditions = design_.conditions.loc[:, list(CONDITION_COLUMNS)]
    given_signals = signals is not None
    if signals is None:
        if model is not None and hasattr(model, "simulate"):
            signals = model.simulate(conditions, n_samples=n_samples)
        elif callable(model):
            signals = model(conditions)
        else:
            raise ConfigError(f"model={model!r}: need an object with .simulate(conditions, n_samples=...), a callable returning Signals, or signals=")
        if not isinstance(signals, Signals):
            raise DataError(f"model returned {type(signals).__name__}, expected placement.data.Signals")
    if len(signals) != len(conditions):
        raise DataError(
            f"{len(signals)} signal rows for {len(conditions)} design runs; simulate sensitivity.design(inputs, n_nodes=...) in its order"
        )
    if given_signals:
        # A model answers the conditions it was asked; given signals must be shown to.
        names = list(design_.names)
        given = signals.conditions.loc[:, names].to_numpy(dtype=float)
        if not np.allclose(given, conditions.loc[:, names].to_numpy(dtype=float), rtol=1e-9, atol=1e-12):
            raise DataError("the signals' conditions are not the design runs, in the design's order")
    return signals


#: Smallest tolerance per condition column when matching a user's runs to design
#: nodes, in the column's unit (a CSV written with 5-6 significant digits passes).
NODE_TOLERANCE_FLOOR: dict[str, float] = {
    "slip_ratio": 1e-5,
    "slip_angle_deg": 1e-3,
    "load_N": 0.5,
    "pressure_MPa": 1e-4,
    "speed_kmh": 1e-2,
    "friction": 1e-4,
}
#: Relative tolerance of a node, as a fraction of its input's spread over the design.
NODE_TOLERANCE_REL = 1e-3


def match_design_runs(signals: Signals, design_: Design, *, source: str = "the runs") -> Signals:
    """The user's own runs of a design, found node by node and put in the design's order.

    FE or rig runs of the Gauss nodes come in any order, may hold extra runs, and
    carry the nodes rounded to the digits the export wrote.  Each design run is
    matched to the one row whose every condition column lies within
    ``max(NODE_TOLERANCE_REL · spread, NODE_TOLERANCE_FLOOR)`` of the node (the
    spread is the column's range over the design; a fixed column has none, so the
    floor applies).

    Parameters
    ----------
    signals : Signals
        The user's runs (``load_dataset`` of their import).
    design_ : Design
        ``placement.sensitivity.design(inputs, n_nodes=...)`` of the study.
    source : str, keyword-only
        Named in messages (the file).

    Returns
    -------
    Signals
        ``signals.subset`` in the design's run order, so that row ``r`` is run ``r``.

    Raises
    ------
    DataError
        One line naming the first run that is missing (with the nearest row and
        the column that is off, and the tolerance) or matched twice.
    """
    want = design_.conditions.loc[:, list(CONDITION_COLUMNS)].to_numpy(dtype=float)
    have = signals.conditions.loc[:, list(CONDITION_COLUMNS)].to_numpy(dtype=float)
    spread = np.ptp(want, axis=0)
    tol = np.maximum(NODE_TOLERANCE_REL * spread, np.array([NODE_TOLERANCE_FLOOR[c] for c in CONDITION_COLUMNS]))
    off = np.abs(have[None, :, :] - want[:, None, :]) / tol  # (runs, rows, columns), in tolerances
    worst = off.max(axis=2)
    order = np.empty(len(want), dtype=np.int64)
    for r in range(len(want)):
        hits = np.flatnonzero(worst[r] <= 1.0)
        node = ", ".join(f"{c}={want[r, j]:.6g}" for j, c in enumerate(CONDITION_COLUMNS))
        if hits.size == 0:
            near = int(np.argmin(worst[r]))
            j = int(np.argmax(off[r, near]))
            col = CONDITION_COLUMNS[j]
            raise DataError(
                f"{source}: MDRM run {r} ({node}) is missing: the nearest row {near} has {col}={have[near, j]:.6g}, "
                f"off by {abs(have[near, j] - want[r, j]):.3g} (tolerance {tol[j]:.3g}); run that node (mdrm_runs.csv from `placement design`)"
            )
        if hits.size > 1:
            raise DataError(f"{source}: MDRM run {r} ({node}) is matched by rows {hits[:3].tolist()}; keep one run per node")
        order[r] = hits[0]
    return signals.subset(order)


def sensitivity_map(
    model: Any | Callable[[pd.DataFrame], Signals],
    inputs: Mapping[str, Any] | None = None,
    *,
    statistic: str = "mean",
    n_nodes: int | Mapping[str, int] = 5,
    n_samples: int = 512,
    windows: str = "centre",
    theta_d: float | None = None,
    decay: float = 0.05,
    fallback: str | None = None,
    h0_rtol: float = 1e-6,
    cv_max: float = 1.0,
    signals: Signals | None = None,
) -> SensitivityMap:
    """MDRM map of the tire: S_i for every position × sub-area × response and input.

    Parameters
    ----------
    model : TireModel-like or callable
        ``model.simulate(conditions, n_samples=n_samples) -> Signals`` or
        ``model(conditions) -> Signals``; ``conditions`` has the columns
        ``names.CONDITION_COLUMNS``, one row per design run.
    inputs : mapping of str to distribution, optional
        Default :func:`tire_inputs` (slip ratio U(0, 0.10), slip angle U(0°, 8°), the
        rest at the rated point).  Keys must be operating-condition columns.
    statistic : {"mean", "peak", "rms"}, keyword-only
        Scalar per sub-area window.
    n_nodes : int or mapping, keyword-only
        Gauss points per input (the paper: 5, i.e. 9 runs for two inputs).
    n_samples : int, keyword-only
        Samples per revolution asked of ``model.simulate``.
    windows : {"centre", "per_run"}, keyword-only
        Fixed windows of the centre run (default) or each run's own.
    theta_d, decay
        Deformation angle rule (:func:`area_angles`).
    fallback, h0_rtol, cv_max
        As in :func:`placement.sensitivity.analyze`.
    signals : Signals, optional, keyword-only
        The design runs already simulated (:func:`simulate_design`); ``model`` is
        then not called.

    Returns
    -------
    SensitivityMap
        ``to_frame()`` has 189 rows per input for a full model.
    """
    inputs = tire_inputs() if inputs is None else dict(inputs)
    unknown = [k for k in inputs if k not in CONDITION_COLUMNS]
    if unknown:
        raise ConfigError(f"sensitivity_map inputs {unknown}: tire inputs must be operating conditions {list(CONDITION_COLUMNS)}")
    if windows not in ("centre", "per_run"):
        raise ConfigError(f"windows={windows!r}: choose 'centre' (fixed windows of the centre run) or 'per_run'")
    if statistic not in STATISTICS:
        raise ConfigError(f"statistic={statistic!r}: choose one of {list(STATISTICS)}")
    d = design(inputs, n_nodes=n_nodes)
    signals = simulate_design(d, model, n_samples=n_samples, signals=signals)
    reference = 0 if windows == "centre" else None
    angles = area_angles(signals, theta_d=theta_d, decay=decay)
    if reference is not None:
        angles = pd.DataFrame(np.repeat(angles.iloc[[0]].to_numpy(), len(signals), axis=0), columns=angles.columns)
    masks = area_windows(signals, theta_d=theta_d, decay=decay, reference=reference)
    Y = area_statistics(signals, statistic, masks=masks)
    names = ["/".join(k) for k in Y.columns]
    result = analyze(d, Y.to_numpy(), outputs=names, fallback=fallback, h0_rtol=h0_rtol, cv_max=cv_max)
    return SensitivityMap(result=result, columns=Y.columns, statistic=statistic, Y=Y, angles=angles)
