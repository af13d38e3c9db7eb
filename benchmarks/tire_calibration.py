"""The embedded tire's calibration table (README), computed from the model as it is.

Usage::

    python benchmarks/tire_calibration.py [--samples 2048]

Prints, as markdown, every row of the README's calibration table: the paper's
Tables 1–2 (contact length and width, radial, longitudinal and lateral
stiffness), the crown A1 baseline against Ω²R and its entry/exit peak spacing,
and the crown A2 entry/exit peaks of the liner point (free rolling at 60 and
70 km/h, driving at κ = 0.05, and against the smoothing length).
``tests/test_tire.py`` asserts the targets with their tolerances; this script
prints the values themselves.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from placement.names import RATED_CONDITIONS
from placement.tire import TireModel

LINER_RADIUS_M = 0.3035  # the crown liner point's radius (PHYSICS.md)


def _run(model: TireModel, n_samples: int, **conditions: float):
    return model.simulate({**RATED_CONDITIONS, **conditions}, n_samples=n_samples)


def _a2_peaks(model: TireModel, n_samples: int, **conditions: float) -> tuple[float, float]:
    """Crown A2 extreme at entry (τ < 0) and at exit (τ > 0), m/s², within a quarter revolution."""
    s = _run(model, n_samples, **conditions)
    a2 = s.sel("crown", "A2")[0].astype(float)
    tau = s.angle
    near = np.abs(tau) < np.pi / 4
    entry = a2[near & (tau < 0)]
    exit_ = a2[near & (tau > 0)]
    return float(entry[np.argmax(np.abs(entry))]), float(exit_[np.argmax(np.abs(exit_))])


def rows(n_samples: int) -> list[tuple[str, str, str]]:
    model = TireModel()
    contact = model.contact(RATED_CONDITIONS)
    two_a = 2e3 * float(contact["contact_half_length_m"].iloc[0])
    two_b = 2e3 * float(contact["contact_half_width_m"].iloc[0])
    k = model.static_stiffness()
    s = model.simulate({**RATED_CONDITIONS, "load_N": [0.95 * 4821.0, 1.05 * 4821.0]}, n_samples=n_samples)
    u1 = s.sel("crown", "U1")[:, s.n_samples // 2].astype(float)
    k_u1 = float(s.forces["Fz"].iloc[1] - s.forces["Fz"].iloc[0]) / (u1[1] - u1[0])
    rated = _run(model, n_samples)
    omega = float(rated.derived["spin_rad_s"].iloc[0])
    a1 = rated.sel("crown", "A1")[0].astype(float)
    baseline = a1[0]
    expected = omega**2 * LINER_RADIUS_M
    # entry/exit peaks of A1 just outside the patch: the largest values either side of the centre
    tau = rated.angle
    near = np.abs(tau) < np.pi / 4
    t_entry = tau[near & (tau < 0)][np.argmax(a1[near & (tau < 0)])]
    t_exit = tau[near & (tau > 0)][np.argmax(a1[near & (tau > 0)])]
    spacing = (t_exit - t_entry) * LINER_RADIUS_M * 1e3 / two_a
    peak_height = max(a1[near]) / expected
    out = [
        ("contact length, 4821 N, 0.24 MPa", "148 mm ± 2 % (Table 1)", f"{two_a:.1f} mm"),
        ("contact width", "163.8 mm ± 2 % (Table 1)", f"{two_b:.1f} mm"),
        ("radial stiffness", "191.34 N/mm ± 5 % (Table 2)", f"{k['radial'] / 1e3:.2f} ({k_u1 / 1e3:.2f} from crown U1)"),
        ("longitudinal stiffness", "122.22 N/mm ± 10 % (Table 2)", f"{k['longitudinal'] / 1e3:.2f}"),
        ("lateral stiffness", "78.31 N/mm ± 10 % (Table 2)", f"{k['lateral'] / 1e3:.2f}"),
        (
            "crown A1 baseline, 70 km/h",
            "Ω²R ± 2 %, R = 0.3035 m liner",
            f"{baseline:,.1f} vs {expected:,.1f} m/s² ({100 * (baseline / expected - 1):+.2f} %)",
        ),
        ("crown A1 entry/exit peaks", "just outside the patch", f"peak-to-peak {spacing:.2f}·2a, {peak_height:.1f} Ω²R"),
    ]
    for speed in (60.0, 70.0):
        e, x = _a2_peaks(model, n_samples, speed_kmh=speed)
        out.append((f"crown A2, free rolling, {speed:.0f} km/h", "peaks > 500 m/s² at entry and exit", f"{e:,.0f} / {x:+,.0f} m/s²"))
    e, x = _a2_peaks(model, n_samples, slip_ratio=0.05)
    out.append(("crown A2, driving κ = 0.05, 70 km/h", "—", f"{e:,.0f} (entry) / {x:+,.0f} (exit) m/s²"))
    for smoothing in (0.002, 0.003, 0.005):
        e, _ = _a2_peaks(TireModel(smoothing_m=smoothing), n_samples)
        out.append((f"crown A2, 70 km/h, smoothing {1e3 * smoothing:.0f} mm", "—", f"{abs(e):,.0f} m/s²"))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=2048, help="samples per revolution (default 2048; the study's 512 gives A2 peaks ~5 %% lower)")
    args = parser.parse_args(argv)
    print(f"# embedded tire, {args.samples} samples per revolution\n")
    print("| quantity | target (source) | model |")
    print("|---|---|---|")
    for q, target, value in rows(args.samples):
        print(f"| {q} | {target} | {value} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
