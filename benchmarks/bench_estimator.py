"""Fit / predict speed of RBFNetworkRegressor, per method, against baselines in the same process.

Baselines, measured here on the same data:

* ``Ridge`` — ``sklearn.linear_model.Ridge(alpha=1e-8)`` fitted on the full Q × Q
  Gaussian design matrix (the linear solve the inner loop could not do with less);
* ``naive newrb`` — a direct transcription of MATLAB's ``designrb`` (explicit
  orthogonalisation of every candidate column and a least-squares refit per step),
  to show what the incremental implementation saves;
* ``validate_data`` — the inner loop's call (the study default's ``fit_folds`` with
  5 folds, then ``predict``) with every input through scikit-learn's
  ``validate_data``, against the same call on plain float64 arrays, which skips
  it; the two alternate, each going first in every other pair, and the ratio is
  the median of the pairs.

Data: Q training samples × 30 features uniform on [-1, 1] (the inner loop's size:
80–200 samples, 10–60 selected features), a smooth target in 3 of the features,
20 test samples.  Times are the minimum (and median) over repeats, because the
machine is shared; the ratio column is ``fit time / Ridge fit time``.

BLAS is limited to ``--threads`` threads (default 1, as in one search worker per
core; it also keeps the numbers stable on a shared 2-core machine).

Run:  python benchmarks/bench_estimator.py [--repeats 15] [--sizes 80 200] [--features 30] [--threads 1]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np
from sklearn.linear_model import Ridge
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import placement.estimator as estimator_module  # noqa: E402
from placement.estimator import STUDY_DEFAULT, RBFNetworkRegressor, gaussian_basis, minmax_scaling  # noqa: E402


def _times(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    fn()  # warm-up (imports, BLAS threads)
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out), statistics.median(out)


def naive_designrb(p: np.ndarray, t: np.ndarray, goal: float, spread: float, mn: int) -> list[int]:
    """MATLAB designrb, transcribed without the incremental tricks (one lstsq refit per step)."""
    q = p.shape[0]
    b = math.sqrt(math.log(2.0)) / spread
    d2 = ((p[:, None, :] - p[None, :, :]) ** 2).sum(-1)
    P = np.exp(-d2 * b * b)
    full = P.copy()
    dd = (t * t).sum(0)
    left = list(range(q))
    used: list[int] = []
    W = np.empty((q, 0))
    for k in range(min(mn, q)):
        if k:
            wj = W[:, -1]
            P = P - np.outer(wj, wj @ P / (wj @ wj))
        PP = (P * P).sum(0)
        with np.errstate(divide="ignore", invalid="ignore"):
            e = ((P.T @ t).T ** 2) / (dd[:, None] * PP[None, :])
        e[np.isnan(e)] = 0.0
        pick = int(np.argmax((e**2).sum(0)))
        W = np.hstack([W, P[:, [pick]]])
        P = np.delete(P, pick, axis=1)
        used.append(left.pop(pick))
        A = np.hstack([full[:, used], np.ones((q, 1))])
        x, *_ = np.linalg.lstsq(A, t, rcond=None)
        mse = float(np.mean((t - A @ x) ** 2))
        if k >= 1 and mse < goal:
            break
    return used


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--sizes", type=int, nargs="+", default=[80, 200])
    parser.add_argument("--features", type=int, default=30)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args(argv)
    with threadpool_limits(limits=args.threads, user_api="blas"):
        return _run(args)


def _run(args: argparse.Namespace) -> int:

    rng = np.random.default_rng(2026)
    configs: list[tuple[str, dict]] = [
        ("newrb spread=0.85", {}),
        ("newrb spread=auto", {"spread": "auto"}),
        ("newrb spread=2.5 ridge=1e-3", {"spread": 2.5, "ridge": 1e-3}),
        ("ols spread=0.85", {"method": "ols"}),
        ("ols spread=auto", {"method": "ols", "spread": "auto"}),
        ("exact spread=0.85", {"method": "exact"}),
        ("exact spread=auto", {"method": "exact", "spread": "auto"}),
        ("exact spread=2.5 ridge=1e-3 (eigh)", {"method": "exact", "spread": 2.5, "ridge": 1e-3}),
        ("study default (exact, 16x, ridge auto)", dict(STUDY_DEFAULT)),
        ("exact 9-spread LOO, ridge auto", {**STUDY_DEFAULT, "spread_factors": 2.0 ** (np.arange(2, 11) / 2)}),
    ]
    header = (
        f"{'Q':>4} {'method':<40} {'fit ms min':>10} {'fit ms med':>10} {'pred ms':>8} "
        f"{'x Ridge':>8} {'centres':>7} {'spread':>7} {'test NRMSE %':>12}"
    )
    print(f"RBFNetworkRegressor fit/predict, {args.features} features, 20 test samples, "
          f"min/median of {args.repeats} repeats, {args.threads} BLAS thread(s)")
    print(header)
    print("-" * len(header))
    for q in args.sizes:
        X = rng.uniform(-1.0, 1.0, size=(q + 20, args.features))
        y = np.tanh(2.0 * X[:, 0]) + 0.5 * X[:, 1] ** 2 + 0.3 * X[:, 2]
        Xtr, ytr, Xte, yte = X[:q], y[:q], X[q:], y[q:]
        scale, offset = minmax_scaling(Xtr)
        Xs = Xtr * scale + offset
        Phi = gaussian_basis(Xs, Xs, 0.85)
        ridge_min, ridge_med = _times(lambda: Ridge(alpha=1e-8).fit(Phi, ytr), args.repeats)
        print(f"{q:>4} {'baseline: Ridge on Q x Q basis':<40} {ridge_min * 1e3:>10.3f} {ridge_med * 1e3:>10.3f} "
              f"{'':>8} {1.0:>8.2f}")
        naive_rep = max(1, args.repeats // 5)
        t_scaled = (ytr * 2.0 / np.ptp(ytr) - 1.0 - ytr.min() * 2.0 / np.ptp(ytr))[:, None]
        naive_min, naive_med = _times(lambda: naive_designrb(Xs, t_scaled, 1e-5, 0.85, q), naive_rep)
        used = naive_designrb(Xs, t_scaled, 1e-5, 0.85, q)
        print(f"{q:>4} {'baseline: naive MATLAB newrb':<40} {naive_min * 1e3:>10.3f} {naive_med * 1e3:>10.3f} "
              f"{'':>8} {naive_min / ridge_min:>8.2f} {len(used):>7d}")
        ours = RBFNetworkRegressor().fit(Xtr, ytr).center_indices_
        n_same = next((i for i, (a, b) in enumerate(zip(used, ours)) if a != b), min(len(used), len(ours)))
        print(f"     (same centres as the naive newrb, in order: first {n_same} of {len(used)} / {len(ours)}; "
              "the tail is ordered by rounding noise)")
        for name, params in configs:
            est = RBFNetworkRegressor(**params)
            fit_min, fit_med = _times(lambda: est.fit(Xtr, ytr), args.repeats)
            pred_min, _ = _times(lambda: est.predict(Xte), args.repeats)
            nrmse = 100.0 * float(np.sqrt(np.mean((est.predict(Xte) - yte) ** 2))) / float(np.ptp(yte))
            print(f"{q:>4} {name:<40} {fit_min * 1e3:>10.3f} {fit_med * 1e3:>10.3f} {pred_min * 1e3:>8.3f} "
                  f"{fit_min / ridge_min:>8.2f} {est.n_centers_:>7d} {est.spread_:>7.3f} {nrmse:>12.2f}")
        folds = np.array_split(np.arange(q), 5)
        inner = RBFNetworkRegressor(**STUDY_DEFAULT)

        def call() -> None:
            inner.fit_folds(Xtr, ytr, folds)
            inner.predict(Xte)

        plain_check = estimator_module._plain

        def timed(validated: bool) -> float:
            if validated:
                estimator_module._plain = lambda a, ndims: False  # every input through validate_data
            try:
                t0 = time.perf_counter()
                call()
                return time.perf_counter() - t0
            finally:
                estimator_module._plain = plain_check

        ratios, fast, slow = [], [], []
        for i in range(args.repeats):
            # Each goes first in every other pair, so neither gains from the order.
            if i % 2:
                s, f = timed(True), timed(False)
            else:
                f, s = timed(False), timed(True)
            fast.append(f)
            slow.append(s)
            ratios.append(f / s)
        print(f"{q:>4} {'inner-loop call, plain arrays':<40} {min(fast) * 1e3:>10.3f} {statistics.median(fast) * 1e3:>10.3f}")
        print(f"{q:>4} {'  the same through validate_data':<40} {min(slow) * 1e3:>10.3f} {statistics.median(slow) * 1e3:>10.3f}"
              f"   plain/validated {statistics.median(ratios):.3f} (median of {len(ratios)} pairs)")
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
