"""Speed and accuracy of placement.timeseries.read_time_series on steady synthetic logs.

A condition of the embedded model (70 km/h, 2° slip angle) is played at its spin for
``--revolutions`` revolutions, every channel (7 positions × 9 responses) sampled at a
rate unrelated to the 512-sample grid, with an encoder (wrapped, in degrees) and hub
forces.  Prints two tables:

1. time to read the log (s) and throughput (samples × channels per s), with the
   encoder and with passage detection on crown A1;
2. accuracy of the mean curve against the model's, as max and RMS error over all
   channels in % of each channel's peak-to-peak, against the sampling rate and the
   encoder jitter (no sensor noise, so the numbers are the method's own error).

Run:  python benchmarks/bench_timeseries.py [--revolutions 200] [--rate 20000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd
from scipy.signal import resample

from placement.names import POSITIONS, RESPONSES
from placement.tire import TireModel
from placement.timeseries import read_time_series

N_SAMPLES = 512
ZERO_DEG = 57.0


def steady_log(revolutions: int, rate_hz: float, jitter_deg: float, rng: np.random.Generator) -> tuple[pd.DataFrame, np.ndarray]:
    """A steady log and the model's curves (63, 512) it was played from."""
    truth = TireModel().simulate({"speed_kmh": 70.0, "slip_angle_deg": 2.0}, n_samples=N_SAMPLES, dtype=np.float64)
    curves = truth.values[0].reshape(-1, N_SAMPLES)
    up = 16
    fine = resample(curves, N_SAMPLES * up, axis=-1)
    fine_tau = -np.pi + 2 * np.pi * np.arange(N_SAMPLES * up) / (N_SAMPLES * up)
    spin = float(truth.derived["spin_rad_s"].iloc[0])
    t = np.arange(0.0, revolutions * 2 * np.pi / spin, 1 / rate_hz)
    phi = -np.pi + 0.3 + spin * t
    tau = np.mod(phi + np.pi, 2 * np.pi) - np.pi
    cols: dict[str, np.ndarray] = {"time": t}
    for k, (p, r) in enumerate((p, r) for p in POSITIONS for r in RESPONSES):
        cols[f"{p}.{r}"] = np.interp(tau, fine_tau, fine[k], period=2 * np.pi)
    for f in ("Fx", "Fy", "Fz"):
        cols[f] = np.full(t.size, float(truth.forces[f].iloc[0]))
    cols["encoder"] = np.mod(np.degrees(phi) + ZERO_DEG + rng.normal(scale=jitter_deg, size=t.size) if jitter_deg else np.degrees(phi) + ZERO_DEG, 360)
    return pd.DataFrame(cols), curves


def _read(frame: pd.DataFrame, encoder: bool) -> np.ndarray:
    channels = {f"{p}.{r}": f"{p}.{r}" for p in POSITIONS for r in RESPONSES}
    forces = {f: f for f in ("Fx", "Fy", "Fz")}
    kwargs = {"encoder": "encoder", "encoder_offset_deg": ZERO_DEG} if encoder else {}
    result = read_time_series(frame if encoder else frame.drop(columns="encoder"), channels, forces, n_samples=N_SAMPLES, **kwargs)
    return result.signals.values[0].reshape(-1, N_SAMPLES)


def _errors(got: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    p2p = np.ptp(truth, axis=-1, keepdims=True)
    live = p2p[:, 0] > 0
    err = (got - truth)[live] / p2p[live]
    return 100 * float(np.abs(err).max()), 100 * float(np.sqrt((err**2).mean(axis=-1)).max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--revolutions", type=int, default=200)
    parser.add_argument("--rate", type=float, default=20_000.0)
    args = parser.parse_args()
    rng = np.random.default_rng(1)

    frame, truth = steady_log(args.revolutions, args.rate, 0.05, rng)
    print(f"1. speed: {args.revolutions} revolutions, {len(frame)} samples × 63 channels at {args.rate:g} Hz")
    print(f"{'angle from':<12}{'time s':>9}{'Msample·ch/s':>14}")
    for encoder in (True, False):
        start = time.perf_counter()
        _read(frame, encoder)
        elapsed = time.perf_counter() - start
        print(f"{'encoder' if encoder else 'passages':<12}{elapsed:9.2f}{len(frame) * 63 / elapsed / 1e6:14.2f}")

    print("\n2. accuracy of the mean curve (no sensor noise), % of p2p: max / RMS")
    print(f"{'rate Hz':>9}{'jitter °':>10}{'encoder':>16}{'passages':>16}")
    for rate in (8_000.0, 14_713.0, 25_000.0):
        for jitter in (0.0, 0.05, 0.2):
            frame, truth = steady_log(40, rate, jitter, rng)
            enc = _errors(_read(frame, True), truth)
            pas = _errors(_read(frame, False), truth) if jitter == 0.0 else (np.nan, np.nan)
            print(f"{rate:9.0f}{jitter:10.2f}{enc[0]:9.3f} /{enc[1]:5.3f}{pas[0]:9.3f} /{pas[1]:5.3f}")


if __name__ == "__main__":
    main()
