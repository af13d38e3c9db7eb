"""Reports: CSV tables and seaborn figures.

One submodule per kind of output; the public names are re-exported here lazily
(importing matplotlib costs ~0.5 s, and the inner loop never needs it).

To add a public name, add it to ``_EXPORTS`` as ``name: submodule``.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {
    # signals.py: the paper's Figures 9-12 redrawn from the model
    "plot_signals": "signals",
    "signal_figure": "signals",
    "select_sweep": "signals",
    # sensitivity.py: sensitivity.csv and the heatmaps of the paper's Figures 7-8
    "write_sensitivity_csv": "sensitivity",
    "read_sensitivity_csv": "sensitivity",
    "plot_sensitivity": "sensitivity",
    "sensitivity_figure": "sensitivity",
    # tables.py, figures.py, summary.py: the study runner's reports
    "trials_frame": "tables",
    "pareto_frame": "tables",
    "baselines_frame": "tables",
    "non_dominated": "tables",
    "mark_dominance": "tables",
    "remark_dominance": "tables",
    "order_columns": "tables",
    "features_frame": "tables",
    "short_names": "tables",
    "has_validation": "tables",
    "plot_pareto": "figures",
    "plot_position_type_frequency": "figures",
    "pareto_figure": "figures",
    "place_labels": "figures",
    "summary_markdown": "summary",
    # writer.py: every report file of a study in one call
    "write_reports": "writer",
    "ReportInput": "writer",
    "front_text": "summary",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'placement.report' has no attribute {name!r}") from None
    return getattr(importlib.import_module(f".{module}", __name__), name)


def __dir__() -> list[str]:
    return __all__
