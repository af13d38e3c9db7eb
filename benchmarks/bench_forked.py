"""Work shared out among forked processes: the features ahead of the search and the tire variants.

    python benchmarks/bench_forked.py [--study studies/default.yaml] [--processes 2] [--repeats 2]

Two stages of a study that the pipeline runs in ``--processes`` forked processes
(``placement.fitting.can_fork``), each timed against the same work in one process,
in this process, alternately, best of ``--repeats`` (the machine may be shared:
read the ratios):

``features ahead``
    ``Evaluator.extract_passages`` over every channel the study's search space can
    reach (``SearchSpace.channels``): each noisy passage measured and extracted, on a
    fresh evaluator each time.
``tire variants``
    ``robustness.transfer`` of the study's baselines and ten single-sensor sets of
    its space on ``robustness.variants`` tire variants, on an evaluator whose sets
    are evaluated already (as after the search).

Both must give the same numbers in one process and in several (asserted here too).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> None:
    from placement import pipeline, search
    from placement import robustness as rb
    from placement.config import load_config
    from placement.evaluate import feature_indices
    from placement.fitting import can_fork
    from placement.seeds import study_seeds
    from placement.sensors import Placement, SensorSet

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=str(ROOT / "studies" / "default.yaml"))
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    if not can_fork():
        sys.exit("bench_forked: this platform cannot fork; both stages run in one process there")

    config = load_config(args.study)
    warnings.simplefilter("ignore")
    signals, _ = pipeline.load_data(config)
    runs, _ = pipeline.sensitivity_runs(config)
    indices = feature_indices(None, config.distributions(), n_nodes=config.sensitivity.n_nodes, signals=runs, windows=config.features.windows)
    space = search.SearchSpace.from_config(config.space)
    catalog = config.catalog()
    reach = space.channels(catalog)

    def ahead(processes: int) -> tuple[float, dict]:
        ev = pipeline.build_evaluator(config, signals, indices)
        t = time.perf_counter()
        ev.extract_passages(reach, processes=processes)
        return time.perf_counter() - t, ev._measured.passages  # noqa: SLF001 - the benchmark checks them

    ev = pipeline.build_evaluator(config, signals, indices)
    ev.extract_passages(reach, processes=args.processes)
    sets = list(config.baseline_sets().values())
    sets += [SensorSet((Placement(p, t, tuple(int(a) for a in space.axes[t][0]), 1),)) for p, t in space.cells[:10]]
    for s in sets:
        ev.evaluate(s)
    variants = rb.draw_variants(config.robustness.tolerances(), max(2, int(config.robustness.variants)), study_seeds(config.seed)["tire_variants"])

    def variants_pass(processes: int) -> tuple[float, dict]:
        t = time.perf_counter()
        out = rb.transfer(ev, sets, variants, processes=processes)
        return time.perf_counter() - t, out

    print(f"study {Path(args.study).name}: {len(reach)} channels, {len(sets)} sets, {len(variants)} variants, {args.processes} processes")
    print(f"{'stage':<16}{'1 process s':>14}{f'{args.processes} processes s':>16}{'ratio':>8}")
    for name, fn in (("features ahead", ahead), ("tire variants", variants_pass)):
        one, many = [], []
        for _ in range(args.repeats):
            t1, r1 = fn(1)
            tn, rn = fn(args.processes)
            one.append(t1)
            many.append(tn)
        if name == "features ahead":
            import numpy as np

            assert r1.keys() == rn.keys() and all(np.array_equal(r1[k].values, rn[k].values, equal_nan=True) for k in r1)
        else:
            assert r1 == rn
        print(f"{name:<16}{min(one):>14.2f}{min(many):>16.2f}{min(many) / min(one):>8.2f}")


if __name__ == "__main__":
    main()
