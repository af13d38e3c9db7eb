"""Inner-loop speed and accuracy: the old and the new default network, and peers on the same features.

Usage::

    python benchmarks/bench_evaluate.py [--n-train 200] [--n-sets 300] [--n-cold 20] [--repeats 2]
                                        [--workers 2] [--sweep] [--peers] [--samples 512]

Part 1, speed (always).  Data: the extended design with ``n_train / 0.8`` conditions
(one 80/20 split, so ``n_train`` training rows), MDRM selection with the paper's
GSA indices, sensor measurement on.  Sensor sets: random sets of 2–4 placements
(position × sensor type × axes × count 1–2) drawn from one seeded generator, all
distinct.  Phases:

* ``cold``: a fresh evaluator per set, so each evaluation measures its channels
  and extracts their features (what an evaluator without the feature cache costs);
* ``warm``: one evaluator whose channel features are cached, every set new (what
  the optuna search pays per new configuration; target >= 100/s).  Best of
  ``--repeats`` passes (result and fit caches cleared in between), because the
  2-core machine is shared;
* ``repeat``: sets already evaluated (the sampler repeating itself).

Rows: the baseline, the old default exactly as before (``RBFNetworkRegressor()`` =
newrb, spread 0.85, what an empty ``estimator`` meant, with BLAS not limited);
then with one BLAS thread (the evaluator's new ``blas_threads=1``): the old
default, newrb with ``spread="auto"`` (the old best, ``studies/default.yaml``), the
new default (``estimator.STUDY_DEFAULT``) and the same method with a nine-spread
LOO search; the new default with BLAS not limited; and the evaluator's own
overhead (a mean predictor).  Ratios are against the baseline in the same process.

Then, with ``--workers N`` (default 2, the machine's cores): the new default's
warm rate in one process and the aggregate of N forked processes sharing the
work, as ``placement.search.workers`` runs a search.

Part 2, ``--sweep``: the test MRE of one spread/ridge choice against another on
identical features (the first 100 warm sets' selected columns, three 80/20
splits), fitted directly; median, geometric mean and mean over fits, and ms per
fit + predict.

Part 3, ``--peers`` (takes minutes: the GP): accuracy and fit time on Model 3 and a
realistic five-placement set: the RBF settings of part 1 beside scikit-learn's
GaussianProcessRegressor with an anisotropic RBF kernel (one length scale per
feature, plus a constant and a white-noise term, no optimiser restarts) and
KernelRidge (RBF kernel, alpha and gamma by 5-fold grid search); inputs
standardised for the last two.  Ratios are against the new default.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.kernel_ridge import KernelRidge
from sklearn.model_selection import GridSearchCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from threadpoolctl import threadpool_limits

from placement.designs import extended_design
from placement.errors import PlacementWarning
from placement.estimator import STUDY_DEFAULT, RBFNetworkRegressor
from placement.paper import PAPER_MODELS
from placement.evaluate import Evaluator, EvaluatorSettings, feature_indices
from placement.names import POSITIONS
from placement.sensitivity import Uniform
from placement.sensors import Placement, SensorSet, default_catalog
from placement.tire import TireModel

PAPER_GSA_INPUTS = {"slip_ratio": Uniform(0.0, 0.10), "slip_angle_deg": Uniform(0.0, 8.0)}
REALISTIC = SensorSet(
    (
        Placement("sidewall_r", "accelerometer", (1, 3)),
        Placement("sidewall_l", "displacement", (3,)),
        Placement("crown", "displacement", (1, 2)),
        Placement("crown", "accelerometer", (1, 2)),
        Placement("shoulder_l", "strain_gauge", (2,)),
    )
)


class AnisotropicGP(BaseEstimator, RegressorMixin):
    """GaussianProcessRegressor with one RBF length scale per input (sized in ``fit``)."""

    def __init__(self, n_restarts_optimizer: int = 0, random_state: int = 0) -> None:
        self.n_restarts_optimizer = n_restarts_optimizer
        self.random_state = random_state

    def fit(self, X, y):
        d = np.asarray(X).shape[1]
        kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(d), (1e-2, 1e3)) + WhiteKernel(1e-3, (1e-8, 1e0))
        gp = GaussianProcessRegressor(
            kernel, normalize_y=True, n_restarts_optimizer=self.n_restarts_optimizer, random_state=self.random_state
        )
        self.model_ = make_pipeline(StandardScaler(), gp).fit(X, y)
        return self

    def predict(self, X):
        return self.model_.predict(X)


def kernel_ridge() -> BaseEstimator:
    grid = {"kernelridge__alpha": [1e-4, 1e-3, 1e-2, 1e-1], "kernelridge__gamma": [0.003, 0.01, 0.03, 0.1, 0.3]}
    return GridSearchCV(make_pipeline(StandardScaler(), KernelRidge(kernel="rbf")), grid, cv=5)


def random_sets(n: int, rng: np.random.Generator) -> list[SensorSet]:
    """``n`` distinct random sets of 2–4 placements."""
    catalog = default_catalog()
    axes_choices = [(1,), (2,), (3,), (1, 2), (1, 3), (2, 3), (1, 2, 3)]
    out: dict[str, SensorSet] = {}
    while len(out) < n:
        k = int(rng.integers(2, 5))
        slots = rng.choice(len(POSITIONS) * len(catalog), size=k, replace=False)
        placements = []
        for s in slots:
            pos, typ = POSITIONS[s // len(catalog)], catalog.names()[s % len(catalog)]
            axes = axes_choices[int(rng.integers(len(axes_choices)))]
            placements.append(Placement(pos, typ, axes, int(rng.integers(1, 3))))
        ss = SensorSet(tuple(placements))
        out.setdefault(ss.key, ss)
    return list(out.values())


OLD_DEFAULT = "old default: newrb spread 0.85"
HONEST_5 = "study: new default, 20 % validation block, 5-fold pool"
HONEST_3 = "new default, 20 % validation block, 3-fold pool"
HONEST_5_THREADS = "study: 5-fold pool, fits side by side in 2 threads (evaluation.threads)"
HONEST_5_REFIT = "5-fold pool, a network refitted per fold (fold_models: refit)"
HONEST_5_REFIT_THREADS = "5-fold pool, refitted per fold, 2 threads"
NEW_DEFAULT = "new default: exact, spread 16 x median, ridge auto"
NINE = tuple(float(f) for f in 2.0 ** (np.arange(2, 11) / 2))
SPEED_CONFIGS: dict[str, dict] = {
    OLD_DEFAULT: {"method": "newrb", "spread": 0.85},
    "old best: newrb spread auto (11 spreads)": {"method": "newrb", "spread": "auto"},
    NEW_DEFAULT: dict(STUDY_DEFAULT),
    "exact, 9-spread LOO, ridge auto": {**STUDY_DEFAULT, "spread_factors": NINE},
}
SWEEP_CONFIGS: dict[str, dict] = {
    "newrb spread 0.85 (paper)": {"method": "newrb", "spread": 0.85},
    "newrb spread auto": {"method": "newrb", "spread": "auto"},
    "exact spread auto, ridge 0": {"method": "exact", "spread": "auto"},
    **{f"exact, spread {f:g} x median, ridge auto": {**STUDY_DEFAULT, "spread_factors": (f,)} for f in (4.0, 8.0, 16.0, 32.0)},
    "exact, 9-spread LOO, ridge auto": {**STUDY_DEFAULT, "spread_factors": NINE},
}


class MeanRegressor(RegressorMixin, BaseEstimator):
    """Predicts the training mean: isolates the inner loop's own overhead from the fit."""

    def fit(self, X, y):
        self.mean_ = float(np.mean(y))
        return self

    def predict(self, X):
        return np.full(len(X), self.mean_)


def _forget(ev: Evaluator) -> None:
    """Drop cached results and fits (keep the channel features) so a pass can be timed again."""
    ev._results.clear()
    ev._scorer.fits.clear()
    ev._validation.validated.clear()
    ev._scorer.pool_models.clear()


def speed(signals, indices, n_sets: int, n_cold: int, repeats: int) -> list[tuple[str, str, int, float, float]]:
    """Rows (config, phase, evaluations, seconds, median MRE)."""
    catalog = default_catalog()
    sets = random_sets(n_sets + n_cold, np.random.default_rng(1))
    cold_sets, warm_sets = sets[:n_cold], sets[n_cold:]
    # The baseline is the old behaviour exactly: the old default network with BLAS not limited.
    configs: dict[str, tuple[EvaluatorSettings, BaseEstimator | None]] = {
        OLD_DEFAULT: (EvaluatorSettings(estimator=SPEED_CONFIGS[OLD_DEFAULT], blas_threads=None), None)
    }
    configs.update({k + ", 1 BLAS thread": (EvaluatorSettings(estimator=v), None) for k, v in SPEED_CONFIGS.items()})
    configs[NEW_DEFAULT + ", BLAS not limited"] = (EvaluatorSettings(blas_threads=None), None)
    # The honest evaluation the study runs: a validation block held out, the pool
    # scored by k-fold, every new set also refit on the pool and validated.
    configs[HONEST_5] = (EvaluatorSettings(validation_fraction=0.2, split="kfold", n_folds=5), None)
    configs[HONEST_5_THREADS] = (EvaluatorSettings(validation_fraction=0.2, split="kfold", n_folds=5, threads=2), None)
    configs[HONEST_5_REFIT] = (EvaluatorSettings(validation_fraction=0.2, split="kfold", n_folds=5, fold_models="refit"), None)
    configs[HONEST_5_REFIT_THREADS] = (
        EvaluatorSettings(validation_fraction=0.2, split="kfold", n_folds=5, fold_models="refit", threads=2),
        None,
    )
    configs[HONEST_3] = (EvaluatorSettings(validation_fraction=0.2, split="kfold", n_folds=3), None)
    configs["overhead only (mean predictor)"] = (EvaluatorSettings(), MeanRegressor())
    rows = []
    features = None
    for name, (settings, est) in configs.items():
        if name in (OLD_DEFAULT, NEW_DEFAULT + ", 1 BLAS thread"):
            t0 = time.perf_counter()
            for ss in cold_sets:
                Evaluator(signals, catalog, settings, indices=indices, estimator=est).evaluate(ss)
            rows.append((name, "cold (fresh evaluator)", n_cold, time.perf_counter() - t0, math.nan))
        ev = Evaluator(signals, catalog, settings, indices=indices, estimator=est)
        if settings.validation_fraction > 0:  # the validation block's noise is its own: extract anew
            for ss in warm_sets:
                ev.feature_table(ss)
        elif features is None:
            for ss in warm_sets:  # channel features cached, as in a long study
                ev.feature_table(ss)
            features = (ev._measured.passages, ev._measured.blocks)
        else:  # the same measured features (same seed), shared rather than extracted again
            ev._measured.passages, ev._measured.blocks = features
        best = math.inf
        for _ in range(repeats):
            _forget(ev)
            t0 = time.perf_counter()
            mre = [ev.evaluate(ss).metrics["mre"] for ss in warm_sets]
            best = min(best, time.perf_counter() - t0)
        rows.append((name, "warm (new sets)", len(warm_sets), best, float(np.nanmedian(mre))))
        if name in (OLD_DEFAULT, NEW_DEFAULT + ", 1 BLAS thread"):
            t0 = time.perf_counter()
            for ss in warm_sets:
                assert ev.evaluate(ss).cached
            rows.append((name, "repeat (cached sets)", len(warm_sets), time.perf_counter() - t0, float(np.nanmedian(mre))))
    return rows


_FORKED: dict = {}


def _warm_share(bounds: tuple[int, int]) -> int:
    """One forked worker: evaluate its share of the warm sets (features inherited from the parent)."""
    ev, sets = _FORKED["ev"], _FORKED["sets"]
    for ss in sets[bounds[0] : bounds[1]]:
        ev.evaluate(ss)
    return bounds[1] - bounds[0]


def parallel(signals, indices, n_sets: int, n_cold: int, workers: int) -> tuple[float, float]:
    """Aggregate warm evaluations/s of the new default: 1 process, then ``workers`` forked processes."""
    import multiprocessing as mp

    sets = random_sets(n_sets + n_cold, np.random.default_rng(1))[n_cold:]
    ev = Evaluator(signals, default_catalog(), EvaluatorSettings(), indices=indices)
    for ss in sets:
        ev.feature_table(ss)
    _FORKED.update(ev=ev, sets=sets)
    t0 = time.perf_counter()
    _warm_share((0, len(sets)))
    one = len(sets) / (time.perf_counter() - t0)
    _forget(ev)
    cut = np.linspace(0, len(sets), workers + 1).astype(int)
    with mp.get_context("fork").Pool(workers) as pool:
        pool.map(_warm_share, [(0, 1)] * workers)  # start-up outside the timing
        t0 = time.perf_counter()
        done = sum(pool.map(_warm_share, list(zip(cut[:-1], cut[1:]))))
        many = done / (time.perf_counter() - t0)
    return one, many


def sweep(signals, indices, sets: list[SensorSet]) -> tuple[list[tuple[str, float, float, float, float]], int]:
    """Rows (config, median, geometric-mean and mean MRE %, ms per fit + predict) on identical features."""
    from placement.metrics import force_metrics

    settings = EvaluatorSettings(n_repeats=3)
    ev = Evaluator(signals, default_catalog(), settings, indices=indices, estimator=MeanRegressor())
    problems = []
    for ss in sets:
        r = ev.evaluate(ss)
        table = ev.feature_table(ss)
        for t in settings.targets:
            if not r.features[t]:
                continue
            X = table[list(r.features[t])].to_numpy(dtype=float)
            y = signals.forces[t].to_numpy(dtype=float)
            problems.extend((X[tr], y[tr], X[te], y[te]) for tr, te in ev.splits)
    rows = []
    with threadpool_limits(limits=1, user_api="blas"):
        for name, params in SWEEP_CONFIGS.items():
            mre, seconds = [], 0.0
            for Xtr, ytr, Xte, yte in problems:
                t0 = time.perf_counter()
                pred = RBFNetworkRegressor(**params).fit(Xtr, ytr).predict(Xte)
                seconds += time.perf_counter() - t0
                mre.append(float(force_metrics(yte, pred, reference=ytr, threshold=settings.mre_threshold)["mre"]))
            m = np.asarray(mre)
            m = m[np.isfinite(m)]
            rows.append((name, float(np.median(m)), float(np.exp(np.mean(np.log(m)))), float(np.mean(m)), 1e3 * seconds / len(problems)))
    return rows, len(problems)


def accuracy(signals, indices, settings) -> list[dict]:
    catalog = default_catalog()
    candidates = {
        **{f"RBF {k}": RBFNetworkRegressor(**v) for k, v in SPEED_CONFIGS.items()},
        "GP anisotropic RBF": AnisotropicGP(),
        "KernelRidge rbf (grid CV)": kernel_ridge(),
    }
    rows = []
    for set_name, ss in (("Model 3", PAPER_MODELS["Model 3"]), ("5-placement set", REALISTIC)):
        for est_name, est in candidates.items():
            ev = Evaluator(signals, catalog, settings, indices=indices, estimator=clone(est))
            ev.feature_table(ss)  # features outside the timing
            r = ev.evaluate(ss)
            n_fits = len(settings.targets) * len(ev.splits)
            rows.append(
                {
                    "set": set_name,
                    "estimator": est_name,
                    "mre_Fx": r.metrics["mre_Fx"],
                    "mre_Fy": r.metrics["mre_Fy"],
                    "nrmse_Fx": r.metrics["nrmse_Fx"],
                    "nrmse_Fy": r.metrics["nrmse_Fy"],
                    "fit_s": r.timings["fit"] / n_fits,
                    "features": f"{int(r.metrics['n_features_Fx'])}/{int(r.metrics['n_features_Fy'])}",
                }
            )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-train", type=int, default=200)
    parser.add_argument("--n-sets", type=int, default=300)
    parser.add_argument("--n-cold", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=2, help="warm passes per row; the fastest is reported")
    parser.add_argument("--samples", type=int, default=512)
    parser.add_argument("--workers", type=int, default=2, help="processes for the aggregate rate (1: skip)")
    parser.add_argument("--sweep", action="store_true", help="part 2: spread/ridge choices on identical features")
    parser.add_argument("--peers", action="store_true", help="part 3: GP and KernelRidge beside the RBF (minutes)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore", PlacementWarning)
    warnings.simplefilter("ignore", ConvergenceWarning)  # GP length scales at their bounds: irrelevant features
    warnings.simplefilter("ignore", RuntimeWarning)
    n = int(round(args.n_train / 0.8))
    model = TireModel()
    t0 = time.perf_counter()
    signals = model.simulate(extended_design(n, seed=0), n_samples=args.samples)
    indices = feature_indices(model, PAPER_GSA_INPUTS, n_samples=args.samples)
    setup = time.perf_counter() - t0
    print(f"# inner loop: extended design, {n} conditions ({n - round(0.2 * n)} train), {args.samples} samples/rev, "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at start; setup (simulate + indices) {setup:.1f} s\n")
    print("| estimator | phase | evaluations | seconds | per second | ms each | ratio vs old default | median MRE % |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    res = speed(signals, indices, args.n_sets, args.n_cold, args.repeats)
    base = {phase: count / secs for name, phase, count, secs, _ in res if name == OLD_DEFAULT}
    for name, phase, count, secs, mre in res:
        rate = count / secs
        ratio = rate / base.get(phase, base["warm (new sets)"])
        print(f"| {name} | {phase} | {count} | {secs:.3f} | {rate:.1f} | {1e3 / rate:.2f} | {ratio:.2f} | {mre:.2f} |")
    print("\n(target: >= 100 evaluations/s for new sets at 200 training samples, one split; "
          f"load average {os.getloadavg()[0]:.2f} at the end)\n")

    if args.workers > 1:
        one, many = parallel(signals, indices, args.n_sets, args.n_cold, args.workers)
        print(f"# new default, warm, {args.workers} forked processes (one BLAS thread each) on the same sets: "
              f"{many:.1f} evaluations/s aggregate against {one:.1f}/s in one process ({many / one:.2f}x)\n")

    if args.sweep:
        sets = random_sets(args.n_sets + args.n_cold, np.random.default_rng(1))[args.n_cold:][:100]
        rows, n_fits = sweep(signals, indices, sets)
        print(f"# spread and ridge on identical features: {n_fits} fits ({len(sets)} warm sets x targets x 3 splits), "
              "one BLAS thread\n")
        print("| network | median MRE % | geo-mean MRE % | mean MRE % | ms per fit + predict |")
        print("|---|---:|---:|---:|---:|")
        for name, med, geo, mean, ms in rows:
            print(f"| {name} | {med:.2f} | {geo:.2f} | {mean:.2f} | {ms:.2f} |")
        print()

    if args.peers:
        # Every estimator, the RBF network too, is fitted on the split's training rows alone
        # (the peers have no closed-form folds), so the comparison is like for like.
        settings = EvaluatorSettings(n_repeats=1, fold_models="refit")
        print("# accuracy and fit time on the same features (one 80/20 split, measured signals, MDRM selection)\n")
        rows = accuracy(signals, indices, settings)
        print("| set | estimator | MRE Fx % | MRE Fy % | NRMSE Fx % | NRMSE Fy % | features Fx/Fy | fit ms | fit time ratio |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
        for set_name in dict.fromkeys(r["set"] for r in rows):
            group = [r for r in rows if r["set"] == set_name]
            ref = next(r for r in group if r["estimator"] == f"RBF {NEW_DEFAULT}")["fit_s"]  # noqa: B023
            for r in group:
                print(
                    f"| {set_name} | {r['estimator']} | {r['mre_Fx']:.2f} | {r['mre_Fy']:.2f} | {r['nrmse_Fx']:.2f} | "
                    f"{r['nrmse_Fy']:.2f} | {r['features']} | {1e3 * r['fit_s']:.1f} | {r['fit_s'] / ref:.1f} |"
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
