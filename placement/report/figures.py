"""Study figures: the cost–error front over all trials (validated errors with
their intervals), and how often each position × sensor type appears on the front.

Both take the tables of :mod:`placement.report.tables` and write one PNG; they
never touch the study or the evaluator.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from ..names import POSITIONS

__all__ = ["pareto_figure", "place_labels", "plot_pareto", "plot_position_type_frequency", "position_type_counts"]


def _pyplot():
    import matplotlib

    if os.environ.get("MPLBACKEND") is None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Colours: front, baselines, trial cloud, infeasible.
_FRONT, _BASE, _CLOUD, _INFEASIBLE = "#c44e52", "#222222", "#4c72b0", "#8c8c8c"
# Label offsets tried around a point, in points: rings of growing radius, 8 directions each
# (upper right first, where a label reads most naturally next to a falling front).
_RADII = (9.0, 18.0, 30.0, 44.0, 60.0, 80.0, 105.0)
_ANGLES = (45.0, 0.0, 90.0, -45.0, 135.0, 180.0, -90.0, -135.0)


def _num(frame: pd.DataFrame, column: str) -> np.ndarray:
    if column not in frame.columns:
        return np.full(len(frame), np.nan)
    return pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)


def _overlaps(box: Any, boxes: Sequence[Any]) -> bool:
    return any(box.overlaps(b) for b in boxes)


def place_labels(
    ax: Any,
    x: Sequence[float],
    y: Sequence[float],
    texts: Sequence[str],
    *,
    fontsize: float = 8.0,
    color: str = "#222222",
    occupied: list[Any] | None = None,
) -> list[Any]:
    """Annotate points with labels that overlap neither each other nor the points.

    Each label tries offsets on rings of growing radius around its point and
    keeps the first whose text box is inside the axes and clear of every box
    placed so far (labels and the points' own markers); a label set away from
    its point gets a thin leader line.  The axes' limits and scales must be
    final (the boxes are measured in display coordinates with the figure's
    renderer).

    Parameters
    ----------
    ax : matplotlib Axes
    x, y : sequence of float
        Data coordinates of the points.
    texts : sequence of str
        One label per point.
    fontsize : float
        Points.
    color : str
    occupied : list of Bbox, optional
        Display-space boxes to avoid; extended in place with the labels placed,
        so several calls share one list.

    Returns
    -------
    list of Annotation
        In the order of ``texts``.
    """
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox

    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    boxes = occupied if occupied is not None else []
    px = fig.dpi / 72.0
    marker = 4.5 * px  # half-size of a marker's box, pixels
    for xi, yi in zip(x, y):
        cx, cy = ax.transData.transform((xi, yi))
        boxes.append(Bbox([[cx - marker, cy - marker], [cx + marker, cy + marker]]))
    out = []
    for xi, yi, text in zip(x, y, texts):
        ann = ax.annotate(text, (xi, yi), xytext=(0, 0), textcoords="offset points", fontsize=fontsize, color=color, zorder=7)
        chosen = None
        for radius in _RADII:
            for angle in _ANGLES:
                dx, dy = radius * np.cos(np.radians(angle)), radius * np.sin(np.radians(angle))
                ann.set_position((dx, dy))
                ann.set_ha("left" if dx > 1e-9 else "right" if dx < -1e-9 else "center")
                ann.set_va("bottom" if dy > 1e-9 else "top" if dy < -1e-9 else "center")
                ann.update_positions(renderer)  # the text's transform follows the offset only after this
                box = Text.get_window_extent(ann, renderer).expanded(1.08, 1.15)
                inside = box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0 and box.y1 <= frame.y1
                if inside and not _overlaps(box, boxes):
                    chosen = (radius, box)
                    break
            if chosen:
                break
        if chosen is None:  # nowhere free inside: the farthest ring, upper right, may overlap
            ann.set_position((_RADII[-1] * 0.7, _RADII[-1] * 0.7))
            ann.set_ha("left")
            ann.set_va("bottom")
            ann.update_positions(renderer)
            chosen = (_RADII[-1], Text.get_window_extent(ann, renderer))
        radius, box = chosen
        boxes.append(box)
        if radius > _RADII[0]:
            # A label set away from its point needs a leader line to say whose it is.
            offset, ha, va = ann.get_position(), ann.get_ha(), ann.get_va()
            ann.remove()
            ann = ax.annotate(
                text, (xi, yi), xytext=offset, textcoords="offset points", ha=ha, va=va, fontsize=fontsize, color=color, zorder=7,
                arrowprops={"arrowstyle": "-", "color": "0.45", "lw": 0.6, "shrinkA": 1, "shrinkB": 3},
            )
            ann.update_positions(renderer)
        out.append(ann)
    return out


def _segment_boxes(ax: Any, x: Sequence[float], lo: Sequence[float], hi: Sequence[float], *, half_width_pt: float = 4.0) -> list[Any]:
    """Display-space boxes around vertical segments (error bars, pool-to-validated lines, markers) for labels to avoid."""
    from matplotlib.transforms import Bbox

    half = half_width_pt * ax.figure.dpi / 72.0
    out = []
    for xi, a, b in zip(x, lo, hi):
        if not (np.isfinite(xi) and np.isfinite(a) and np.isfinite(b)):
            continue
        (x0, y0), (_, y1) = ax.transData.transform([(xi, min(a, b)), (xi, max(a, b))])
        out.append(Bbox([[x0 - half, y0 - half], [x0 + half, y1 + half]]))
    return out


def _caption(validated: bool, validation: Mapping[str, Any] | None, empty: bool) -> str:
    if validated:
        v = validation or {}
        sizes = (
            f" (pool {int(v['n_pool']):,} conditions, validation {int(v['n_validation']):,})"
            if v.get("n_pool") is not None and v.get("n_validation") is not None
            else ""
        )
        scheme = f": {v['scheme']}" if v.get("scheme") else ""
        text = (
            "Solid points with bars: validated MRE. Each front set (P1, P2, … in cost order) and baseline was refit on the search pool and "
            f"scored once on conditions the search never saw{sizes}; bars are 95 % bootstrap intervals over those conditions.\n"
            f"Faint: the search's own pool score{scheme}, for comparison only (a dotted line joins a set's two values)."
        )
    else:
        text = (
            "Not validated: every error shown is the search's own pool score, measured on the conditions it optimised on.\n"
            "Front sets are named P1, P2, … in cost order (see summary.md)."
        )
    if empty:
        text += "\nNo sensor set met the constraints: the front is empty; crosses are the infeasible trials."
    return text


def pareto_figure(
    trials: pd.DataFrame,
    pareto: pd.DataFrame,
    baselines: pd.DataFrame | None,
    *,
    budget: float | None = None,
    title: str = "",
    validation: Mapping[str, Any] | None = None,
) -> Any:
    """The figure of :func:`plot_pareto`, open (the caller closes it).

    Returns
    -------
    matplotlib Figure
        With the attributes ``labels`` (the point labels' annotations) and
        ``caption`` (the caption's Text), for tests and callers that add to it.
    """
    import seaborn as sns

    from .tables import VALIDATION, has_validation, short_names

    plt = _pyplot()
    sns.set_theme(style="whitegrid", context="notebook")
    fig = plt.figure(figsize=(11.0, 6.6), dpi=120)
    ax = fig.add_axes((0.08, 0.21, 0.62, 0.71))
    base = baselines if baselines is not None else pd.DataFrame()
    validated = len(pareto) > 0 and has_validation(pareto)
    base_validated = len(base) > 0 and has_validation(base)
    cloud_alpha = 0.22 if validated else 0.45

    done = trials[(trials["state"] == "COMPLETE") & np.isfinite(_num(trials, "mre"))].drop_duplicates("config_key")
    feasible = done["feasible"].astype(bool)
    ys: list[np.ndarray] = [done["mre"].to_numpy(dtype=float)]
    ax.scatter(done.loc[feasible, "cost"], done.loc[feasible, "mre"], s=12, alpha=cloud_alpha, color=_CLOUD, lw=0,
               label=f"trials: pool score ({int(feasible.sum())} sets)")
    if (~feasible).any():
        ax.scatter(done.loc[~feasible, "cost"], done.loc[~feasible, "mre"], s=22 if pareto.empty else 14, alpha=0.8 if pareto.empty else 0.45,
                   marker="x", color=_INFEASIBLE, label=f"infeasible trials ({int((~feasible).sum())})")

    cost = _num(pareto, "cost")
    pool = _num(pareto, "mre")
    label_x, label_y = list(cost), list(pool)
    segments: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = [(cost, pool, pool)]
    if validated:
        val, lo, hi = _num(pareto, VALIDATION), _num(pareto, f"{VALIDATION}_lo"), _num(pareto, f"{VALIDATION}_hi")
        ax.scatter(cost, pool, s=30, facecolor="none", edgecolor=_FRONT, alpha=0.45, lw=1.0, zorder=3, label="front: pool score")
        ax.vlines(cost, np.fmin(pool, val), np.fmax(pool, val), color=_FRONT, alpha=0.35, lw=0.8, ls=":", zorder=2)
        ax.plot(cost, val, color=_FRONT, lw=1.2, alpha=0.7, zorder=3)
        ax.errorbar(cost, val, yerr=[np.clip(val - lo, 0, None), np.clip(hi - val, 0, None)], fmt="o", ms=6, color=_FRONT,
                    ecolor=_FRONT, elinewidth=1.3, capsize=3, zorder=4, label=f"front: validated MRE, 95 % interval ({len(pareto)})")
        label_y = list(val)
        ys += [val, lo, hi, pool]
        segments += [(cost, np.fmin(lo, pool), np.fmax(hi, pool)), (cost, val, val)]
    elif len(pareto):
        ax.step(cost, pool, where="post", color=_FRONT, lw=1.6, zorder=3)
        ax.scatter(cost, pool, s=40, color=_FRONT, zorder=4, label=f"front: pool score ({len(pareto)})")
    base_x: list[float] = []
    base_y: list[float] = []
    base_names: list[str] = []
    if len(base):
        bc, bpool = _num(base, "cost"), _num(base, "mre")
        if base_validated:
            bval, blo, bhi = _num(base, VALIDATION), _num(base, f"{VALIDATION}_lo"), _num(base, f"{VALIDATION}_hi")
            ax.scatter(bc, bpool, s=70, marker="D", facecolor="none", edgecolor=_BASE, alpha=0.35, lw=1.0, zorder=4, label="baselines: pool score")
            ax.vlines(bc, np.fmin(bpool, bval), np.fmax(bpool, bval), color=_BASE, alpha=0.3, lw=0.8, ls=":", zorder=2)
            ax.errorbar(bc, bval, yerr=[np.clip(bval - blo, 0, None), np.clip(bhi - bval, 0, None)], fmt="D", ms=7, mfc="white", mec=_BASE,
                        mew=1.5, ecolor=_BASE, elinewidth=1.2, capsize=3, zorder=5, label="baselines: validated MRE, 95 % interval")
            by = bval
            ys += [bval, blo, bhi, bpool]
            segments += [(bc, np.fmin(blo, bpool), np.fmax(bhi, bpool))]
        else:
            ax.scatter(bc, bpool, s=90, marker="D", facecolor="none", edgecolor=_BASE, lw=1.5, zorder=5, label="baselines: pool score")
            by = bpool
            ys += [bpool]
            segments += [(bc, bpool, bpool)]
        keep = np.isfinite(bc) & np.isfinite(by)
        base_x, base_y = list(bc[keep]), list(by[keep])
        base_names = [str(n) for n, k in zip(base["name"], keep) if k]
    if budget is not None:
        ax.axvline(budget, color="#55a868", ls="--", lw=1.2, label=f"budget {budget:g} €")

    errs = np.concatenate([np.asarray(v, dtype=float).ravel() for v in ys]) if ys else np.zeros(0)
    errs = errs[np.isfinite(errs) & (errs > 0)]
    if errs.size and errs.max() / errs.min() > 20:
        from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

        ax.set_yscale("log")
        # 1-2-5 ticks in plain numbers: a manager reads "2 %" faster than 2·10⁰.
        ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
        ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("cost [€]")
    ax.set_ylabel("mean relative error over targets [%]" + (" (validated)" if validated else " (pool score)"))
    heading = title or "cost against error"
    if pareto.empty:
        heading += ": no sensor set met the constraints"
        ax.text(0.5, 0.5, "front empty: no feasible sensor set", transform=ax.transAxes, ha="center", va="center", fontsize=12, color="#8c2d2d",
                bbox={"boxstyle": "round", "fc": "white", "ec": "#8c2d2d", "alpha": 0.85})
    ax.set_title(heading)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=True, borderaxespad=0.0)
    fig.caption = fig.text(0.08, 0.015, _caption(validated, validation, pareto.empty), fontsize=8, va="bottom", ha="left", wrap=True)

    # Limits are final from here: labels are placed in display coordinates.
    ax.autoscale_view()
    ax.set_xlim(*ax.get_xlim())
    ax.set_ylim(*ax.get_ylim())
    fig.canvas.draw()
    occupied: list[Any] = [box for x, lo, hi in segments for box in _segment_boxes(ax, x, lo, hi)]
    names = short_names(pareto) if len(pareto) else []
    ok = [i for i in range(len(pareto)) if np.isfinite(label_x[i]) and np.isfinite(label_y[i])]
    labels = place_labels(ax, [label_x[i] for i in ok], [label_y[i] for i in ok], [names[i] for i in ok], color=_FRONT, occupied=occupied)
    labels += place_labels(ax, base_x, base_y, base_names, color=_BASE, occupied=occupied)
    fig.labels = labels
    return fig


def plot_pareto(
    trials: pd.DataFrame,
    pareto: pd.DataFrame,
    baselines: pd.DataFrame | None,
    path: str | os.PathLike,
    *,
    budget: float | None = None,
    title: str = "",
    validation: Mapping[str, Any] | None = None,
) -> Path:
    """Cost against error: validated errors with 95 % intervals, the search's pool score faintly.

    With validated errors (``mre_validation`` and its interval on the front,
    and on the baselines), front sets and baselines are drawn at their
    validated MRE with error bars, their pool score as faint hollow markers
    joined by a dotted line; the trial cloud is the pool score.  Without them
    the figure says it is not validated and draws the pool score.  Front points
    are labelled with their short names (P1, P2, … in cost order, as in
    summary.md), baselines with their names, placed so that no labels overlap
    (:func:`place_labels`).  An empty front draws the infeasible trials and says so.

    Parameters
    ----------
    trials, pareto, baselines : DataFrame
        ``trials.csv``, ``pareto.csv`` and ``baselines.csv`` tables.
    path : path
        PNG to write.
    budget : float, optional
        Draws the budget as a vertical line (euro).
    title : str
        Figure title (the study name).
    validation : mapping, optional
        ``facts["validation"]`` of :func:`placement.report.summary.summary_markdown`
        (``n_pool``, ``n_validation``, ``scheme``), for the caption.

    Returns
    -------
    Path
        ``path``.  The error axis is logarithmic when the errors drawn span more
        than a factor of 20.
    """
    plt = _pyplot()
    fig = pareto_figure(trials, pareto, baselines, budget=budget, title=title, validation=validation)
    return _save(fig, path, plt)



def _save(fig: Any, path: str | Path, plt: Any) -> Path:
    """Write ``fig`` to ``path`` and close it, even when the write fails (no figure left open)."""
    path = Path(path)
    try:
        fig.savefig(path)
    finally:
        plt.close(fig)
    return path

def plot_power(
    pareto: pd.DataFrame,
    path: str | os.PathLike,
    *,
    max_power_uW: float | None = None,
    harvest_uW: Mapping[float, float] | None = None,
    title: str = "",
) -> Path | None:
    """Validated error against power for the front, coloured by cost (``figures/power.png``).

    Front points (the pool score where the study did not validate) with their
    95 % intervals, labelled P1, P2, … as in summary.md; the power limit and the
    harvester's power at each speed of its curve as vertical lines.

    Parameters
    ----------
    pareto : DataFrame
        ``pareto.csv`` with ``power_uW``.
    path : path
        PNG to write.
    max_power_uW : float, optional
        The search's power limit, µW.
    harvest_uW : mapping of float to float, optional
        The harvester curve ``{km/h: µW}``.
    title : str

    Returns
    -------
    Path or None
        ``path``; None (nothing written) for a front without power figures.
    """
    import seaborn as sns
    from matplotlib.colors import Normalize

    from .tables import VALIDATION, has_validation, short_names

    if pareto.empty or "power_uW" not in pareto.columns or not np.isfinite(_num(pareto, "power_uW")).any():
        return None
    plt = _pyplot()
    sns.set_theme(style="whitegrid", context="notebook")
    fig = plt.figure(figsize=(9.5, 6.0), dpi=120)
    ax = fig.add_axes((0.09, 0.12, 0.70, 0.80))
    validated = has_validation(pareto)
    power, cost = _num(pareto, "power_uW"), _num(pareto, "cost")
    err = _num(pareto, VALIDATION if validated else "mre")
    c_lo, c_hi = float(np.nanmin(cost)), float(np.nanmax(cost))
    # One cost on the whole front: a colour scale of ±1 € around it, not one of 1e-9 €.
    norm = Normalize(vmin=c_lo - 1.0, vmax=c_hi + 1.0) if c_hi - c_lo < 1e-6 else Normalize(vmin=c_lo, vmax=c_hi)
    cmap = plt.get_cmap("viridis")
    if validated:
        lo, hi = _num(pareto, f"{VALIDATION}_lo"), _num(pareto, f"{VALIDATION}_hi")
        for x, y, a, b, c in zip(power, err, lo, hi, cost):
            ax.errorbar([x], [y], yerr=[[max(y - a, 0.0)], [max(b - y, 0.0)]], fmt="none", ecolor=cmap(norm(c)), elinewidth=1.2, capsize=3, zorder=3)
    points = ax.scatter(power, err, c=cost, cmap=cmap, norm=norm, s=55, edgecolor="black", lw=0.5, zorder=4)
    fig.colorbar(points, ax=ax, fraction=0.05, pad=0.02).set_label("cost [€]")
    for name, x, y in zip(short_names(pareto), power, err):
        if np.isfinite(x) and np.isfinite(y):
            ax.annotate(name, (x, y), xytext=(5, 5), textcoords="offset points", fontsize=8)
    for v, p in sorted((harvest_uW or {}).items()):
        ax.axvline(float(p), color="#55a868", ls=":", lw=1.0)
        ax.text(float(p), 0.02, f" harvester at {float(v):g} km/h", transform=ax.get_xaxis_transform(), rotation=90, va="bottom", ha="right", fontsize=7, color="#55a868")
    if max_power_uW is not None:
        ax.axvline(float(max_power_uW), color="#c44e52", ls="--", lw=1.2, label=f"power limit {float(max_power_uW):g} µW")
        ax.legend(loc="upper right", fontsize=8)
    if np.nanmax(power) / max(np.nanmin(power[power > 0]) if (power > 0).any() else 1.0, 1e-12) > 20:
        ax.set_xscale("log")
    ax.set_xlabel("sensors' mean power [µW]")
    ax.set_ylabel("mean relative error over targets [%]" + (" (validated)" if validated else " (pool score)"))
    ax.set_title(title or "error against power")
    return _save(fig, path, plt)


def position_type_counts(pareto: pd.DataFrame, *, types: Sequence[str], positions: Sequence[str] = POSITIONS) -> pd.DataFrame:
    """How many front configurations use each (position, type).

    Returns
    -------
    DataFrame, shape (n_positions, n_types)
        Integer counts; index positions, columns types.
    """
    counts = pd.DataFrame(0, index=list(positions), columns=list(types))
    for key in pareto.get("config_key", pd.Series(dtype=str)):
        if not key or key == "empty":
            continue
        for part in key.split("|"):
            position, sensor = part.split(":")[:2]
            if position in counts.index and sensor in counts.columns:
                counts.loc[position, sensor] += 1
    return counts


def plot_position_type_frequency(
    pareto: pd.DataFrame,
    path: str | os.PathLike,
    *,
    types: Sequence[str],
    positions: Sequence[str] = POSITIONS,
    title: str = "",
) -> Path:
    """Heatmap: share of the front's configurations that place each type at each position.

    Parameters
    ----------
    pareto : DataFrame
        ``pareto.csv``.
    path : path
        PNG to write.
    types, positions : sequence of str
        Axes of the map (the study's sensor space).
    """
    import seaborn as sns

    plt = _pyplot()
    counts = position_type_counts(pareto, types=types, positions=positions)
    share = counts / max(1, len(pareto))
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(types), 1.2 + 0.5 * len(positions)), dpi=120)
    annot = np.array([[f"{100 * s:.0f} %\n({c})" for s, c in zip(rs, rc)] for rs, rc in zip(share.to_numpy(), counts.to_numpy())])
    sns.heatmap(share, vmin=0, vmax=1, cmap="rocket_r", annot=annot, fmt="", cbar_kws={"label": "share of front configurations"}, ax=ax, linewidths=0.5)
    ax.set_xlabel("sensor type")
    ax.set_ylabel("position")
    ax.set_title(title or f"position × type on the front ({len(pareto)} configurations)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
