"""Tests of placement.report.sensitivity: sensitivity.csv round trip and the heatmap figure."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from placement.data import Signals
from placement.errors import DataError, SensitivityWarning
from placement.names import CONDITION_COLUMNS, POSITIONS, RESPONSES
from placement.report import plot_sensitivity, read_sensitivity_csv, write_sensitivity_csv
from placement.report.sensitivity import SENSITIVITY_COLUMNS
from placement.sensitivity import sensitivity_map


def _model(conditions: pd.DataFrame) -> Signals:
    """Channels (1 + b_p κ)(1 + c_r α)·(2 + cos τ): known, position/response-dependent indices."""
    c = conditions.reset_index(drop=True)
    n, K = len(c), 256
    tau = np.linspace(-np.pi, np.pi, K, endpoint=False)
    kappa = c["slip_ratio"].to_numpy()[:, None, None, None]
    alpha = c["slip_angle_deg"].to_numpy()[:, None, None, None]
    b = np.linspace(0.0, 30.0, len(POSITIONS))[None, :, None, None]
    g = np.linspace(0.0, 0.3, len(RESPONSES))[None, None, :, None]
    values = (1 + b * kappa) * (1 + g * alpha) * (2 + np.cos(tau))[None, None, None, :]
    values[:, POSITIONS.index("crown"), RESPONSES.index("A2")] = 0.0  # undefined cells
    derived = pd.DataFrame(
        {
            "contact_half_length_m": np.full(n, 0.074),
            "deflection_m": np.full(n, 0.025),
            "spin_rad_s": np.full(n, 65.0),
            "rolling_radius_m": np.full(n, 0.308),
            "liner_radius_m": np.full(n, 0.3035),
        }
    )
    forces = pd.DataFrame({"Fx": np.zeros(n), "Fy": np.zeros(n), "Fz": c["load_N"].to_numpy()})
    return Signals(values=values, angle=tau, conditions=c[list(CONDITION_COLUMNS)], forces=forces, derived=derived)


@pytest.fixture(scope="module")
def smap():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SensitivityWarning)
        return sensitivity_map(_model)


def test_csv_round_trip_is_atomic_and_complete(smap, tmp_path: Path) -> None:
    path = write_sensitivity_csv(smap, tmp_path / "out" / "sensitivity.csv")
    assert path.is_file()
    assert [p.name for p in path.parent.iterdir()] == ["sensitivity.csv"]  # no temporary left behind
    back = read_sensitivity_csv(path)
    assert list(back.columns) == list(SENSITIVITY_COLUMNS)
    assert len(back) == 189 * 2
    ref = smap.to_frame()
    np.testing.assert_allclose(back["S"], ref["S"], rtol=1e-9, equal_nan=True)
    assert (back["class"] == ref["class"]).all()
    # The rim_l row has b = 0: no slip-ratio effect at all, hence S = 0 for slip ratio.
    rim = back[(back["position"] == "rim_l") & (back["input"] == "slip_ratio") & (back["response"] == "U1")]
    np.testing.assert_allclose(rim["S"], 0.0, atol=1e-12)
    assert set(back.loc[(back["position"] == "crown") & (back["response"] == "A2"), "class"]) == {"undefined"}


def test_csv_errors(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="missing columns"):
        write_sensitivity_csv(pd.DataFrame({"S": [0.5]}), tmp_path / "x.csv")
    with pytest.raises(DataError, match="no such"):
        read_sensitivity_csv(tmp_path / "absent.csv")


def test_heatmap_writes_png_with_one_panel_per_input_and_response(smap, tmp_path: Path) -> None:
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    path = plot_sensitivity(smap, tmp_path / "fig" / "sensitivity.png")
    assert path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(plt.get_fignums()) == before  # figure closed
    from PIL import Image

    with Image.open(path) as img:
        w, h = img.size
    assert w > h  # 9 responses across, 2 inputs down
    sub = plot_sensitivity(read_sensitivity_csv(write_sensitivity_csv(smap, tmp_path / "s.csv")), tmp_path / "sub.png",
                           value="S_additive", inputs=["slip_angle_deg"], responses=["A1", "U3"])
    assert sub.is_file()
    with pytest.raises(DataError, match="not in the table"):
        plot_sensitivity(smap, tmp_path / "bad.png", inputs=["load_N"])


def test_heatmap_legend_explains_grey_cells_outlines_and_sub_areas(smap) -> None:
    import matplotlib.pyplot as plt

    from placement.report.sensitivity import LEGEND_TEXTS, sensitivity_figure

    fig = sensitivity_figure(smap, inputs=["slip_ratio"])
    try:
        assert len(fig.legends) == 1
        texts = [t.get_text() for t in fig.legends[0].get_texts()]
        assert texts == list(LEGEND_TEXTS)
        assert any(t.startswith("grey: undefined (NaN)") for t in texts)
        assert {"A: entry to the contact patch", "B: contact patch", "C: exit from the contact patch"} <= set(texts)
        # the grey handle is the colour of the undefined (crown A2) cells
        grey = fig.legends[0].legend_handles[0].get_facecolor()
        assert np.allclose(grey[:3], [0xD9 / 255] * 3)
        # the legend sits below every panel, not on top of one
        fig.canvas.draw()
        legend_box = fig.legends[0].get_window_extent()
        assert all(legend_box.y1 <= ax.get_window_extent().y0 for ax in fig.axes[:-1])
    finally:
        plt.close(fig)
