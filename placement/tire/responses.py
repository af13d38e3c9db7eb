"""From the belt's deformed state to the 9 responses at the 7 liner positions.

Inputs are, per condition, three belt strips (left shoulder, crown, right
shoulder; index 0, 1, 2) described on the material grid ``τ`` by the polar
coordinates of their *neutral line* in the hub frame (radius ``r_b``, angle
``θ_b = τ + Δ_b``), the lateral belt deflection ``y_b`` and the contact
indicator ``χ`` of each strip, already smoothed and differentiated
(:func:`.belt.derivatives`, a Gaussian kernel of a few mm, then exact spectral
derivatives up to the third).  A strip's neutral line lies the liner offset
``z`` (``bending_offset_m``: 4 mm crown, 5 mm shoulders) outside the liner, at
the undeformed radius ``R_n = R_liner + z`` (:func:`neutral_radius`).

The sensor's material point (PHYSICS.md)
----------------------------------------
Every response is that of the liner point the sensor is bonded to.

* On the belt (crown and shoulders, blend 1) the point is
  ``X = X_n + z n``, the neutral-line point plus ``z`` along the line's inward
  normal ``n`` in the wheel plane (a rigid fibre across the thin package); its
  undeformed radius is the liner radius ``r0`` of :mod:`.geometry`.
* On the sidewall and rim the liner's normal is nearly axial: the point moves
  in the wheel plane with the ply, ``X`` is the blended line itself (the tilt
  of the meridian under the bulge, ≈ 0.1 rad × 1.5–3 mm, is neglected).

Each position follows its strip by its ``blend`` f (:mod:`.geometry`): the line
it follows has radius ``r = R + f (r_b − R_n)`` (``R = r0 + z`` on the belt,
``r0`` elsewhere), angle ``θ = τ + f Δ_b``, lateral ``y = f y_b + bulge``,
where the bulge of the sidewall, outward on both sides, is
``g · c_bulge · (R_n − r_b)`` (an inextensible meridian whose ends approach
bows out).  The lateral belt shift adds to the left bulge and cancels the right
one when ``Fy > 0``: the left/right asymmetry.

What A and U are (frames of :mod:`.geometry`)
---------------------------------------------
The hub frame translates at the constant speed V and does not rotate, so it is
inertial; the deformed shape is steady in it, and a material point reads it
along its path at ``τ = Ωt``.

* ``A = Ω² d²X/dτ²``: the point's inertial acceleration (centripetal part
  included; no gravity), projected on the point's *own* axes, which turn with
  the deformed liner: axis 2 is ``−t`` with ``t = X'/|X'|`` the direction of
  travel along the path, axis 1 the inward normal of the path (toward the hub),
  axis 3 is ``+y``.  ``A3 = Ω² y''``.  Offset curves share their normals, so
  the liner's axes are those of the neutral line: ``t = (r', rθ')/L``,
  ``n = (−rθ', r')/L`` (polar components, ``L = |X_n'|``).
* ``U = X − X0``: the same point's displacement from its undeformed, rigidly
  rotating position ``X0 = r0 e_r(τ)``, projected on the *undeformed* axes at
  τ: ``U1 = r0 − X·e_r(τ)`` (inward deflection; ``δ`` at the crown's contact
  centre), ``U2 = −X·e_t(τ)`` (forward, against the travel), ``U3 = y``
  (``e_r`` outward, ``e_t = de_r/dτ`` along the travel).
* Consistency: ``X = X0 + R(τ) U`` in the hub frame, so A is Ω² times the
  second derivative of exactly that point (tests rebuild X from U and
  differentiate it).  In the rotating axes the relation carries the frame
  terms: with ``u = (U1, U2)``, ``X''·(−e_r) = r0 − U1 + U1'' − 2U2'`` and
  ``X''·(−e_t) = U2'' − U2 + 2U1'`` (centripetal, Coriolis-like and relative
  parts); A is that vector turned by the small angle between the deformed and
  the undeformed tangent.

Kinematics (τ-derivatives ``'``) of the line followed, with ``L = √(r'² + r²θ'²)``:

* polar acceleration ``a_r = r'' − rθ'²``, ``a_θ = rθ'' + 2r'θ'``;
  ``X_n''·n = (a_θ r' − a_r rθ')/L``, ``X_n''·t = (a_r r' + a_θ rθ')/L``; the
  turning rate per unit τ ``κL = (X_n''·n)/L`` (1 on the undeformed circle);
* on the belt, Frenet's ``n' = −κL t``, ``t' = κL n`` give
  ``X'' = X_n'' − z ((κL)' t + (κL)² n)`` with
  ``(κL)' = (X_n'''·n)/L − 2 κL (X_n''·t)/L`` and the polar jerk
  ``X_n''' = (r''' − 3r'θ'² − 3rθ'θ'', rθ''' + 3r'θ'' + 3r''θ' − rθ'³)``, so
  ``A1 = Ω² (X_n''·n − z (κL)²)``, ``A2 = −Ω² (X_n''·t − z (κL)')``.  The
  liner point runs at ``|X'| = L − z κL``: slower than the neutral line where
  the belt curves (most at the patch edges, where κL ≈ 2.3), faster on the
  flat.  Entering the patch it speeds up (A2 < 0: axis 2 points against the
  travel), leaving it slows down (A2 > 0): at the rated point, free rolling,
  crown A2 peaks at ∓1,195 m/s² (60 km/h) and ∓1,627 m/s² (70 km/h) at
  ≈ 0.96 a, where the curvature drops to the flat's zero over the smoothing
  length; far from the patch the point moves on a circle and A2 ≈ 0.  The
  neutral line alone gives A2 ≈ 0 in free rolling (inextensible: L constant).
  The peak height scales as z Ω² Δ(κL)/Δτ, i.e. with the liner offset and
  inversely with the smoothing length ``TireModel.smoothing_m`` (at 70 km/h:
  2,484 m/s² with 2 mm, 1,627 with the default 3 mm, 943 with 5 mm; crown A1
  moves by under 10 %).
* U on the belt: ``X = P e_r(θ) + Q e_θ(θ)``, ``P = r − z rθ'/L``,
  ``Q = z r'/L``; ``U1 = r0 − P cos φ + Q sin φ``, ``U2 = −(P sin φ + Q cos φ)``,
  ``φ = f Δ_b`` (off the belt ``P = r``, ``Q = 0``);
* ``LE2``: on the belt the liner fibre's own logarithmic hoop strain,
  ``ln(|X'|/r0) = ln((L − z κL)/r0)`` (flattening stretches the inner fibre);
  on the sidewall and rim the membrane stretch ``ln(L/r0)`` plus the ply's
  bending ``z (1/r0 − κ)`` with ``κ = κL/L`` (as before the liner point's
  kinematics were introduced);
* ``LE3``: meridional bending: at the crown the transverse flattening of the
  tread (crown radius ``R_t``) over the patch, ``+z χ/R_t``; at the shoulders the
  opposite bend, ``−z χ/R_t``; on the sidewall and rim the bulge's change of
  meridional curvature ``−z (π/ℓ_sw)² g c_bulge (R_n − r_b)`` (more bow, inner
  fibre shorter);
* ``LE1 = −(LE2 + LE3)`` (incompressible rubber, logarithmic strain).

Sidewall radial acceleration and the paper's Figure 10 (checked 2026-12-13)
---------------------------------------------------------------------------
The paper (§5.1.2) describes sidewall A1 with local *minima* at entry and exit
and its *maximum* at the contact centre; this model gives the mirror image
(maxima just outside the edges, ≈ 1.7 Ω²r at the right sidewall, and a minimum
≈ 0.3 Ω²r at the centre).  The shape is kept, because the mechanism fixes it:

* In the wheel plane a sidewall point moves on a blend of the rim's circle and
  the belt's path (share ``blend`` ≈ 0.59): the belt's path is straight in the
  patch and turns sharply at the edges, so the blended path is less curved in
  the middle and more curved at the edges, for any monotone blend.  Its radial
  acceleration ``Ω²L²κ`` must dip at the centre and peak at the edges.
* The bulge is lateral.  It enters the radial axis only through the tilt of
  the liner meridian, ``g·(R_n − r_b)·(π/ℓ)·|cos(π·blend)|`` ≈ 0.1 rad at the
  centre, which projects the bulge's lateral acceleration (≈ 560 m/s² at 70
  km/h, the ``A3`` signal) onto A1 by ≈ ±50 m/s², against a ≈ 700 m/s² dip: it
  does not dominate.  It would dominate only if "radial" meant the liner's
  surface normal, which is nearly axial on the sidewall; but then A1 would
  repeat A3, and the paper reports the two with different sensitivities.
* Read with the radial axis pointing *away* from the wheel axis (the R axis of
  an ABAQUS cylindrical transform, which the paper's "1 radial, 2
  circumferential, 3 lateral" matches), the same signal has a negative
  baseline, a maximum at the centre and minima at entry and exit, and with
  growing Fx the maximum falls and the exit minimum deepens, as §5.1.2 says.
  The difference is most likely a sign convention; this package keeps the
  inward axis (``+Ω²R`` baseline, :mod:`.geometry`), as the intelligent-tire
  literature plots it.
* The paper's entry minimum is smaller than the exit one at zero Fx.  A
  quasi-static elastic model is symmetric at zero Fx (the tests assert it); the
  FE's asymmetry comes from rolling resistance (hysteresis shifts the pressure
  forward, and the "zero Fx" rolling state needs a small driving torque),
  which this model leaves out.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..names import RESPONSES
from .geometry import POSITION_GEOMETRY

__all__ = ["position_responses", "STRIP_OF_POSITION", "BELT_POSITIONS", "neutral_radius"]

#: Belt strip (0 left shoulder, 1 crown, 2 right shoulder) each position follows.
STRIP_OF_POSITION: np.ndarray = np.array([0 if p.side < 0 else 2 if p.side > 0 else 1 for p in POSITION_GEOMETRY])

_R0 = np.array([p.radius_m for p in POSITION_GEOMETRY])
_BLEND = np.array([p.blend for p in POSITION_GEOMETRY])
_BULGE = np.array([p.bulge for p in POSITION_GEOMETRY])
_SIDE = np.array([p.side for p in POSITION_GEOMETRY], dtype=float)
_Z = np.array([p.bending_offset_m for p in POSITION_GEOMETRY])
_IS_CROWN = np.array([p.side == 0 for p in POSITION_GEOMETRY])
_IS_SHOULDER = np.array([p.name.startswith("shoulder") for p in POSITION_GEOMETRY])

# Positions bonded under the belt (blend 1: they move with their strip).  Their
# liner normal lies in the wheel plane, so the liner point sits z inward of the
# belt's neutral line along the path normal; on the sidewall and rim the liner's
# normal is nearly axial and the point moves in the wheel plane with the ply.
_ON_BELT = _BLEND >= 1.0
_belt_index = np.flatnonzero(_ON_BELT)
#: Slice of the positions on the belt (shoulder_l, crown, shoulder_r), in strip order 0, 1, 2.
BELT_POSITIONS: slice = slice(int(_belt_index[0]), int(_belt_index[-1]) + 1)
assert (np.arange(len(POSITION_GEOMETRY))[BELT_POSITIONS] == _belt_index).all()
assert (STRIP_OF_POSITION[BELT_POSITIONS] == [0, 1, 2]).all()
# In-plane offset of each liner point from the line it follows, m.
_Z_PATH = np.where(_ON_BELT, _Z, 0.0)
_Z_BELT = _Z[BELT_POSITIONS]


def neutral_radius(liner_radius_m: np.ndarray) -> np.ndarray:
    """Undeformed radius of the belt's neutral line over the liner of the three strips.

    Parameters
    ----------
    liner_radius_m : ndarray, shape (3,)
        Undeformed liner radius under the left shoulder, crown and right
        shoulder, m.

    Returns
    -------
    ndarray, shape (3,)
        Liner radius plus the liner's offset z from the belt's neutral line
        (:attr:`.geometry.PositionGeometry.bending_offset_m`), m.
    """
    return np.asarray(liner_radius_m, dtype=float) + _Z_BELT


def position_responses(
    model: Any,
    r: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    delta: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    y: tuple[np.ndarray, np.ndarray | None, np.ndarray],
    chi: np.ndarray,
    spin: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out[:, position, response, :]`` with the 9 responses.

    Parameters
    ----------
    model : TireModel
        Reads ``sidewall_bulge_gain``, ``sidewall_meridian_length_m``,
        ``crown_transverse_radius_m``.
    r, delta : tuple of 4 ndarray, shape (n, 3, N)
        Radius change of each strip's neutral line from its undeformed radius,
        ``r_b − R_n`` (m; :func:`neutral_radius`), and its angle offset
        ``Δ_b = θ_b − τ`` (rad): value, first, second and third τ-derivative.
    y : tuple of 3 ndarray (or None), shape (n, N)
        Lateral belt deflection (m) and its derivatives; the first derivative
        is not used and may be None.
    chi : ndarray, shape (n, 3, N)
        Smoothed contact indicator of each strip.
    spin : ndarray, shape (n,)
        Ω, rad/s.
    out : ndarray, shape (n, 7, 9, N)
        Written in place (any float dtype).
    """
    dt = out.dtype if out.dtype in (np.float32, np.float64) else np.dtype(np.float64)
    idx = {name: i for i, name in enumerate(RESPONSES)}
    belt = BELT_POSITIONS

    # The work arrays are position-major, (7, n, N): a (7, 1, 1) factor then
    # multiplies one long contiguous row per position, and the belt positions
    # are one contiguous block (a condition-major (n, 7, N) layout makes both
    # strided and costs about a third more time here).
    def gather(field: np.ndarray) -> np.ndarray:
        # Fancy indexing copies: the result is the caller's to overwrite.
        return np.asarray(field, dtype=dt).transpose(1, 0, 2)[STRIP_OF_POSITION]

    def strips(field: np.ndarray) -> np.ndarray:
        return np.asarray(field, dtype=dt).transpose(1, 0, 2)

    def view(name: str) -> np.ndarray:
        return out[:, :, idx[name]].transpose(1, 0, 2)

    def col(values: np.ndarray) -> np.ndarray:
        # Per-position constants as a (7, 1, 1) factor (or (3, 1, 1) on the belt).
        return np.asarray(values, dtype=dt)[:, None, None]

    # Every line below is one pass over a 7 × n × N array (3 × n × N for the
    # belt positions): this stage dominates the run time, so the formulas are
    # arranged for few passes, with the position constants (blend f, bulge,
    # offsets) folded into (7, 1, 1) factors.
    f = col(_BLEND)
    r0 = col(_R0)
    z_belt = col(_Z_BELT)
    crown_bend = np.where(_IS_CROWN, 1.0, np.where(_IS_SHOULDER, -1.0, 0.0)) / model.crown_transverse_radius_m
    z_bend = col(_Z * crown_bend)
    meridian = (np.pi / model.sidewall_meridian_length_m) ** 2
    gain = np.asarray(model.sidewall_bulge_gain, dtype=float)
    if gain.ndim:
        # One tire per condition (TireModel.simulate_tires): (7, n, 1) factors, the
        # same float64 products as the scalar branch, cast once.
        bulge_gain = _BULGE[:, None] * gain[None, :]
        side_bulge = np.asarray(_SIDE[:, None] * bulge_gain, dtype=dt)[:, :, None]
        z_meridian = np.asarray(_Z[:, None] * meridian * bulge_gain, dtype=dt)[:, :, None]
    else:
        bulge_gain = model.sidewall_bulge_gain * _BULGE
        side_bulge = col(_SIDE * bulge_gain)
        z_meridian = col(_Z * meridian * bulge_gain)
    n_grid = out.shape[-1]
    # Ω² as a (1, n, N) row: a (1, n, 1) factor would make n × 7 short inner loops.
    omega2 = np.repeat((spin**2).astype(dt), n_grid).reshape(1, -1, n_grid)
    yb, d2yb = (np.asarray(a, dtype=dt)[None] for a in (y[0], y[2]))

    # dr = r_b − R_n ≤ 0 near the patch: minus the approach of belt edge and bead, m.
    dr = gather(r[0])
    # Lateral: blended belt shift plus the outward bulge (sign −side: left is +y),
    # U3 = f y_b − side·g·(R_n − r_b), A3 = Ω² (f y_b'' − side·g·(R_n − r_b)'').
    u3 = np.multiply(yb, f, out=view("U3"))
    u3 += dr * side_bulge
    d2 = gather(r[2])
    a3 = np.multiply(d2, side_bulge)
    a3 += d2yb * f
    np.multiply(a3, omega2, out=view("A3"))
    # LE3 = z (bend·χ − (π/ℓ)² g (R_n − r_b)).
    le3 = np.multiply(dr, z_meridian, out=a3)
    le3 += gather(chi) * z_bend

    # The line each point follows (the belt's neutral line on the belt, the point
    # itself on the sidewall and rim): r = R + f (r_b − R_n), θ = τ + f Δ_b with
    # the undeformed radius R = r0 + z_path.
    rad = np.multiply(dr, f, out=dr)
    rad += col(_R0 + _Z_PATH)
    d2rad = np.multiply(d2, f, out=d2)
    drad = gather(r[1])
    drad *= f
    dth = gather(delta[1])
    dth *= f
    dth += 1.0
    d2th = gather(delta[2])
    d2th *= f
    # Belt positions follow their strip with f = 1; keep what the generic passes
    # below overwrite.
    b_dth = dth[belt].copy()
    b_d2th = d2th[belt].copy()

    vt = rad * dth  # tangential speed per unit τ
    length = drad * drad
    length += vt * vt
    np.sqrt(length, out=length)
    inv_length = np.divide(1.0, length)
    a_r = vt * dth
    np.subtract(d2rad, a_r, out=a_r)  # r'' − r θ'²
    a_t = np.multiply(rad, d2th, out=d2th)
    dth *= drad
    dth *= 2.0
    a_t += dth  # r θ'' + 2 r' θ'
    # Acceleration of the line per Ω² on its inward normal n = (−rθ', r')/L and
    # on its tangent t = (r', rθ')/L (polar components).
    normal = a_t * drad
    normal -= a_r * vt
    normal *= inv_length
    along = np.multiply(a_r, drad, out=a_r)
    along += np.multiply(a_t, vt, out=a_t)
    along *= inv_length
    # Turning rate of the line per unit τ, κL = (X''·n)/L (1 on the undeformed circle).
    turn = normal * inv_length

    # The liner point on the belt, X = X_n + z n.  With n' = −κL t and t' = κL n,
    # X'' = X_n'' − z ((κL)' t + (κL)² n) and (κL)' = (X_n'''·n)/L − 2 κL (X_n''·t)/L;
    # the polar jerk X_n''' = (r''' − 3r'θ'² − 3rθ'θ'', rθ''' + 3r'θ'' + 3r''θ' − rθ'³)
    # gives L² (X_n'''·n) = r'(rθ''' + 3r'θ'' + 3r''θ' + 2rθ'³) − rθ'(r''' − 3rθ'θ'').
    b_rad, b_drad, b_d2rad, b_vt, b_inv, b_turn = rad[belt], drad[belt], d2rad[belt], vt[belt], inv_length[belt], turn[belt]
    z_inv = b_inv * z_belt
    jerk = b_drad * b_d2th
    w = b_d2rad * b_dth
    jerk += w
    np.multiply(b_vt, b_dth, out=w)
    w *= b_dth
    jerk *= 1.5
    jerk += w
    jerk *= 2.0
    jerk += np.multiply(b_rad, strips(delta[3]), out=w)
    jerk *= b_drad
    np.multiply(b_dth, b_d2th, out=w)
    w *= b_rad
    w *= -3.0
    w += strips(r[3])
    w *= b_vt
    jerk -= w  # L² (X_n'''·n)
    # z (κL)' = (z/L) (L (X_n'''·n)/L − 2 κL (X_n''·t)).
    jerk *= b_inv
    np.multiply(b_turn, along[belt], out=w)
    w *= 2.0
    jerk -= w
    jerk *= z_inv
    along[belt] -= jerk
    np.multiply(b_turn, z_belt, out=w)  # z κL
    length[belt] -= w  # the liner's |X'| = L − z κL
    w *= b_turn
    normal[belt] -= w
    np.multiply(normal, omega2, out=view("A1"))
    along *= omega2
    np.negative(along, out=view("A2"))

    # LE2: on the belt the liner fibre's own stretch, ln(|X'|/r0); on the sidewall
    # and rim ln(L/r0) plus the ply's bending z (1/r0 − κ), κ = κL/L.
    off_belt_z = np.where(_ON_BELT, 0.0, _Z)
    hoop = np.multiply(length, col(1.0 / _R0), out=length)
    np.log(hoop, out=hoop)  # float32 keeps ~1e-7 of strain
    hoop += col(off_belt_z / _R0)
    turn *= inv_length
    turn *= col(-off_belt_z)
    le2 = np.add(hoop, turn, out=view("LE2"))
    np.copyto(view("LE3"), le3)
    np.add(le2, le3, out=hoop)
    np.negative(hoop, out=view("LE1"))

    # U: the point's displacement on the undeformed axes at τ, U1 = r0 − X·e_r(τ),
    # U2 = −X·e_t(τ).  With X = P e_r(θ) + Q e_θ(θ) and θ = τ + φ: P = r, Q = 0 off
    # the belt; P = r − z rθ'/L and Q = z r'/L on it.
    phi = gather(delta[0])
    phi *= f
    cos_phi = np.cos(phi, out=inv_length)
    sin_phi = np.sin(phi, out=phi)
    q = np.multiply(b_drad, z_inv, out=b_drad)  # Q (r' is no longer needed)
    b_vt *= z_inv
    b_rad -= b_vt  # P
    np.multiply(q, sin_phi[belt], out=w)
    q *= cos_phi[belt]
    cos_phi *= rad
    cos_phi[belt] -= w
    np.subtract(r0, cos_phi, out=view("U1"))
    sin_phi *= rad
    sin_phi[belt] += q
    np.negative(sin_phi, out=view("U2"))
