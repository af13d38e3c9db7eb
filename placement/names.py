"""The project's vocabulary: the one place that spells positions, responses and columns.

Every module, CSV column and plot label uses these names (see DESIGN.md).
"""

from __future__ import annotations

__all__ = [
    "POSITIONS",
    "SUB_AREAS",
    "RESPONSES",
    "RESPONSE_UNITS",
    "RESPONSE_KIND",
    "CONDITION_COLUMNS",
    "RATED_CONDITIONS",
    "RATED_CONTACT_HALF_LENGTH_M",
    "NOMINAL_UNLOADED_RADIUS_M",
    "NOMINAL_LINER_RADIUS_M",
    "NOMINAL_ROLLING_RADIUS_M",
    "FORCES",
    "DERIVED_COLUMNS",
    "SIDE",
]

#: The 7 transverse positions on the inner liner, left to right as seen from behind.
POSITIONS: tuple[str, ...] = (
    "rim_l",
    "sidewall_l",
    "shoulder_l",
    "crown",
    "shoulder_r",
    "sidewall_r",
    "rim_r",
)

#: Side sign of each position: L = -1, crown = 0, R = +1.
SIDE: dict[str, int] = {p: (-1 if p.endswith("_l") else 1 if p.endswith("_r") else 0) for p in POSITIONS}

#: Circumferential sub-areas of the ground deformation area: entry, contact, exit.
SUB_AREAS: tuple[str, ...] = ("A", "B", "C")

#: The 9 responses: acceleration, logarithmic strain, displacement; 1 radial, 2 circumferential, 3 lateral.
RESPONSES: tuple[str, ...] = ("A1", "A2", "A3", "LE1", "LE2", "LE3", "U1", "U2", "U3")

#: SI unit of each response as stored in :class:`placement.data.Signals`.
RESPONSE_UNITS: dict[str, str] = {
    **{f"A{i}": "m/s²" for i in (1, 2, 3)},
    **{f"LE{i}": "-" for i in (1, 2, 3)},
    **{f"U{i}": "m" for i in (1, 2, 3)},
}

#: Physical kind of each response, used to pick the sensor type that measures it.
RESPONSE_KIND: dict[str, str] = {
    **{f"A{i}": "acceleration" for i in (1, 2, 3)},
    **{f"LE{i}": "strain" for i in (1, 2, 3)},
    **{f"U{i}": "displacement" for i in (1, 2, 3)},
}

#: Operating-condition columns, in this order, with their units in the names.
CONDITION_COLUMNS: tuple[str, ...] = (
    "slip_ratio",
    "slip_angle_deg",
    "load_N",
    "pressure_MPa",
    "speed_kmh",
    "friction",
)

#: The paper's rated operating point (free rolling).
RATED_CONDITIONS: dict[str, float] = {
    "slip_ratio": 0.0,
    "slip_angle_deg": 0.0,
    "load_N": 4821.0,
    "pressure_MPa": 0.24,
    "speed_kmh": 70.0,
    "friction": 0.8,
}

#: Nominal geometry of the paper's 205/55 R16 (PHYSICS.md): what a car knows of its tire
#: without measuring it, and what the measurable feature windows are built from.
#: Contact half-length at the rated load and pressure: 2a = 148 mm (the paper's Table 1).
RATED_CONTACT_HALF_LENGTH_M: float = 0.074
#: Unloaded outer radius, 406.4 mm rim + 2 × 112.75 mm section height.
NOMINAL_UNLOADED_RADIUS_M: float = 0.3165
#: Inner-liner radius under the crown.
NOMINAL_LINER_RADIUS_M: float = 0.3035
#: Effective rolling radius at the rated point, R0 − δ/3 with δ = 4821 N / 191.34 N/mm
#: (the paper's Table 2): turns a wheel speed into spin where a dataset has none.
NOMINAL_ROLLING_RADIUS_M: float = NOMINAL_UNLOADED_RADIUS_M - (4821.0 / 191.34e3) / 3.0

#: Force columns, in N: longitudinal, lateral, vertical.
FORCES: tuple[str, ...] = ("Fx", "Fy", "Fz")

#: Per-condition derived quantities carried by Signals (SI units).
DERIVED_COLUMNS: tuple[str, ...] = (
    "contact_half_length_m",
    "deflection_m",
    "spin_rad_s",
    "rolling_radius_m",
    "liner_radius_m",
)
