"""The embedded tire: :class:`TireModel`, a reduced-order model of inner-liner responses.

See PHYSICS.md (project notes) for the design and :mod:`.geometry` for frames
and signs.  The chain, per condition and vectorised over conditions:

1. patch (:mod:`.contact`): δ = Fz/k_z(p), contact half-length a and half-width
   b from the calibrated laws, rolling radius R_e = R0 − δ/3, spin
   Ω = V(1+κ)/R_e;
2. forces: combined-slip brush model → Fx, Fy; its shear distribution along
   the patch;
3. belt (:mod:`.belt`): three strips (left shoulder, crown, right shoulder)
   flattened on the road as inextensible rings; the shoulders carry a shorter
   and shallower patch, and a lateral force rolls the belt so that the side
   opposite to the force carries more (overturning couple of Fy at the road);
   the tangential shear loads a flexible ring (wind-up, fore-aft translation and
   the local wave that makes entry and exit differ); the lateral shear loads a
   string with relaxation length σ;
4. responses (:mod:`.responses`): sidewall and rim blend rim and belt motion,
   plus the bulge; kinematics of each sensor's own liner point give A*, U*,
   LE* (on the belt that point sits ``bending_offset_m`` inside the belt's
   neutral line, which is what the ring of step 3 describes: the ring radius is
   the liner radius plus that offset, 0.3075 m at the crown).

Static stiffness as the model defines it (:meth:`TireModel.static_stiffness`,
the tests compare it with the paper's Table 2): the tire stands at the rated
load on a plate; the plate is moved by a small amount in x or y while the rim
is held (GB/T 23663-2009).  The full patch adheres, so the shear is uniform over
the patch; the plate travel is the tread shear (brush stiffness ``C/a`` per
unit force, from the slip or cornering stiffness) plus the belt's mean
displacement over the patch from the ring (x) or string (y) response.  Radial
stiffness is Fz/δ, read from the crown's U1 at the contact centre.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from typing import Mapping

import numpy as np
import pandas as pd

from ..data import Signals
from ..errors import ConfigError
from ..names import DERIVED_COLUMNS, FORCES, POSITIONS, RESPONSES
from . import belt, contact
from .geometry import angle_grid, as_conditions
from .responses import neutral_radius, position_responses

__all__ = ["TireModel", "PER_CONDITION_KEYS"]

#: Parameters of :class:`TireModel` that :meth:`TireModel.simulate_tires` takes per
#: condition (one tire per condition, vectorised): the ones the tire line varies
#: (:mod:`.line`).  Each enters the chain through elementwise laws (patch, forces,
#: strips, belt tail) or one modal stiffness per condition (ring and string), so a
#: batch of different tires costs what a batch of one tire costs.
PER_CONDITION_KEYS: tuple[str, ...] = (
    "outer_radius_m",
    "radial_stiffness_N_per_m",
    "contact_length_m",
    "slip_stiffness_N",
    "cornering_stiffness_N_per_rad",
    "belt_bending_stiffness_Nm2",
    "relaxation_length_m",
    "sidewall_bulge_gain",
)


class _PerTire:
    """The model seen by the chain with some parameters per condition (arrays of shape (n,)).

    Every other attribute is the model's own; :meth:`rows` slices the arrays for a chunk.
    """

    __slots__ = ("_base", "_over")

    def __init__(self, base: "TireModel", over: Mapping[str, np.ndarray]) -> None:
        self._base = base
        self._over = dict(over)

    def __getattr__(self, name: str):
        over = object.__getattribute__(self, "_over")
        if name in over:
            return over[name]
        return getattr(object.__getattribute__(self, "_base"), name)

    def rows(self, rows: slice) -> "_PerTire":
        return _PerTire(self._base, {k: v[rows] for k, v in self._over.items()})


def _col(value: float | np.ndarray) -> float | np.ndarray:
    """A per-condition parameter as an (n, 1) column; a scalar as it is."""
    return value[:, None] if np.ndim(value) else value

# Minimum internal resolution: the patch spans ±0.25 rad, the entry/exit peaks
# a few mm; 512 points per revolution put one sample every 3.7 mm.
_MIN_INTERNAL_GRID = 512

# Conditions per block of the per-position stage (see ``TireModel._signals``).
_POSITION_BLOCK = 8


@dataclass(frozen=True)
class TireModel:
    """Reduced-order 205/55 R16 radial tire that returns inner-liner signals and forces.

    All parameters are SI (N, m, rad) except where the name says otherwise.
    Defaults describe the paper's tire (Zhang et al., Appl. Sci. 2025, 15, 3913)
    as PHYSICS.md sets it up; each line names its source.

    Parameters
    ----------
    outer_radius_m : float
        Unloaded outer radius R0: 406.4/2 mm rim + 112.75 mm section height (ETRTO).
    liner_radius_m : float
        Liner radius under the crown Rb (R0 less ≈ 13 mm of tread and belt), PHYSICS.md;
        the crown sensors' material points sit there, and the belt's neutral line
        (the ring below) 4 mm further out (:func:`.responses.neutral_radius`).
    shoulder_radius_m : float
        Liner radius at the shoulders (:mod:`.geometry` table).
    tread_width_m : float
        Tread width, caps the contact width (205 mm section, ≈ 85 % of it).
    rated_load_N, rated_pressure_MPa : float
        Rated point of Table 1 (4821 N, 0.24 MPa).
    radial_stiffness_N_per_m : float
        k_z at rated pressure, Table 2 (simulated 191.34 N/mm).
    radial_stiffness_pressure_exponent : float
        n in k_z ∝ p^n, PHYSICS.md (0.5–0.6).
    contact_length_m, contact_width_m : float
        2a and 2b at the rated point, Table 1 (148 mm, 163.8 mm).
    contact_length_load_exponent, contact_length_pressure_exponent : float
        2a ∝ Fz^m p^q, PHYSICS.md (m 0.6–0.7, q −0.4…−0.5; Machines 2025, 13(4), 277).
    contact_width_load_exponent, contact_width_pressure_exponent : float
        Weak dependence of the width (assumption: the width saturates at the tread).
    rolling_radius_deflection_factor : float
        R_e = R0 − factor·δ, PHYSICS.md (1/3).
    slip_stiffness_N, cornering_stiffness_N_per_rad : float
        C_κ and C_α at the rated load, PHYSICS.md (Pacejka Table A3.1 evaluated at 4821 N).
    mf_nominal_load_N, mf_pkx1, mf_pkx2, mf_pkx3, mf_pky2 : float
        Magic Formula load scaling of C_κ and C_α, Pacejka Table A3.1 (205/60 R15).
    belt_bending_stiffness_Nm2 : float
        EI of the belt ring; order of passenger-tire ring models (Gong 1993), assumed.
    belt_width_m : float
        Belt width b_belt in the pretension T = p·b_belt·R_n, R_n the crown's neutral radius
        (assumed 160 mm for a 205 tire).
    belt_radial_foundation_N_per_m2 : float
        k_r, sidewall radial support per unit circumference (ring-model order
        of magnitude, assumed: 1 MN/m²).  It sets the slow decay ``√(T/k_r)`` ≈
        10 cm of the belt tail outside the patch and enters the tangential
        response.  (0.5 MN/m² gives a 15 cm decay, whose perimeter loss the
        free-ring swelling must return: it lifts the crown baseline at the top
        by 1.7 % of Ω²R; 1 MN/m² by 0.2 %.)
    belt_tangential_foundation_N_per_m2 : float
        k_t, calibrated so that :meth:`static_stiffness` gives Table 2's
        longitudinal 122.22 N/mm with the tread's share from C_κ (81.6 kN/m²
        with k_r = 1 MN/m² and the ring at the belt's neutral radius, 4 mm
        outside the crown liner; 82.8 kN/m² when the ring sat on the liner).
    lateral_foundation_N_per_m2 : float
        c_y of the string model, calibrated to Table 2's lateral 78.31 N/mm.
    relaxation_length_m : float
        σ of the string model, PHYSICS.md (≈ 0.1 m).
    belt_tail_from_ring : bool
        True (default): the belt outside the patch follows the ring's own free
        solution, ``EI w'''' − T w'' + k_r w = 0`` with the condition's pretension
        (see :mod:`.belt`): crown A1 peaks ≈ 3 mm outside the patch edges, ≈ 2.3
        Ω²R.  False: the assumed damped wave below (the model of 2026-12-13).
    belt_tail_decay_per_m, belt_tail_wavenumber_per_m : float
        Only with ``belt_tail_from_ring=False``: an assumed damped bending wave,
        decay length ≈ 7 cm, the free belt bulging out ≈ 15 cm beyond the
        edges; it puts the A1 peaks ≈ 40 mm outside the edges (1.54 a) at
        ≈ 1.7 Ω²R.
    shoulder_length_factor, shoulder_deflection_factor : float
        Shoulder patch length and deflection relative to the crown's (rounded
        footprint of Table 1's Figure 2; assumed 0.9 and 0.9).
    roll_coefficient : float
        Share of Fy/Fz moved between the two shoulders' deflection by the
        overturning couple (assumed; the side opposite to Fy carries more).
    sidewall_bulge_gain : float
        Outward bow of the sidewall per unit approach of bead and belt edge
        (inextensible shallow arc: dh/dc = 3c/16h ≈ 0.7 for c ≈ 75 mm, h ≈ 20 mm;
        0.45 allows for the meridian's stretch), dimensionless.
    sidewall_meridian_length_m : float
        Free meridian length between bead and belt edge (≈ 90 mm), for LE3.
    crown_transverse_radius_m : float
        Transverse (crown) radius of the tread flattened in the patch, assumed 0.5 m.
    smoothing_m : float
        Standard deviation of the Gaussian kernel applied along the arc before
        differentiating (tread block and sensor footprint, PHYSICS.md: a few mm).
    chunk_size : int
        Conditions processed at once (measured best on a 2 MiB L2 cache: 32);
        bounds the working memory (≈ 1 MB each in float64 intermediates).
    threads : int
        Chunks simulated concurrently (threads; numpy releases the GIL inside
        array operations).  1 by default: the machine may be shared with other
        workers; 2 on an idle 2-core machine roughly doubles the throughput.
        Results do not depend on it.

    Examples
    --------
    >>> from placement.tire import TireModel
    >>> signals = TireModel().simulate({"slip_ratio": [0.0, 0.05], "slip_angle_deg": 2.0})
    >>> signals.values.shape
    (2, 7, 9, 512)
    """

    outer_radius_m: float = 0.3165
    liner_radius_m: float = 0.3035
    shoulder_radius_m: float = 0.298
    tread_width_m: float = 0.175
    rated_load_N: float = 4821.0
    rated_pressure_MPa: float = 0.24
    radial_stiffness_N_per_m: float = 191.34e3
    radial_stiffness_pressure_exponent: float = 0.55
    contact_length_m: float = 0.148
    contact_length_load_exponent: float = 0.65
    contact_length_pressure_exponent: float = -0.45
    contact_width_m: float = 0.1638
    contact_width_load_exponent: float = 0.15
    contact_width_pressure_exponent: float = -0.10
    rolling_radius_deflection_factor: float = 1.0 / 3.0
    slip_stiffness_N: float = 109.0e3
    cornering_stiffness_N_per_rad: float = 51.0e3
    mf_nominal_load_N: float = 4000.0
    mf_pkx1: float = 21.69
    mf_pkx2: float = 13.774
    mf_pkx3: float = -0.4119
    mf_pky2: float = 1.715
    belt_bending_stiffness_Nm2: float = 10.0
    belt_width_m: float = 0.16
    belt_radial_foundation_N_per_m2: float = 1.0e6
    belt_tangential_foundation_N_per_m2: float = 8.16e4
    lateral_foundation_N_per_m2: float = 2.849e5
    relaxation_length_m: float = 0.10
    belt_tail_decay_per_m: float = 14.0
    belt_tail_wavenumber_per_m: float = 13.0
    belt_tail_from_ring: bool = True
    shoulder_length_factor: float = 0.9
    shoulder_deflection_factor: float = 0.9
    roll_coefficient: float = 0.35
    sidewall_bulge_gain: float = 0.45
    sidewall_meridian_length_m: float = 0.09
    crown_transverse_radius_m: float = 0.5
    smoothing_m: float = 0.003
    chunk_size: int = 32
    threads: int = 1

    def __post_init__(self) -> None:
        switches = {"belt_tail_from_ring"}
        for name in switches:
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(f"TireModel.{name}: must be true or false, got {getattr(self, name)!r}")
        numbers = {k: v for k, v in asdict(self).items() if k not in switches}
        for name, value in numbers.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"TireModel.{name}: must be a finite number, got {value!r}")
        positive = [
            n
            for n, v in numbers.items()
            if not n.endswith("_exponent") and not n.startswith("mf_pkx") and v <= 0 and n != "smoothing_m"
        ]
        if positive:
            raise ConfigError(f"TireModel.{positive[0]}: must be > 0, got {getattr(self, positive[0])!r}")
        for name in ("chunk_size", "threads"):
            if not isinstance(getattr(self, name), (int, np.integer)):
                raise ConfigError(f"TireModel.{name}: must be a positive integer, got {getattr(self, name)!r}")
        if self.smoothing_m < 0:
            raise ConfigError(f"TireModel.smoothing_m: must be >= 0, got {self.smoothing_m!r}")
        if not self._belt_radius_m < self.outer_radius_m:
            raise ConfigError(
                "TireModel.liner_radius_m: the belt's neutral line (liner radius + "
                f"{1e3 * (self._belt_radius_m - self.liner_radius_m):.0f} mm) must lie inside outer_radius_m"
            )

    # ---------------------------------------------------------------- cheap parts
    @property
    def meta(self) -> dict:
        """Model name and parameters, JSON-friendly."""
        return {"source": "placement.tire.TireModel", "model": "TireModel", "parameters": asdict(self)}

    def forces(self, conditions: pd.DataFrame | Mapping[str, object]) -> pd.DataFrame:
        """True forces without signals.

        Parameters
        ----------
        conditions : DataFrame or mapping
            See :func:`.geometry.as_conditions`.

        Returns
        -------
        DataFrame, shape (n, 3)
            ``Fx, Fy, Fz`` in N.
        """
        return self._forces(as_conditions(conditions), self)

    @staticmethod
    def _forces(cond: pd.DataFrame, tire: "TireModel | _PerTire") -> pd.DataFrame:
        f = contact.brush_forces(
            tire, cond["slip_ratio"].to_numpy(), cond["slip_angle_deg"].to_numpy(), cond["load_N"].to_numpy(), cond["friction"].to_numpy()
        )
        return pd.DataFrame({k: f[k] for k in FORCES})

    def contact(self, conditions: pd.DataFrame | Mapping[str, object]) -> pd.DataFrame:
        """Derived quantities of the patch and the wheel, without signals.

        Returns
        -------
        DataFrame, shape (n, 7)
            ``names.DERIVED_COLUMNS`` (contact half-length, deflection, spin in
            rad/s, rolling radius, liner radius; m) plus ``contact_half_width_m``
            and ``combined_slip`` (the brush model's ψ; ≥ 1 means full sliding).
        """
        cond = as_conditions(conditions)
        return self._derived(cond)

    def _derived(self, cond: pd.DataFrame, tire: "TireModel | _PerTire | None" = None) -> pd.DataFrame:
        tire = self if tire is None else tire
        pat = contact.patch(tire, cond["load_N"].to_numpy(), cond["pressure_MPa"].to_numpy())
        f = contact.brush_forces(
            tire, cond["slip_ratio"].to_numpy(), cond["slip_angle_deg"].to_numpy(), cond["load_N"].to_numpy(), cond["friction"].to_numpy()
        )
        spin = cond["speed_kmh"].to_numpy() / 3.6 * (1.0 + cond["slip_ratio"].to_numpy()) / pat["rolling_radius_m"]
        return pd.DataFrame(
            {
                "contact_half_length_m": pat["half_length_m"],
                "deflection_m": pat["deflection_m"],
                "spin_rad_s": spin,
                "rolling_radius_m": pat["rolling_radius_m"],
                "liner_radius_m": np.full(len(cond), self.liner_radius_m),
                "contact_half_width_m": pat["half_width_m"],
                "combined_slip": f["psi"],
            }
        )

    def static_stiffness(self, *, load_N: float | None = None, pressure_MPa: float | None = None) -> dict[str, float]:
        """Radial, longitudinal and lateral stiffness of the standing tire, N/m.

        Measured as described in the module docstring (plate test, full
        adhesion, rim held).

        Parameters
        ----------
        load_N, pressure_MPa : float, optional
            Test point; defaults to the rated one.

        Returns
        -------
        dict
            ``radial``, ``longitudinal``, ``lateral`` in N/m.
        """
        load = self.rated_load_N if load_N is None else float(load_N)
        pressure = self.rated_pressure_MPa if pressure_MPa is None else float(pressure_MPa)
        cond = as_conditions({"load_N": load, "pressure_MPa": pressure})
        pat = contact.patch(self, cond["load_N"].to_numpy(), cond["pressure_MPa"].to_numpy())
        a = pat["half_length_m"]
        c_kappa, c_alpha = contact.slip_stiffness(self, cond["load_N"].to_numpy())
        n_grid = 4096
        ring = self._belt_radius_m
        arc = ring * angle_grid(n_grid)[None, :]
        uniform = np.where(np.abs(arc) < a[:, None], 1.0 / (2.0 * a[:, None]), 0.0)  # N/m per N
        inside = np.abs(arc) < a[:, None]
        pretension = pressure * 1e6 * self.belt_width_m * ring
        u2 = belt.tangential_response(
            uniform,
            radius=ring,
            pretension_N=np.atleast_1d(pretension),
            bending_Nm2=self.belt_bending_stiffness_Nm2,
            radial_foundation=self.belt_radial_foundation_N_per_m2,
            tangential_foundation=self.belt_tangential_foundation_N_per_m2,
        )
        u3 = belt.lateral_response(
            uniform, radius=ring, foundation=self.lateral_foundation_N_per_m2, relaxation_m=self.relaxation_length_m
        )
        belt_x = float(u2[inside].mean())
        belt_y = float(u3[inside].mean())
        # Tread (brush) stiffness of the whole adhering patch: c_p·2a with c_p = C/(2a²).
        tread_x = float(a[0] / c_kappa[0])
        tread_y = float(a[0] / c_alpha[0])
        return {
            "radial": float(load / pat["deflection_m"][0]),
            "longitudinal": 1.0 / (belt_x + tread_x),
            "lateral": 1.0 / (belt_y + tread_y),
        }

    # ------------------------------------------------------------------ signals
    def simulate(
        self,
        conditions: pd.DataFrame | Mapping[str, object],
        *,
        n_samples: int = 512,
        dtype: type | np.dtype = np.float32,
    ) -> Signals:
        """Inner-liner responses over one revolution and the true forces.

        Parameters
        ----------
        conditions : DataFrame or mapping
            Columns among ``slip_ratio, slip_angle_deg, load_N, pressure_MPa,
            speed_kmh, friction``; arrays of one length or scalars; missing
            columns take the rated values.
        n_samples : int, keyword-only
            Samples per revolution N (≥ 16); grid ``τ_k = −π + 2πk/N``.
        dtype : numpy float dtype, keyword-only
            Storage type of ``Signals.values`` (float32 halves the memory; the
            model computes in float64).

        Returns
        -------
        Signals
            ``values`` shape (n, 7, 9, n_samples) in m/s², log strain, m;
            forces ``Fx, Fy, Fz`` (N); derived quantities; ``meta`` with the
            model's parameters.

        Raises
        ------
        DataError
            Bad conditions (the message names the column and the row).
        ConfigError
            ``n_samples`` < 16 or a non-float ``dtype``.
        """
        return self._simulate(as_conditions(conditions), None, n_samples, dtype)

    def simulate_tires(
        self,
        conditions: pd.DataFrame | Mapping[str, object],
        deviations: Mapping[str, np.ndarray],
        *,
        n_samples: int = 512,
        dtype: type | np.dtype = np.float32,
    ) -> Signals:
        """Like :meth:`simulate`, each condition on its own tire.

        Parameters
        ----------
        conditions : DataFrame or mapping
            As for :meth:`simulate`; ``n`` rows.
        deviations : mapping of str to array, shape (n,)
            Relative deviation of a parameter of :data:`PER_CONDITION_KEYS` per
            condition: condition ``i`` runs on this model with that parameter
            scaled by ``1 + deviations[key][i]``.  Missing keys stay nominal.
        n_samples, dtype : keyword-only
            As for :meth:`simulate`.

        Returns
        -------
        Signals
            As :meth:`simulate`; the liner radius in ``derived`` is the nominal one
            (no key varies it), ``meta`` this model's nominal parameters.  With all
            deviations zero the result equals :meth:`simulate`'s bit for bit.

        Raises
        ------
        ConfigError
            A key outside :data:`PER_CONDITION_KEYS`, a deviation array of the wrong
            length, not finite, or making a parameter ≤ 0 or the outer radius smaller
            than the belt's.
        """
        cond = as_conditions(conditions)
        n = len(cond)
        over = {}
        for key, dev in deviations.items():
            if key not in PER_CONDITION_KEYS:
                raise ConfigError(f"simulate_tires: {key!r} cannot vary per condition; choose from {list(PER_CONDITION_KEYS)}")
            d = np.asarray(dev, dtype=float).reshape(-1)
            if d.shape != (n,) or not np.isfinite(d).all():
                raise ConfigError(f"simulate_tires: deviations[{key!r}] must be {n} finite numbers, one per condition")
            value = float(getattr(self, key)) * (1.0 + d)
            if (value <= 0).any():
                raise ConfigError(f"simulate_tires: deviations[{key!r}] makes {key} <= 0; keep deviations above -1")
            over[key] = value
        if "outer_radius_m" in over and not (over["outer_radius_m"] > self._belt_radius_m).all():
            raise ConfigError("simulate_tires: deviations['outer_radius_m'] puts the tread inside the belt; narrow the wear")
        return self._simulate(cond, _PerTire(self, over) if over else None, n_samples, dtype)

    def _simulate(self, cond: pd.DataFrame, tires: "_PerTire | None", n_samples: int, dtype: type | np.dtype) -> Signals:
        """:meth:`simulate` on validated conditions, optionally with per-condition parameters."""
        if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 16:
            raise ConfigError(f"simulate: n_samples must be an integer >= 16, got {n_samples!r}")
        dtype = np.dtype(dtype)
        if dtype.kind != "f":
            raise ConfigError(f"simulate: dtype must be a floating type such as float32, got {dtype}")
        n = len(cond)
        tire = self if tires is None else tires
        derived = self._derived(cond, tire)
        forces = self._forces(cond, tire)
        factor = max(1, -(-_MIN_INTERNAL_GRID // int(n_samples)))
        values = np.empty((n, len(POSITIONS), len(RESPONSES), int(n_samples)), dtype=dtype)
        chunk = int(self.chunk_size)

        def run(start: int) -> None:
            rows = slice(start, min(start + chunk, n))
            part = None if tires is None else tires.rows(rows)
            if factor == 1:
                self._signals(cond.iloc[rows], derived.iloc[rows], forces.iloc[rows], int(n_samples), values[rows], part)
            else:
                block = np.empty((rows.stop - start, len(POSITIONS), len(RESPONSES), int(n_samples) * factor), dtype=dtype)
                self._signals(cond.iloc[rows], derived.iloc[rows], forces.iloc[rows], int(n_samples) * factor, block, part)
                values[rows] = block[..., ::factor]

        starts = range(0, n, chunk)
        workers = min(int(self.threads), len(starts))
        if workers > 1:
            # numpy and scipy.fft release the GIL inside each array operation, so
            # chunks run concurrently; each chunk writes its own rows of ``values``.
            with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="tire") as pool:
                for _ in pool.map(run, starts):
                    pass
        else:
            for start in starts:
                run(start)
        return Signals(
            values=values,
            angle=angle_grid(int(n_samples)),
            conditions=cond,
            forces=forces,
            derived=derived[list(DERIVED_COLUMNS)],
            meta=self.meta,
        )

    @property
    def _belt_radius_m(self) -> float:
        """Undeformed radius of the crown belt's neutral line (the ring), m."""
        return float(self._strip_radii()[1])

    def _strip_radii(self) -> np.ndarray:
        """Undeformed neutral-line radius of the three belt strips (left shoulder, crown, right shoulder), m.

        The liner lies ``bending_offset_m`` inside the belt's neutral line
        (:func:`.responses.neutral_radius`), so the ring the belt model solves is
        that much larger than the liner radius.
        """
        return neutral_radius(np.array([self.shoulder_radius_m, self.liner_radius_m, self.shoulder_radius_m]))

    def _strips(self, cond: pd.DataFrame, derived: pd.DataFrame, forces: pd.DataFrame, outer_radius_m: float | np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Deflection, half-length and contact angle of the three belt strips, shape (n, 3)."""
        delta = derived["deflection_m"].to_numpy()
        a = derived["contact_half_length_m"].to_numpy()
        # Overturning couple of Fy at the road: the side opposite to Fy is pressed
        # harder (side sign −1 left, +1 right; Fy > 0 points left).
        roll = np.clip(self.roll_coefficient * forces["Fy"].to_numpy() / forces["Fz"].to_numpy(), -0.6, 0.6)
        side = np.array([-1.0, 0.0, 1.0])
        load_share = 1.0 + side[None, :] * roll[:, None]
        shoulder = np.array([1.0, 0.0, 1.0])[None, :]
        d_fac = np.where(shoulder > 0, self.shoulder_deflection_factor * load_share, 1.0)
        a_fac = np.where(shoulder > 0, self.shoulder_length_factor * load_share**self.contact_length_load_exponent, 1.0)
        delta_s = delta[:, None] * d_fac
        a_s = a[:, None] * a_fac
        radius = self._strip_radii()[None, :]
        outer = self.outer_radius_m if outer_radius_m is None else _col(outer_radius_m)
        theta_c = np.arctan(a_s / (outer - delta_s))
        # Keep the flat inside the undeformed strip (its edge value w_e ≥ 0).
        theta_c = np.minimum(theta_c, 0.98 * np.arccos(np.clip(1.0 - delta_s / radius, -1.0, 1.0)))
        return {"deflection": delta_s, "half_length": a_s, "theta_c": theta_c, "radius": np.broadcast_to(radius, delta_s.shape)}

    def _tail(self, pressure_MPa: np.ndarray, radius_m: np.ndarray, bending_Nm2: float | np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Decay λ (per rad) and μ² (per rad²) of the belt outside the patch, shape of the inputs.

        With ``belt_tail_from_ring`` (default) the tail is the belt ring's own
        free solution, ``EI w'''' − T w'' + k_r w = 0`` in arc length with the
        inflation pretension ``T = p·b_belt·R_n``: its decaying roots
        ``s₁ s₂ = √(k_r/EI)``, ``(s₁ + s₂)² = T/EI + 2√(k_r/EI)`` give
        ``λ = (s₁ + s₂)/2`` and ``μ² = (T/EI − 2√(k_r/EI))/4`` (see
        :func:`.belt.tail_basis`); otherwise the assumed damped wave
        ``belt_tail_decay_per_m``, ``belt_tail_wavenumber_per_m``.
        """
        if self.belt_tail_from_ring:
            ei = self.belt_bending_stiffness_Nm2 if bending_Nm2 is None else bending_Nm2
            tension = np.asarray(pressure_MPa, dtype=float) * 1e6 * self.belt_width_m * self._belt_radius_m
            root = np.sqrt(self.belt_radial_foundation_N_per_m2 / ei)
            decay_m = 0.5 * np.sqrt(tension / ei + 2.0 * root)
            mu2_m = 0.25 * (tension / ei - 2.0 * root)
        else:
            decay_m = np.full(np.shape(pressure_MPa), self.belt_tail_decay_per_m)
            mu2_m = np.full(np.shape(pressure_MPa), -self.belt_tail_wavenumber_per_m**2)
        return decay_m * radius_m, mu2_m * radius_m**2

    def _signals(
        self, cond: pd.DataFrame, derived: pd.DataFrame, forces: pd.DataFrame, n_grid: int, out: np.ndarray, tires: "_PerTire | None" = None
    ) -> None:
        """Write all responses on an ``n_grid`` material grid into ``out``, shape (n, 7, 9, n_grid).

        The belt strips are computed in float64; the spectral derivatives and the
        per-position stage run in ``out``'s dtype (float32 keeps ~1e-6 relative
        precision, far below the sensors' noise, and halves the memory traffic).
        """
        n = len(cond)
        tau = angle_grid(n_grid)
        tire = self if tires is None else tires
        # Per-condition parameters (``simulate_tires``) as arrays, else the scalars.
        ei = tire.belt_bending_stiffness_Nm2
        strips = self._strips(cond, derived, forces, tire.outer_radius_m)
        strip_radius = self._strip_radii()
        rb = float(strip_radius[1])  # the crown's ring carries the shear

        # The three strips in one call, vectorised over conditions × strips (row-major
        # (n, 3) flattening, so the result reshapes to (n, 3, N) without a copy).
        radius_rows = np.tile(strip_radius, n)
        pressure = cond["pressure_MPa"].to_numpy()
        decay, mu2 = self._tail(np.repeat(pressure, 3), radius_rows, np.repeat(ei, 3) if np.ndim(ei) else ei)
        theta, radius, _ = belt.material_map(
            strips["deflection"].ravel(),
            strips["theta_c"].ravel(),
            radius_rows,
            decay,
            mu2,
            n_grid,
        )
        theta = theta.reshape(n, 3, n_grid)
        radius = radius.reshape(n, 3, n_grid)

        # Shear of the brush model along the crown's patch, per unit arc of the belt.
        a = derived["contact_half_length_m"].to_numpy()
        arc = rb * tau
        shape = contact.shear_distribution(derived["combined_slip"].to_numpy(), a, arc)
        fx = forces["Fx"].to_numpy()[:, None]
        fy = forces["Fy"].to_numpy()[:, None]
        pretension = cond["pressure_MPa"].to_numpy() * 1e6 * self.belt_width_m * rb
        u2x = belt.tangential_response(
            fx * shape,
            radius=rb,
            pretension_N=pretension,
            bending_Nm2=_col(ei),
            radial_foundation=self.belt_radial_foundation_N_per_m2,
            tangential_foundation=self.belt_tangential_foundation_N_per_m2,
        )
        decay, mu2 = self._tail(pressure, np.full(n, rb), ei)
        parts = belt.split_tangential(u2x, edge=a / rb, decay=decay, mu2=mu2)
        # Deviations from the undeformed strip are small (≲ 0.1 m, ≲ 0.5 rad), so for
        # float32 output single-precision transforms keep ~1e-9 m, far below the
        # smoothing; float64 output gets float64 all the way.  The fields are
        # written straight into one work array: rows 0–2 radius change, 3–5 angle
        # offset, 6–8 contact indicator, 9 lateral belt deflection.
        work = np.float32 if out.dtype == np.float32 else np.float64
        fields = np.empty((n, 10, n_grid), dtype=work)
        np.less_equal(np.abs(theta), strips["theta_c"][:, :, None], out=fields[:, 6:9], casting="unsafe")
        radius -= parts["u1"][:, None, :]
        theta -= ((parts["u2"] + parts["rotation"][:, None]) / rb)[:, None, :] * (rb / strip_radius)[None, :, None]
        theta, radius = belt.translate(theta, radius, parts["translation"])
        np.subtract(radius, strip_radius[None, :, None], out=fields[:, 0:3], casting="same_kind")
        np.subtract(theta, tau, out=fields[:, 3:6], casting="same_kind")
        fields[:, 9] = belt.lateral_response(
            fy * shape, radius=rb, foundation=self.lateral_foundation_N_per_m2, relaxation_m=_col(tire.relaxation_length_m)
        )
        # Smoothing over a few mm of the liner; third derivatives of the in-plane
        # fields for the liner point's offset from the neutral line (responses).
        f, df, d2f, d3f = belt.derivatives(
            fields, self.liner_radius_m, self.smoothing_m, first=slice(0, 6), second=[0, 1, 2, 3, 4, 5, 9], third=slice(0, 6)
        )
        # The per-position stage works on n × 7 × N arrays; blocks of a few
        # conditions keep its dozens of temporaries in the L2 cache (measured:
        # 8 conditions per block is ~1.5× faster per condition than 32).
        spin = derived["spin_rad_s"].to_numpy()
        for lo in range(0, n, _POSITION_BLOCK):
            b = slice(lo, min(lo + _POSITION_BLOCK, n))
            position_responses(
                self if tires is None else tires.rows(b),
                (f[b, 0:3], df[b, 0:3], d2f[b, 0:3], d3f[b, 0:3]),
                (f[b, 3:6], df[b, 3:6], d2f[b, 3:6], d3f[b, 3:6]),
                (f[b, 9], None, d2f[b, 6]),
                f[b, 6:9],
                spin[b],
                out[b],
            )
