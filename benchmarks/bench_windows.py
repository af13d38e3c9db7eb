"""What the oracle contact length was worth: test MRE under windows = oracle / estimated / rated.

Data: the embedded tire model on the extended design
(``make_design("extended", n=256, seed=0)``, 512 samples per revolution), sensor
measurement on (noise, range, rate), the inner loop of ``studies/default.yaml``
(``pipeline.build_evaluator``: study-default RBF network, MDRM selection at 0.6 on
the six-input Gauss design with Fx driven by slip ratio, load and friction, Fy by
slip angle, load and friction) except that the holdout split is repeated
``--repeats`` times (the study uses one) so that the comparison is less noisy.  The
MDRM indices are computed with the same ``windows`` as the features they select.

Prints two tables:

1. the contact-length estimate of ``windows="estimated"`` (``window_half_len``) on
   measured curves, per response that carries a cue and per position: correlation
   with the true 2a, median ratio estimate / true, and the share of conditions that
   fell back to the rated windows (``rated_window``);
2. test MRE (%) of the paper's three models and of one left-sidewall strain gauge
   (LE2) per windows mode, and each mode's ratio to the oracle.

Run:  python benchmarks/bench_windows.py [--repeats 5] [--n 256]   (about a minute)
"""

from __future__ import annotations

import argparse
import dataclasses
import time
import warnings
from pathlib import Path

import numpy as np

from placement.config import load_config
from placement.designs import make_design
from placement.errors import PlacementWarning
from placement.paper import PAPER_MODELS
from placement.evaluate import Evaluator, feature_indices
from placement.features import LENGTH_CUES, WINDOW_MODES
from placement.names import POSITIONS, RATED_CONTACT_HALF_LENGTH_M
from placement.pipeline import build_evaluator
from placement.sensitivity import design, simulate_design
from placement.sensors import SensorSet
from placement.tire import TireModel

STUDY = Path(__file__).resolve().parents[1] / "studies" / "default.yaml"
SETS: dict[str, SensorSet] = {**PAPER_MODELS, "sidewall_l LE2": SensorSet.from_responses({"sidewall_l": ["LE2"]})}


def estimate_table(evaluator: Evaluator, two_a_mm: np.ndarray) -> None:
    """Table 1: the per-curve contact-length estimate against the true length."""
    print("contact-length estimate (windows='estimated', measured curves, one sensor) against the true 2a")
    print(f"{'response':8s} " + " ".join(f"{p:>17s}" for p in POSITIONS))
    print(f"{'':8s} " + " ".join(f"{'corr ratio fb%':>17s}" for _ in POSITIONS))
    for response in LENGTH_CUES:
        cells = []
        for position in POSITIONS:
            table = evaluator.feature_table(SensorSet.from_responses({position: [response]}))
            est = 2.0 * table[f"{position}.{response}.window_half_len"].to_numpy()
            rated = est == 2e3 * RATED_CONTACT_HALF_LENGTH_M  # a fallback: exactly the rated length
            corr = np.corrcoef(est, two_a_mm)[0, 1] if np.ptp(est) > 0 else np.nan
            cells.append(f"{corr:5.2f} {np.median(est / two_a_mm):5.2f} {100 * rated.mean():4.0f}")
        print(f"{response:8s} " + " ".join(f"{c:>17s}" for c in cells))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=256, help="conditions of the extended design")
    parser.add_argument("--repeats", type=int, default=5, help="repeated 80/20 holdout splits")
    args = parser.parse_args()
    warnings.simplefilter("ignore", PlacementWarning)
    t0 = time.perf_counter()
    config = load_config(STUDY, check_data=False)
    model = TireModel()
    signals = model.simulate(make_design("extended", n=args.n, seed=0), n_samples=512)
    runs = simulate_design(design(config.distributions(), n_nodes=config.sensitivity.n_nodes), model, n_samples=512)
    two_a_mm = 2e3 * signals.derived["contact_half_length_m"].to_numpy()
    # What the oracle leaks: how closely the true contact length follows the load.
    corr_fz = float(np.corrcoef(two_a_mm, signals.forces["Fz"].to_numpy(dtype=float))[0, 1])
    print(f"# extended design, {len(signals)} conditions, true 2a {two_a_mm.min():.0f}-{two_a_mm.max():.0f} mm "
          f"(correlation with Fz {corr_fz:.2f}); "
          f"studies/default.yaml inner loop, {args.repeats} holdout splits; setup {time.perf_counter() - t0:.1f} s\n")

    results: dict[str, dict[str, dict[str, float]]] = {}
    for mode in ("oracle", "estimated", "rated"):
        t = time.perf_counter()
        indices = feature_indices(None, config.distributions(), n_nodes=config.sensitivity.n_nodes, signals=runs, windows=mode)
        base = build_evaluator(config, signals, indices)
        settings = dataclasses.replace(base.settings, windows=mode, n_repeats=args.repeats)
        evaluator = Evaluator(signals, base.catalog, settings, indices=indices)
        results[mode] = {name: evaluator.evaluate(s).metrics for name, s in SETS.items()}
        if mode == "estimated":
            estimate_table(evaluator, two_a_mm)
        print(f"# windows={mode}: {time.perf_counter() - t:.1f} s")

    print("\ntest MRE %, Fx / Fy (mean of the two), measured curves, MDRM selection")
    print(f"| set | " + " | ".join(f"{m} Fx / Fy" for m in WINDOW_MODES if m in results) + " | mean MRE estimated / oracle | rated / oracle |")
    print("|---|" + "---:|" * (len(results) + 2))
    for name in SETS:
        cells = [f"{results[m][name]['mre_Fx']:.2f} / {results[m][name]['mre_Fy']:.2f}" for m in WINDOW_MODES]
        ratio = [results[m][name]["mre"] / results["oracle"][name]["mre"] for m in ("estimated", "rated")]
        print(f"| {name} | " + " | ".join(cells) + f" | {ratio[0]:.2f} | {ratio[1]:.2f} |")


if __name__ == "__main__":
    main()
