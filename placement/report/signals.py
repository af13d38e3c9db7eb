"""The paper's Figures 9–12 redrawn from the embedded tire model (or from any Signals).

Four figures, each a family of curves over one revolution zoomed on the
ground-deformation area, coloured by the swept condition:

========  =============  ========  ===================  ==========================
figure    position       response  sweep                paper
========  =============  ========  ===================  ==========================
fig09     crown          U2        slip ratio 0–10 %    Fig. 9a (α = 0)
fig10     sidewall_r     A1        slip ratio 0–10 %    Fig. 10a (α = 0)
fig11     sidewall_r     A3        slip angle 0–8°      Fig. 11a (κ = 0)
fig12     sidewall_l     U3        slip angle 0–8°      Fig. 12a (κ = 0)
========  =============  ========  ===================  ==========================

Load, pressure, speed and friction stay at the rated values when the model
simulates the sweeps.  Given Signals (a dataset, combined-slip data), each figure
draws the conditions nearest to a pure sweep (:func:`select_sweep`) and its
title says which conditions those are.  The palest curve stays visible (the
colour map starts past its near-white end), and the dashed lines are the
contact-patch edges, named in the legend.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from ..data import Signals
from ..errors import ConfigError, DataError
from ..names import RATED_CONDITIONS

__all__ = ["plot_signals", "signal_figure", "select_sweep", "FIGURES", "CMAP_RANGE", "EDGE_LABEL"]


@dataclass(frozen=True)
class _Figure:
    stem: str
    position: str
    response: str
    sweep: str  # the condition column swept
    fixed: str  # the slip column held at 0
    title: str


#: The four figures, in the paper's order.
FIGURES: tuple[_Figure, ...] = (
    _Figure("fig09_crown_U2_slip_ratio", "crown", "U2", "slip_ratio", "slip_angle_deg", "Crown circumferential displacement U2 (cf. paper Fig. 9a)"),
    _Figure("fig10_sidewall_r_A1_slip_ratio", "sidewall_r", "A1", "slip_ratio", "slip_angle_deg", "Right-sidewall radial acceleration A1 (cf. Fig. 10a)"),
    _Figure("fig11_sidewall_r_A3_slip_angle", "sidewall_r", "A3", "slip_angle_deg", "slip_ratio", "Right-sidewall lateral acceleration A3 (cf. Fig. 11a)"),
    _Figure("fig12_sidewall_l_U3_slip_angle", "sidewall_l", "U3", "slip_angle_deg", "slip_ratio", "Left-sidewall lateral displacement U3 (cf. Fig. 12a)"),
)

# Display scale and label of each response kind: SI values in, engineer's units out.
_SCALE = {"A": (1.0, "m/s²"), "LE": (1e6, "µε"), "U": (1e3, "mm")}
_SWEEP_LABEL = {"slip_ratio": ("slip ratio", 100.0, "%"), "slip_angle_deg": ("slip angle", 1.0, "°")}
_AXIS_NAME = {"1": "radial", "2": "circumferential", "3": "lateral"}


# Condition labels for figure titles: name, display scale, unit, format.
_CONDITION_LABEL = {
    "slip_ratio": ("slip ratio", 100.0, "%", "{:.3g}"),
    "slip_angle_deg": ("slip angle", 1.0, "°", "{:.3g}"),
    "load_N": ("load", 1.0, " N", "{:,.0f}"),
    "pressure_MPa": ("pressure", 1.0, " MPa", "{:.3g}"),
    "speed_kmh": ("speed", 1.0, " km/h", "{:.3g}"),
    "friction": ("friction", 1.0, "", "{:.2g}"),
}
# Held conditions besides the other slip, in the order a sweep is narrowed by them.
_HELD = ("load_N", "pressure_MPa", "speed_kmh", "friction")
#: Colour-map range used for the curves: rocket_r's first quarter is near-white on white.
CMAP_RANGE: tuple[float, float] = (0.25, 1.0)
#: Legend text of the dashed lines.
EDGE_LABEL = "contact-patch edges (true contact length, mean over the curves)"


def _close(values: np.ndarray, target: float, tol: float) -> np.ndarray:
    return np.abs(values - target) <= tol + 1e-9 * max(1.0, abs(target))


def select_sweep(
    conditions: pd.DataFrame, sweep: str, fixed: str, *, min_curves: int = 5, max_curves: int = 12
) -> tuple[np.ndarray, str]:
    """Rows nearest to a pure sweep of ``sweep``, with the other conditions held.

    The other slip (``fixed``) is brought as close to 0, and load, pressure,
    speed and friction as close to their rated values, as the data allow: for
    each held column in turn, the smallest tolerance around its target that
    still leaves ``min_curves`` distinct sweep values (or all there are).  On a
    pure sweep this keeps exactly its rows; on combined-slip or imported data it
    keeps the conditions closest to one.  One row per sweep value (the one
    nearest to the targets), thinned evenly to ``max_curves``.

    Parameters
    ----------
    conditions : DataFrame
        Operating conditions, one row per condition (``placement.names.CONDITION_COLUMNS``).
    sweep, fixed : str
        The swept column and the other slip column (held at 0).
    min_curves, max_curves : int, keyword-only

    Returns
    -------
    rows : ndarray of int
        Row positions, sorted by the sweep value.
    held : str
        What the rows hold, for a title: ``"slip angle = 0°, rated load / pressure
        / speed / friction"`` on a pure sweep, else the ranges, e.g.
        ``"nearest to a pure sweep: slip angle 0.5–1.2°, load 3,900–4,800 N"``.

    Raises
    ------
    DataError
        Fewer than 2 distinct sweep values.
    """
    s = conditions[sweep].to_numpy(dtype=float)
    rows = np.arange(len(conditions))
    if np.unique(s[s >= 0]).size >= 2:  # the paper's sweeps start at 0; keep a signed sweep only if nothing else
        rows = rows[s[rows] >= 0]
    targets = {fixed: 0.0, **{c: RATED_CONDITIONS[c] for c in _HELD}}
    targets = {c: t for c, t in targets.items() if c in conditions.columns}
    spread = {c: float(np.ptp(conditions[c].to_numpy(dtype=float))) or 1.0 for c in targets}
    for column, target in targets.items():
        values = conditions[column].to_numpy(dtype=float)[rows]
        need = min(int(min_curves), np.unique(s[rows]).size)
        for tol in np.unique(np.abs(values - target)):
            keep = rows[_close(values, target, tol)]
            if np.unique(s[keep]).size >= need:
                rows = keep
                break
    if np.unique(s[rows]).size < 2:
        raise DataError(
            f"plot_signals: the conditions hold fewer than 2 distinct {sweep} values; a {sweep} sweep needs at least two"
        )
    # One row per sweep value: the nearest to the targets (distances scaled by each column's spread).
    distance = sum(np.abs(conditions[c].to_numpy(dtype=float)[rows] - t) / spread[c] for c, t in targets.items())
    order = np.lexsort((distance, s[rows]))
    rows = rows[order]
    first = np.concatenate([[True], np.diff(s[rows]) != 0])
    rows = rows[first]
    if rows.size > max_curves:
        rows = rows[np.unique(np.round(np.linspace(0, rows.size - 1, int(max_curves))).astype(int))]
    return rows, _held_text(conditions.iloc[rows], targets)


def _held_text(chosen: pd.DataFrame, targets: dict[str, float]) -> str:
    exact, ranges = [], []
    for column, target in targets.items():
        values = chosen[column].to_numpy(dtype=float)
        name, scale, unit, fmt = _CONDITION_LABEL.get(column, (column, 1.0, "", "{:.3g}"))
        if _close(values, target, 0.0).all():
            exact.append(column)
        elif np.ptp(values) <= 1e-9 * max(1.0, abs(values[0])):
            ranges.append(f"{name} {fmt.format(values[0] * scale)}{unit}")
        else:
            ranges.append(f"{name} {fmt.format(values.min() * scale)}–{fmt.format(values.max() * scale)}{unit}")
    parts = []
    fixed = next(iter(targets), None)
    if fixed in exact:
        name, _, unit, _ = _CONDITION_LABEL.get(fixed, (fixed, 1.0, "", ""))
        parts.append(f"{name} = 0{unit.strip()}")
    held = [_CONDITION_LABEL[c][0] for c in _HELD if c in exact]
    if held:
        parts.append("rated " + " / ".join(held))
    if ranges:
        return "nearest to a pure sweep: " + ", ".join(ranges) + ("; " + ", ".join(parts) if parts else "")
    return ", ".join(parts)


def _kind(response: str) -> str:
    return response.rstrip("123")


def _simulate_sweeps(model: object, n_curves: int, n_samples: int) -> Signals:
    from ..tire import TireModel

    if not isinstance(model, TireModel):
        raise ConfigError(f"plot_signals: expected Signals or a TireModel, got {type(model).__name__}")
    kappa = np.linspace(0.0, 0.10, n_curves)
    alpha = np.linspace(0.0, 8.0, n_curves)
    conditions = {
        **{k: np.full(2 * n_curves, v) for k, v in RATED_CONDITIONS.items()},
        "slip_ratio": np.concatenate([kappa, np.zeros(n_curves)]),
        "slip_angle_deg": np.concatenate([np.zeros(n_curves), alpha]),
    }
    return model.simulate(conditions, n_samples=n_samples, dtype=np.float64)


def plot_signals(
    signals_or_model: Signals | object | None = None,
    *,
    out_dir: str | os.PathLike | None = None,
    path: str | os.PathLike | None = None,
    n_curves: int = 6,
    n_samples: int = 1024,
    zoom_mm: float | None = None,
    dpi: int = 150,
    figures: Sequence[str] | None = None,
) -> list[Path]:
    """Draw Figures 9–12 (crown U2, sidewall A1 vs slip ratio; sidewall A3, U3 vs slip angle).

    Parameters
    ----------
    signals_or_model : Signals or TireModel, optional
        A :class:`~placement.data.Signals` holding the sweeps (rows with
        ``slip_angle_deg == 0`` are the slip-ratio family, rows with
        ``slip_ratio == 0`` the slip-angle family; without such rows, the
        conditions nearest to them, see :func:`select_sweep`), or a tire model
        to simulate them with (default: ``TireModel()``).
    out_dir : path-like, keyword-only
        Folder for the PNGs (created); one of ``out_dir`` and ``path``.
    path : path-like, keyword-only
        Alternative: a file stem; figure names are appended to it.
    n_curves : int, keyword-only
        Curves per figure when simulating (evenly spaced over 0–10 % and 0–8°).
    n_samples : int, keyword-only
        Samples per revolution when simulating.
    zoom_mm : float, keyword-only
        Half-width of the x-axis window in mm of arc from the contact centre;
        default 3.5 contact half-lengths (the ground-deformation area).
    dpi : int, keyword-only
    figures : sequence of str, keyword-only
        Subset of figure stems (``FIGURES``) or prefixes such as ``"fig09"``.

    Returns
    -------
    list of Path
        The written PNG files, in figure order.

    Raises
    ------
    ConfigError
        Neither or both of ``out_dir`` and ``path``; an unknown figure name.
    DataError
        The signals hold fewer than 2 distinct values of a needed sweep, or miss the channel.
    """
    if (out_dir is None) == (path is None):
        raise ConfigError("plot_signals: give exactly one of out_dir= (a folder) or path= (a file stem)")
    if int(n_curves) < 2:
        raise ConfigError(f"plot_signals: n_curves must be >= 2, got {n_curves}")
    chosen = list(FIGURES)
    if figures is not None:
        chosen = [f for f in FIGURES if any(f.stem.startswith(str(w)) for w in figures)]
        unknown = [w for w in figures if not any(f.stem.startswith(str(w)) for f in FIGURES)]
        if unknown:
            raise ConfigError(f"plot_signals: unknown figure {unknown[0]!r}; valid: {[f.stem for f in FIGURES]}")

    import matplotlib

    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import seaborn as sns

    if signals_or_model is None:
        from ..tire import TireModel

        signals_or_model = TireModel()
    signals = signals_or_model if isinstance(signals_or_model, Signals) else _simulate_sweeps(signals_or_model, int(n_curves), int(n_samples))

    if out_dir is not None:
        folder = Path(out_dir)
        stem_prefix = ""
    else:
        folder = Path(path).parent
        stem_prefix = Path(path).name + "_"
    folder.mkdir(parents=True, exist_ok=True)

    written: list[Path] = []
    sns.set_theme(context="paper", style="whitegrid")
    for fig_spec in chosen:
        fig = signal_figure(signals, fig_spec.stem, zoom_mm=zoom_mm)
        target = folder / f"{stem_prefix}{fig_spec.stem}.png"
        try:
            fig.savefig(target, dpi=int(dpi))
        finally:
            plt.close(fig)
        written.append(target)
    return written


def signal_figure(signals: Signals, figure: str, *, zoom_mm: float | None = None) -> object:
    """One of Figures 9–12 drawn from ``signals``, open (the caller closes it).

    Parameters
    ----------
    signals : Signals
        Holding the sweep (or conditions near one, :func:`select_sweep`).
    figure : str
        A stem of :data:`FIGURES` or its prefix (``"fig09"``).
    zoom_mm : float, optional, keyword-only
        As in :func:`plot_signals`.

    Returns
    -------
    matplotlib Figure

    Raises
    ------
    ConfigError
        Unknown figure.
    DataError
        Missing channel, or fewer than 2 sweep values.
    """
    import matplotlib

    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import seaborn as sns
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import ListedColormap, Normalize

    matches = [f for f in FIGURES if f.stem.startswith(str(figure))]
    if not matches:
        raise ConfigError(f"plot_signals: unknown figure {figure!r}; valid: {[f.stem for f in FIGURES]}")
    fig_spec = matches[0]
    if fig_spec.position not in signals.positions or fig_spec.response not in signals.responses:
        raise DataError(f"plot_signals: signals have no channel {fig_spec.position} {fig_spec.response}")
    cond = signals.conditions
    order, held = select_sweep(cond, fig_spec.sweep, fig_spec.fixed)
    sweep = cond[fig_spec.sweep].to_numpy(dtype=float)[order]
    scale, unit = _SCALE[_kind(fig_spec.response)]
    label, sweep_scale, sweep_unit = _SWEEP_LABEL[fig_spec.sweep]
    y = signals.sel(fig_spec.position, fig_spec.response)[order] * scale
    x = signals.arc_mm()[order]
    half = signals.derived["contact_half_length_m"].to_numpy()[order] if "contact_half_length_m" in signals.derived else np.full(len(order), np.nan)
    window = float(zoom_mm) if zoom_mm is not None else 3.5e3 * float(np.nanmax(half)) if np.isfinite(half).any() else 300.0

    fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    norm = Normalize(vmin=float(sweep.min() * sweep_scale), vmax=float(max(sweep.max(), sweep.min() + 1e-12) * sweep_scale))
    # rocket_r starts near white: cut its pale end so the smallest sweep value stays visible on white.
    cmap = ListedColormap(sns.color_palette("rocket_r", as_cmap=True)(np.linspace(*CMAP_RANGE, 256)))
    for i in range(len(order)):
        keep = np.abs(x[i]) <= window
        ax.plot(x[i][keep], y[i][keep], color=cmap(norm(sweep[i] * sweep_scale)), lw=1.4)
    if np.isfinite(half).any():
        for k, edge in enumerate((-1.0, 1.0)):
            ax.axvline(edge * 1e3 * float(np.nanmean(half)), color="0.5", lw=0.8, ls="--", label=EDGE_LABEL if k == 0 else None)
        ax.legend(loc="best", fontsize=7, frameon=True)
    ax.set_xlim(-window, window)
    axis = _AXIS_NAME[fig_spec.response[-1]]
    ax.set_xlabel("arc from contact centre along the liner [mm]  (entry < 0 < exit)")
    ax.set_ylabel(f"{fig_spec.response}, {axis} [{unit}]")
    ax.set_title(f"{fig_spec.title}\n{fig_spec.position}; {held}", fontsize=9)
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, pad=0.01)
    bar.set_label(f"{label} [{sweep_unit}]")
    return fig
