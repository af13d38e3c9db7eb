"""Speed and accuracy of placement.features.extract_channel.

Prints three tables:

1. time per channel for 200 conditions × 512 samples (clean and noisy curves),
   against two baselines measured in the same process: the same extractor called
   one condition at a time, and scipy.signal.find_peaks + peak_prominences called
   per curve for the extremum search alone (the step the one-call layout replaces);
   windows of the true contact length (``windows="oracle"``, the historical timing);
2. the cost of each ``windows`` mode against ``"oracle"`` on the same curves
   (``"estimated"`` reads every curve twice: rated windows, then its own);
3. accuracy on Gaussian bumps at known sub-sample positions: location error in
   sample spacings and the rate of spurious extrema, against the noise level.

Run:  python benchmarks/bench_features.py [--conditions 200] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
import pandas as pd
from scipy.signal import find_peaks

from placement.errors import FeatureWarning
from placement.features import WINDOW_FACTOR, WINDOW_MODES, extract_channel

N_SAMPLES = 512
TAU = np.linspace(-np.pi, np.pi, N_SAMPLES, endpoint=False)
DTAU = TAU[1] - TAU[0]
R = 0.3035
A = 0.074
SPIN = 64.0


def derived(n: int, a: np.ndarray) -> pd.DataFrame:
    return pd.DataFrame({"contact_half_length_m": a, "liner_radius_m": np.full(n, R), "spin_rad_s": np.full(n, SPIN)})


def a1_like(n: int, rng: np.random.Generator, noise: float) -> tuple[np.ndarray, np.ndarray]:
    """Crown-A1-like curves: baseline Ω²R, peaks at the contact edges, a trough between."""
    a = rng.uniform(0.06, 0.09, n)
    half = a / R
    base = SPIN**2 * R
    w = 5 * DTAU
    g = lambda c, s: np.exp(-0.5 * ((TAU[None, :] - c[:, None]) / s) ** 2)  # noqa: E731
    y = base * (1 + 0.8 * g(-half, w) + 0.9 * g(half, w) - 0.95 * g(np.zeros(n), 0.25 * half.mean()))
    return y + noise * base * rng.standard_normal(y.shape), a


def best_time(fn, repeat: int, number: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def scipy_per_curve(y: np.ndarray, a: np.ndarray, sd: float) -> None:
    for i in range(len(y)):
        own = np.abs(TAU) <= WINDOW_FACTOR["acceleration"] * a[i] / R
        thr = max(8 * sd, 0.01 * np.ptp(y[i, own]))
        for s in (1.0, -1.0):
            find_peaks(s * y[i], prominence=thr)


def speed_table(n: int, repeat: int) -> None:
    rng = np.random.default_rng(0)
    print(f"extract_channel, {n} conditions x {N_SAMPLES} samples, one acceleration channel (best of {repeat})")
    print(f"{'curves':8s} {'vectorised ms':>14s} {'per-condition ms':>17s} {'ratio':>7s} {'scipy peaks only ms':>20s} {'ratio':>7s}")
    for label, noise in (("clean", 0.0), ("noisy", 2.0 / (SPIN**2 * R))):
        y, a = a1_like(n, rng, noise)
        der = derived(n, a)
        kw = dict(position="crown", response="A1", angle=TAU, warn=False, windows="oracle")
        t_vec = best_time(lambda: extract_channel(y, derived=der, **kw), repeat, 10)
        rows = [der.iloc[i : i + 1].reset_index(drop=True) for i in range(n)]
        t_row = best_time(lambda: [extract_channel(y[i : i + 1], derived=rows[i], **kw) for i in range(n)], max(1, repeat // 2), 1)
        t_sp = best_time(lambda: scipy_per_curve(y, a, noise * SPIN**2 * R), repeat, 2)
        print(f"{label:8s} {1e3 * t_vec:14.2f} {1e3 * t_row:17.1f} {t_row / t_vec:7.1f} {1e3 * t_sp:20.2f} {t_sp / t_vec:7.2f}")


def windows_table(n: int, repeat: int) -> None:
    rng = np.random.default_rng(2)
    print(f"\nwindows modes, {n} conditions, crown A1 (best of {repeat}); ratio against 'oracle' in this process")
    print(f"{'curves':8s} " + " ".join(f"{m + ' ms':>13s} {'ratio':>6s}" for m in WINDOW_MODES))
    for label, noise in (("clean", 0.0), ("noisy", 2.0 / (SPIN**2 * R))):
        y, a = a1_like(n, rng, noise)
        der = derived(n, a)
        times = {
            m: best_time(lambda m=m: extract_channel(y, position="crown", response="A1", angle=TAU, derived=der, warn=False, windows=m), repeat, 10)
            for m in WINDOW_MODES
        }
        print(f"{label:8s} " + " ".join(f"{1e3 * times[m]:13.2f} {times[m] / times['oracle']:6.2f}" for m in WINDOW_MODES))


def accuracy_table() -> None:
    rng = np.random.default_rng(1)
    n = 400
    print("\nGaussian bump (width 8 samples, amplitude 1) at random sub-sample positions, acceleration window")
    print(f"{'noise σ':>8s} {'median |Δt| [samples]':>22s} {'95 % |Δt|':>10s} {'nearest-sample 95 %':>20s} {'spurious extrema':>17s}")
    for sd in (0.0, 0.01, 0.05, 0.1):
        c = rng.uniform(-0.1, 0.1, n)
        y = np.exp(-0.5 * ((TAU[None, :] - c[:, None]) / (8 * DTAU)) ** 2) + sd * rng.standard_normal((n, N_SAMPLES))
        names, v, _ = extract_channel(
            y, position="crown", response="A1", angle=TAU, derived=derived(n, np.full(n, A)), warn=False, windows="oracle"
        )
        col = {nm.split(".", 2)[2]: i for i, nm in enumerate(names)}
        err = np.abs(v[:, col["t1"]] / (1e3 * R) - c) / DTAU
        nearest = np.abs(TAU[np.argmax(y, axis=1)] - c) / DTAU
        spurious = np.mean(v[:, col["n_extrema"]] != 1)
        print(f"{sd:8.2f} {np.nanmedian(err):22.4f} {np.nanpercentile(err, 95):10.4f} {np.percentile(nearest, 95):20.3f} {100 * spurious:16.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--conditions", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    warnings.simplefilter("ignore", FeatureWarning)
    speed_table(args.conditions, args.repeat)
    windows_table(args.conditions, args.repeat)
    accuracy_table()


if __name__ == "__main__":
    main()
