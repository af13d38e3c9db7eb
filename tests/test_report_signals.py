"""Smoke and content tests of ``placement.report.plot_signals`` (the paper's Figures 9–12)."""

from __future__ import annotations

import numpy as np
import pytest

from placement.errors import ConfigError, DataError
from placement.report import plot_signals
from placement.tire import TireModel


def _pixels(path):
    import matplotlib.image as mpimg

    return mpimg.imread(path)


def test_plot_signals_writes_four_nonempty_figures(tmp_path):
    paths = plot_signals(TireModel(), out_dir=tmp_path / "figs", n_curves=3, n_samples=256, dpi=60)
    assert [p.name[:5] for p in paths] == ["fig09", "fig10", "fig11", "fig12"]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 10_000
        image = _pixels(p)
        assert image.ndim == 3 and image.shape[0] > 150 and image.shape[1] > 250
        # Curves, labels and a colour bar: far from a blank canvas.
        assert image[..., :3].std() > 0.05
        colourful = np.ptp(image[..., :3], axis=-1) > 0.2
        assert colourful.mean() > 0.005, p.name


def test_plot_signals_from_signals_and_with_a_file_stem(tmp_path):
    model = TireModel()
    signals = model.simulate(
        {"slip_ratio": [0.0, 0.05, 0.1, 0.0, 0.0], "slip_angle_deg": [0.0, 0.0, 0.0, 4.0, 8.0]}, n_samples=128
    )
    paths = plot_signals(signals, path=tmp_path / "run", figures=["fig11", "fig12"], dpi=50)
    assert [p.name for p in paths] == ["run_fig11_sidewall_r_A3_slip_angle.png", "run_fig12_sidewall_l_U3_slip_angle.png"]
    assert all(p.stat().st_size > 5_000 for p in paths)


def test_plot_signals_reports_bad_calls(tmp_path):
    with pytest.raises(ConfigError, match="exactly one of out_dir"):
        plot_signals(TireModel())
    with pytest.raises(ConfigError, match="unknown figure 'fig99'"):
        plot_signals(TireModel(), out_dir=tmp_path, figures=["fig99"])
    only_cornering = TireModel().simulate({"slip_ratio": 0.02, "slip_angle_deg": 3.0}, n_samples=64)
    with pytest.raises(DataError, match="fewer than 2 distinct slip_ratio values"):
        plot_signals(only_cornering, out_dir=tmp_path, figures=["fig09"])


def _figure_texts(fig):
    ax = fig.axes[0]
    legend = ax.get_legend()
    return ax.get_title(), [t.get_text() for t in legend.get_texts()] if legend else []


def test_pure_sweep_title_legend_and_visible_palest_curve():
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgb

    from placement.report.signals import EDGE_LABEL, signal_figure

    signals = TireModel().simulate({"slip_ratio": [0.0, 0.05, 0.1, 0.0, 0.0], "slip_angle_deg": [0.0, 0.0, 0.0, 4.0, 8.0]}, n_samples=128)
    fig = signal_figure(signals, "fig09")
    try:
        title, legend = _figure_texts(fig)
        assert "slip angle = 0°, rated load / pressure / speed / friction" in title
        assert legend == [EDGE_LABEL]
        curves = [line for line in fig.axes[0].lines if line.get_linestyle() == "-"]
        assert len(curves) == 3
        # the palest curve (slip ratio 0) is far from the white background
        palest = max(curves, key=lambda line: sum(to_rgb(line.get_color())))
        assert sum(to_rgb(palest.get_color())) / 3 < 0.8
    finally:
        plt.close(fig)


def test_combined_slip_data_draw_the_nearest_sweep_and_say_so(tmp_path):
    import matplotlib.pyplot as plt

    from placement.report.signals import select_sweep, signal_figure

    kappa = np.tile([0.0, 0.03, 0.06, 0.1], 3)
    alpha = np.repeat([1.0, 2.0, 4.0], 4)
    load = np.where(alpha == 1.0, 4000.0, 5000.0)
    signals = TireModel().simulate({"slip_ratio": kappa, "slip_angle_deg": alpha, "load_N": load}, n_samples=128)
    rows, held = select_sweep(signals.conditions, "slip_ratio", "slip_angle_deg")
    assert list(signals.conditions["slip_angle_deg"].to_numpy()[rows]) == [1.0] * 4
    assert list(signals.conditions["slip_ratio"].to_numpy()[rows]) == [0.0, 0.03, 0.06, 0.1]
    assert held.startswith("nearest to a pure sweep: slip angle 1°, load 4,000 N")
    fig = signal_figure(signals, "fig11")  # slip-angle sweep: slip ratio held at 0, three angles
    try:
        title, _ = _figure_texts(fig)
        assert "nearest to a pure sweep" in title and "slip ratio = 0" in title and "load 4,000–5,000 N" in title
    finally:
        plt.close(fig)
    # the whole set is drawn, where it used to be skipped
    assert len(plot_signals(signals, out_dir=tmp_path, dpi=50)) == 4
