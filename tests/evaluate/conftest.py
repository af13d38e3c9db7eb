"""Fixtures of the inner loop's tests: a small paper design simulated once per module.

40 conditions, 256 samples per revolution; the project's own modules are imported
plainly, so a missing one is a failure, never a skip.
"""

from __future__ import annotations

import pytest

from placement import features, tire
from placement.data import Signals
from placement.designs import paper_design

from ._common import N_SAMPLES

@pytest.fixture(scope="module")
def signals() -> Signals:
    return tire.TireModel().simulate(paper_design(40), n_samples=N_SAMPLES)


@pytest.fixture(scope="module")
def clean_names(signals: Signals) -> dict[tuple[str, str], tuple[str, ...]]:
    out = {}
    for p, r in [("sidewall_r", "A1"), ("sidewall_r", "A3"), ("sidewall_l", "U3"), ("crown", "U2")]:
        names, _, _ = features.extract_channel(
            signals.sel(p, r), position=p, response=r, angle=signals.angle, derived=signals.derived, warn=False
        )
        out[(p, r)] = tuple(names)
    return out
