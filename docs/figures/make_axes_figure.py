"""Draw docs/figures/tire_axes.png: the tire, its angle, response axes and force signs.

    python docs/figures/make_axes_figure.py

Three views of the conventions in docs/data-format.md (placement/tire/geometry.py):
side view from the R side (wheel plane: angle τ, entry, patch, exit, axes 1 and 2,
Fx, Fz, spin), rear view (the 7 positions, L/R as seen from behind, axis 3, Fy),
top view (slip angle and the lateral force it gives).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Arc, FancyArrowPatch  # noqa: E402

OUT = Path(__file__).with_name("tire_axes.png")
BLUE, RED, GREEN, GREY = "#1f5fa8", "#c0392b", "#1e8449", "#7f8c8d"


def arrow(ax: plt.Axes, start: tuple[float, float], end: tuple[float, float], color: str, text: str = "", offset: tuple[float, float] = (0, 0), **kw: object) -> None:
    ax.add_patch(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=14, color=color, lw=2, **kw))
    if text:
        ax.text(end[0] + offset[0], end[1] + offset[1], text, color=color, fontsize=10, ha="center", va="center")


def side_view(ax: plt.Axes) -> None:
    """Wheel plane seen from the R side: x forward (right), z up, the tire rolls to the right."""
    r0, flat = 1.0, 0.93
    tau = np.linspace(-np.pi, np.pi, 721)
    x, z = -r0 * np.sin(tau), -r0 * np.cos(tau)
    z = np.maximum(z, -flat)  # the flattened contact patch
    ax.plot(x, z, color="k", lw=2)
    ax.plot(0.72 * x, np.maximum(-0.72 * np.cos(tau), -0.72), color=GREY, lw=1, ls="--")  # inner liner
    ax.add_patch(plt.Circle((0, 0), 0.42, fill=False, color=GREY, lw=1.5))  # rim
    ax.axhline(-flat, color="k", lw=1)
    a = np.arccos(flat)
    ax.fill_between([-np.sin(a), np.sin(a)], -flat - 0.04, -flat, color="#f5cba7")
    # angle τ from the contact centre, increasing with time (clockwise here)
    ax.plot([0, 0], [0, -flat], color=GREY, lw=0.8)
    for t, label in ((-np.pi / 3, "τ < 0\nentry (A)"), (np.pi / 3, "τ > 0\nexit (C)")):
        ax.plot([0, -1.2 * np.sin(t)], [0, -1.2 * np.cos(t)], color=GREY, lw=0.8, ls=":")
        ax.text(-1.38 * np.sin(t), -1.38 * np.cos(t), label, ha="center", va="center", fontsize=9)
    ax.text(0, -flat - 0.16, "contact patch (B), τ = 0", ha="center", fontsize=9)
    ax.add_patch(Arc((0, 0), 0.5, 0.5, theta1=-90, theta2=-45, color=GREY))
    ax.text(0.17, -0.34, "τ", fontsize=10)
    ax.add_patch(Arc((0, 0), 1.55, 1.55, theta1=100, theta2=150, color="k", lw=1.5))
    arrow(ax, (0.78 * np.cos(np.radians(100)), 0.78 * np.sin(np.radians(100))), (0.78 * np.cos(np.radians(70)), 0.78 * np.sin(np.radians(70))), "k", "Ω", (0.05, 0.08))
    arrow(ax, (0.0, 0.0), (0.55, 0.0), "k", "V (forward, +x)", (0.2, 0.1))
    # response axes of the liner point at the contact centre: 1 toward the axis, 2 against the travel
    p = (0.0, -0.72)
    arrow(ax, p, (p[0], p[1] + 0.33), BLUE, "1 radial\n(toward axis)", (-0.33, 0.0))
    arrow(ax, p, (p[0] + 0.33, p[1]), BLUE, "2 circumf.", (0.12, 0.09))
    ax.plot(*p, "o", color=BLUE, ms=5)
    ax.text(p[0] - 0.11, p[1] - 0.1, "⊗ 3", color=BLUE, fontsize=10, ha="center")
    # forces on the tire from the road, at the patch
    arrow(ax, (0.55, -flat - 0.24), (1.05, -flat - 0.24), RED, "Fx > 0 (driving,\nslip ratio > 0)", (0.1, -0.19))
    arrow(ax, (-0.45, -flat - 0.02), (-0.45, -flat + 0.33), RED, "Fz > 0", (0.0, 0.08))
    ax.set_title("side view from the R side (y, axis 3, into the page)", fontsize=10)
    ax.set_xlim(-1.6, 1.6)
    ax.set_ylim(-1.55, 1.25)


def rear_view(ax: plt.Axes) -> None:
    """Cross-section at the contact seen from behind: y (L) to the left, z up; the 7 liner positions."""
    s = np.linspace(0, 1, 60)
    # a schematic liner meridian from the rim (top) down the sidewall to the crown on the road
    side_y = 0.52 + 0.15 * np.sin(np.pi * s)
    side_z = 0.55 - 1.0 * s
    for sign in (-1, 1):
        ax.plot(sign * side_y, side_z, color="k", lw=2)
    ax.plot([-0.52, 0.52], [-0.45, -0.45], color="k", lw=2)
    ax.plot([-0.55, 0.55], [0.6, 0.6], color=GREY, lw=4)
    ax.text(0, 0.68, "rim (wheel axis above)", ha="center", color=GREY, fontsize=9)
    ax.axhline(-0.5, color="k", lw=1, xmin=0.12, xmax=0.88)
    ax.text(0.95, -0.5, "road", ha="left", va="center", fontsize=9, color=GREY)
    pts = {"rim_l": (-0.55, 0.45), "sidewall_l": (-0.67, 0.05), "shoulder_l": (-0.45, -0.45), "crown": (0.0, -0.45),
           "shoulder_r": (0.45, -0.45), "sidewall_r": (0.67, 0.05), "rim_r": (0.55, 0.45)}
    for name, (y, z) in pts.items():
        ax.plot(y, z, "o", color=BLUE, ms=6)
        if name == "crown":
            ax.text(0.0, -0.36, "crown", ha="center", va="bottom", fontsize=9)
        elif name.startswith("shoulder"):
            ax.text(y, z - 0.22, name, ha="center", va="top", fontsize=9)
        else:
            ax.text(y + (-0.1 if y < 0 else 0.1), z, name, ha="right" if y < 0 else "left", va="center", fontsize=9)
    arrow(ax, (0.0, -0.45), (0.0, -0.05), BLUE, "1 (toward axis)", (0.0, 0.08))
    arrow(ax, (0.0, -0.45), (-0.3, -0.45), BLUE, "", (0, 0))
    ax.text(-0.17, -0.56, "3 (+y, to L)", color=BLUE, fontsize=9, ha="center", va="top")
    arrow(ax, (0.35, -0.85), (-0.35, -0.85), RED, "Fy > 0 (slip angle > 0)", (0.0, -0.13))
    ax.text(-1.15, 0.9, "L side", fontsize=11, weight="bold")
    ax.text(0.8, 0.9, "R side", fontsize=11, weight="bold")
    ax.set_title("rear view, seen from behind (x, forward, into the page)", fontsize=10)
    ax.set_xlim(-1.2, 1.2)
    ax.set_ylim(-1.1, 1.05)


def top_view(ax: plt.Axes) -> None:
    """Seen from above: x forward (up), y left; positive slip angle and the force it gives."""
    alpha = np.radians(14)
    w, h = 0.22, 0.75
    corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h], [-w, -h]])
    ax.plot(corners[:, 0], corners[:, 1], color="k", lw=2)
    arrow(ax, (0, 0), (0, 1.05), "k", "heading (+x)", (-0.3, 0.12))
    v = (np.sin(alpha) * 1.05, np.cos(alpha) * 1.05)
    arrow(ax, (0, 0), v, GREEN, "travel V", (0.3, -0.05))
    ax.add_patch(Arc((0, 0), 1.2, 1.2, theta1=90 - np.degrees(alpha), theta2=90, color=GREEN, lw=1.5))
    ax.text(0.1, 0.66, "α > 0", color=GREEN, fontsize=10)
    arrow(ax, (0, -0.2), (-0.6, -0.2), RED, "Fy > 0\n(toward L)", (-0.05, -0.2))
    ax.text(-0.9, 0.9, "L", fontsize=12, weight="bold")
    ax.text(0.8, 0.9, "R", fontsize=12, weight="bold")
    ax.set_title("top view (heading up): slip angle", fontsize=10)
    ax.set_xlim(-1.1, 1.1)
    ax.set_ylim(-1.0, 1.35)


def main() -> None:
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.6), gridspec_kw={"width_ratios": [1.25, 1.1, 0.8]})
    side_view(axes[0])
    rear_view(axes[1])
    top_view(axes[2])
    for ax in axes:
        ax.set_aspect("equal")
        ax.axis("off")
    fig.suptitle("placement: angle τ, response axes 1 / 2 / 3 and force signs (forces on the tire from the road)", fontsize=11)
    fig.tight_layout()
    fig.savefig(OUT, dpi=100)
    print(f"wrote {OUT} ({OUT.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
