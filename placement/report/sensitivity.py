"""sensitivity.csv and the sensitivity heatmaps (the spirit of the paper's Figures 7–8).

``sensitivity.csv`` has one row per (position, sub-area, response, input) with the
columns of :meth:`placement.sensitivity.SensitivityMap.to_frame`:
``position, sub_area, response, input, S, S_total, S_additive, class, h0, rho, theta,
cv, sign_changes, interaction, status, method``.  Indices are fractions; NaN where
MDRM is undefined (``status`` says why, ``class`` is "undefined").
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from ..data import default_file_mode, read_csv_table
from ..errors import DataError
from ..names import POSITIONS, RESPONSES, SUB_AREAS

__all__ = ["SENSITIVITY_COLUMNS", "LEGEND_TEXTS", "write_sensitivity_csv", "read_sensitivity_csv", "sensitivity_figure", "plot_sensitivity"]

#: Column order of sensitivity.csv.
SENSITIVITY_COLUMNS: tuple[str, ...] = (
    "position", "sub_area", "response", "input", "S", "S_total", "S_additive", "class",
    "h0", "rho", "theta", "cv", "sign_changes", "interaction", "status", "method",
)


def _frame(result: Any) -> pd.DataFrame:
    frame = result if isinstance(result, pd.DataFrame) else result.to_frame()
    missing = [c for c in SENSITIVITY_COLUMNS if c not in frame.columns]
    if missing:
        raise DataError(f"sensitivity table: missing columns {missing}; pass a SensitivityMap or its to_frame()")
    return frame.loc[:, list(SENSITIVITY_COLUMNS)]


def write_sensitivity_csv(result: Any, path: str | os.PathLike) -> Path:
    """Write ``sensitivity.csv`` atomically (a temporary file renamed into place).

    Parameters
    ----------
    result : SensitivityMap or DataFrame
        A map from :func:`placement.sensitivity.sensitivity_map`, or its ``to_frame()``.
    path : path
        Destination; parent folders are created.

    Returns
    -------
    Path
        ``path``.
    """
    frame = _frame(result)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".csv.tmp")
    os.close(fd)
    try:
        frame.to_csv(tmp, index=False, float_format="%.10g")
        os.chmod(tmp, default_file_mode())  # mkstemp makes 0600
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_sensitivity_csv(path: str | os.PathLike) -> pd.DataFrame:
    """Read a ``sensitivity.csv`` back (the table :func:`plot_sensitivity` accepts).

    Raises
    ------
    DataError
        Missing file or columns.
    """
    return read_csv_table(path, SENSITIVITY_COLUMNS, hint="write one with write_sensitivity_csv()")


#: The heatmaps' legend: what grey cells, outlines and the sub-area letters mean.
LEGEND_TEXTS: tuple[str, ...] = (
    "grey: undefined (NaN), MDRM not defined where the mean response is ≈ 0",
    "outlined: high class, S ≥ 0.8",
    "A: entry to the contact patch",
    "B: contact patch",
    "C: exit from the contact patch",
)
_UNDEFINED_GREY = "#d9d9d9"
_HIGH_EDGE = "#1f77b4"


def _pyplot() -> Any:
    import matplotlib

    if os.environ.get("MPLBACKEND") is None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _legend(fig: Any) -> Any:
    """The legend under the panels: grey cells, outlined cells, the three sub-areas."""
    from matplotlib.patches import Patch

    handles = [
        Patch(facecolor=_UNDEFINED_GREY, edgecolor="0.6"),
        Patch(facecolor="white", edgecolor=_HIGH_EDGE, linewidth=1.6),
        *(Patch(facecolor="none", edgecolor="none") for _ in range(3)),
    ]
    return fig.legend(handles, list(LEGEND_TEXTS), loc="lower center", ncol=3, fontsize=7.5, frameon=False,
                      bbox_to_anchor=(0.5, 0.0), handlelength=1.4, columnspacing=1.6)


def sensitivity_figure(
    result: Any,
    *,
    value: str = "S",
    inputs: Sequence[str] | None = None,
    responses: Sequence[str] | None = None,
    title: str = "",
) -> Any:
    """The figure of :func:`plot_sensitivity`, open (the caller closes it); same parameters but ``path``."""
    import seaborn as sns
    from matplotlib.patches import Rectangle

    frame = _frame(result)
    if value not in ("S", "S_total", "S_additive"):
        raise DataError(f"value={value!r}: choose 'S', 'S_total' or 'S_additive'")
    ins = list(dict.fromkeys(frame["input"])) if inputs is None else list(inputs)
    resp = [r for r in RESPONSES if r in set(frame["response"])] if responses is None else list(responses)
    unknown = [i for i in ins if i not in set(frame["input"])] + [r for r in resp if r not in set(frame["response"])]
    if unknown:
        raise DataError(f"plot_sensitivity: {unknown} not in the table; inputs {sorted(set(frame['input']))}")
    positions = [p for p in POSITIONS if p in set(frame["position"])]

    plt = _pyplot()
    fig, axes = plt.subplots(
        len(ins), len(resp), figsize=(1.45 * len(resp) + 1.6, 2.7 * len(ins) + 0.6), squeeze=False, sharex=True, sharey=True
    )
    cmap = sns.color_palette("rocket_r", as_cmap=True).with_extremes(bad=_UNDEFINED_GREY)
    for i, name in enumerate(ins):
        part = frame[frame["input"] == name]
        for j, r in enumerate(resp):
            ax = axes[i, j]
            grid = (
                part[part["response"] == r]
                .pivot(index="position", columns="sub_area", values=value)
                .reindex(index=positions, columns=list(SUB_AREAS))
                .astype(float)
            )
            # Drawn with imshow, not sns.heatmap: seaborn redraws the whole figure
            # for every panel to check tick overlap, quadratic in the panel count.
            data = grid.to_numpy()
            ax.imshow(np.ma.masked_invalid(data), cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto", interpolation="nearest")
            for (y, x), v in np.ndenumerate(data):
                if np.isfinite(v):
                    ax.text(x, y, f"{v:.2f}", ha="center", va="center", fontsize=6.5, color="white" if v > 0.55 else "black")
            ax.set_xticks(range(len(SUB_AREAS)), list(SUB_AREAS))
            ax.set_yticks(range(len(positions)), positions)
            ax.set_xticks(np.arange(-0.5, len(SUB_AREAS)), minor=True)
            ax.set_yticks(np.arange(-0.5, len(positions)), minor=True)
            ax.grid(which="minor", color="white", linewidth=0.4)
            ax.grid(which="major", visible=False)
            ax.tick_params(which="minor", length=0)
            high = np.argwhere(data >= 0.8)
            for y, x in high:
                ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, fill=False, edgecolor=_HIGH_EDGE, linewidth=1.6))
            ax.set_xlabel("")
            ax.set_ylabel(name if j == 0 else "")
            ax.set_title(r if i == 0 else "", fontsize=9)
            ax.tick_params(labelsize=7, length=0)
            if j:
                ax.tick_params(labelleft=False)
    height = fig.get_size_inches()[1]
    # Room under the panels for the legend (about 0.75 in, whatever the figure's height).
    fig.subplots_adjust(left=0.09, right=0.91, bottom=0.75 / height + 0.05, top=0.88, wspace=0.08, hspace=0.12)
    cax = fig.add_axes((0.93, 0.15, 0.012, 0.65))
    mappable = plt.cm.ScalarMappable(norm=plt.Normalize(0, 1), cmap=cmap)
    bar = fig.colorbar(mappable, cax=cax, ticks=[0, 0.6, 0.8, 1.0])
    bar.set_label({"S": "first-order S (MDRM)", "S_total": "total effect (MDRM)", "S_additive": "first-order S (additive DRM)"}[value], fontsize=8)
    bar.ax.tick_params(labelsize=7)
    _legend(fig)
    fig.suptitle(title or "Sensitivity map: positions × sub-areas (A entry, B contact, C exit); outlined: high (S ≥ 0.8)", fontsize=10)
    return fig


def plot_sensitivity(
    result: Any,
    path: str | os.PathLike,
    *,
    value: str = "S",
    inputs: Sequence[str] | None = None,
    responses: Sequence[str] | None = None,
    title: str = "",
) -> Path:
    """Heatmaps of the sensitivity map: one panel per input (row) and response (column).

    Each panel is the unfolded ground-deformation area as in the paper's Figure 5:
    the 7 positions (rows, left to right of the tire from top to bottom) × the
    sub-areas A entry, B contact, C exit (columns), coloured by the index on [0, 1]
    and annotated with its value; the colour bar marks the paper's class limits
    0.6 and 0.8, and cells in the high class are outlined.  Undefined cells are grey.
    A legend under the panels explains grey cells, outlines and the sub-areas
    (:data:`LEGEND_TEXTS`).

    Parameters
    ----------
    result : SensitivityMap or DataFrame
        A map or its ``to_frame()`` / :func:`read_sensitivity_csv` table.
    path : path
        PNG to write.
    value : {"S", "S_total", "S_additive"}, keyword-only
        Which index to draw.
    inputs, responses : sequence of str, optional, keyword-only
        Subsets and order (default: all inputs; the 9 responses in vocabulary order).
    title : str, keyword-only

    Returns
    -------
    Path
        ``path``.
    """
    plt = _pyplot()
    fig = sensitivity_figure(result, value=value, inputs=inputs, responses=responses, title=title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.savefig(path, dpi=130)
    finally:
        plt.close(fig)
    return path
