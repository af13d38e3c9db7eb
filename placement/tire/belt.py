"""Belt deformation: flattened inextensible ring, tangential ring response, lateral string.

Everything here works on the *material* angle grid ``τ`` (see :mod:`.geometry`)
with arrays shaped ``(n_conditions, ..., n_grid)`` and is vectorised over
conditions.

Radial shape (``radial_shape``, ``material_map``)
    PHYSICS.md's first step, made exact in the kinematics.  In the hub frame the
    neutral line of one belt strip (crown or a shoulder; the liner sensors sit
    4–5 mm inside it, :mod:`.responses`) is a polar curve
    ``r(θ) = R − w(θ)``: flat against the road inside the patch
    (``w = R − (R − δ)/cos θ`` for ``|θ| ≤ θ_c``), continued outside by the
    free solution of the belt ring itself, a tensioned beam on the sidewall
    foundation, ``EI w'''' − T w'' + k_r w = 0`` (Gong 1993; :func:`tail_basis`),
    whose value and slope match the flat's at the edges, plus a smooth outward
    swelling of the free part of the ring ``c·((1 − cos θ)/2)²`` whose amplitude
    ``c`` keeps the perimeter at ``2πR``.

    With the paper tire's ring (EI = 10 N·m², T = p·b·R ≈ 11.7 kN, k_r = 1 MN/m²)
    the equation has two real decay rates, ≈ 33 /m (a bending boundary layer,
    ``√(EI/T)`` ≈ 3 cm) and ≈ 10 /m (the string-like decay ``√(T/k_r)``): the
    tail's curvature is largest right at the contact edge and relaxes within a
    few cm, so the crown A1 entry/exit peaks sit ≈ 3 mm outside the edges
    (peak-to-peak ≈ 1.04·2a at the rated point, 1.03–1.10·2a over 2.5–7 kN,
    0.2–0.28 MPa), as measured in intelligent tires (Cheli et al. 2011), at
    ≈ 2.3 Ω²R.  An earlier, independently assumed damped cosine (decay length
    7 cm, wavelength 48 cm) grew in curvature for 4 cm beyond the edge and put
    the peaks at 1.54 a; it stays available (``TireModel.belt_tail_from_ring =
    False``).  Only value and slope are continuous at the edge: in the real belt
    the curvature is continuous too, but it changes over the boundary layer of
    the belt on the much stiffer tread (``√(T/k_tread)`` with ``k_tread`` ≈
    E·b/h ≈ 10⁸ N/m² gives ≈ 1 cm), which is the scale of the smoothing kernel
    below; imposing curvature continuity on the outer solution instead would
    push the curvature maximum ≈ 1/s₁ ≈ 3 cm outside the patch.  The belt is
    inextensible: the material point ``τ`` sits where the arc length from the
    contact centre equals ``R τ``, found by inverting the cumulative arc length
    (Hermite interpolation).  A material point therefore crosses the flat in a
    straight line at constant speed, which is what makes the radial acceleration
    vanish in the patch without any tuning.  The shape is even, so the map is
    computed on the half circle and mirrored.

Tangential response (``tangential_response``)
    The brush shear load of the patch ``q_x(τ)`` acts on a flexible ring on radial
    and tangential foundations.  With inextensibility ``w = −∂v/∂θ`` the modal
    stiffness of harmonic ``n`` for the tangential amplitude is
    ``K_n = n²[EI(n²−1)²/R⁴ + T(n²−1)/R² + k_r] + k_t``, ``T = p·b_belt·R`` (the
    inflation pretension of PHYSICS.md's ``K_n``, multiplied by ``n²`` because it is
    written for ``v``).  ``n = 0`` is the rigid wind-up against the tangential
    foundation, ``n = 1`` the rigid fore-aft translation, higher harmonics the
    local wave that makes entry and exit differ under ``Fx``.

Lateral response (``lateral_response``)
    A stretched string on an elastic foundation (Pacejka §3.3):
    ``−T_s y'' + c_y y = q_y``, i.e. ``ŷ_n = q̂_n / (c_y (1 + (nσ/R)²))`` with the
    relaxation length ``σ``; the load is the brush model's lateral shear, so in
    cornering the deflection grows from the leading to the trailing edge and
    relaxes exponentially outside.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.fft as sfft

__all__ = [
    "spectral",
    "derivatives",
    "radial_shape",
    "tail_basis",
    "material_map",
    "tangential_response",
    "lateral_response",
    "smooth_step",
    "split_tangential",
    "translate",
]


@functools.lru_cache(maxsize=16)
def _kernels(n: int, dtype: str, smoothing_rad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Smoothing kernel and the same times ``ik``, ``−k²`` and ``−ik³`` for an n-point rfft.

    Condition-independent, cached per (n, dtype, smoothing angle); read-only.
    The Nyquist harmonic of a real signal has no well-defined odd derivative, so
    the odd-derivative multipliers are 0 there for even n.
    """
    real = np.dtype(dtype).type
    harmonic = np.arange(n // 2 + 1, dtype=real)
    kernel = np.exp(-0.5 * (harmonic * real(smoothing_rad)) ** 2).astype(real)
    complex_type = np.result_type(real, np.complex64)
    d1 = (1j * harmonic * kernel).astype(complex_type)
    d3 = (-1j * harmonic**3 * kernel).astype(complex_type)
    if n % 2 == 0:
        d1[-1] = 0.0
        d3[-1] = 0.0
    d2 = (-(harmonic**2) * kernel).astype(real)
    for a in (kernel, d1, d2, d3):
        a.setflags(write=False)
    return kernel, d1, d2, d3


def spectral(field: np.ndarray, radius_m: float, smoothing_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed value, first and second derivative of periodic fields along the last axis.

    Parameters
    ----------
    field : ndarray, shape (..., N)
        Samples on the uniform periodic grid ``τ_k = −π + 2πk/N``; float32 is
        transformed in single precision (pass small deviations, not radii).
    radius_m : float
        Radius that turns the smoothing length into an angle, m.
    smoothing_m : float
        Standard deviation of the Gaussian smoothing kernel along the arc, m
        (tread block and sensor footprint); 0 disables it.

    Returns
    -------
    f, df, d2f : ndarray, shape (..., N)
        Smoothed field and its derivatives with respect to τ (per rad, per rad²).
    """
    n = field.shape[-1]
    spec = sfft.rfft(field, axis=-1)  # single precision in, single precision out
    real = "float32" if field.dtype == np.float32 else "float64"
    kernel, d1, d2, _ = _kernels(n, real, float(smoothing_m / radius_m))
    f = sfft.irfft(spec * kernel, n=n, axis=-1)
    df = sfft.irfft(spec * d1, n=n, axis=-1)
    d2f = sfft.irfft(spec * d2, n=n, axis=-1)
    return f, df, d2f


def derivatives(
    field: np.ndarray,
    radius_m: float,
    smoothing_m: float,
    *,
    first: slice | list[int],
    second: slice | list[int],
    third: slice | list[int],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`spectral` for fields of shape (n, k, N), with derivatives only of some rows.

    One rfft of all rows; the smoothed value of every row, the first derivative
    of the rows ``first``, the second of the rows ``second`` and the third of
    the rows ``third`` (the others are not needed downstream, and each skipped
    row saves an inverse transform).

    Returns
    -------
    f : ndarray, shape (n, k, N)
    df : ndarray, shape (n, len(first), N)
    d2f : ndarray, shape (n, len(second), N)
    d3f : ndarray, shape (n, len(third), N)
        Per rad, rad², rad³.
    """
    n = field.shape[-1]
    spec = sfft.rfft(field, axis=-1)
    real = "float32" if field.dtype == np.float32 else "float64"
    kernel, d1, d2, d3 = _kernels(n, real, float(smoothing_m / radius_m))
    f = sfft.irfft(spec * kernel, n=n, axis=-1)
    df = sfft.irfft(spec[:, first] * d1, n=n, axis=-1)
    d2f = sfft.irfft(spec[:, second] * d2, n=n, axis=-1)
    d3f = sfft.irfft(spec[:, third] * d3, n=n, axis=-1)
    return f, df, d2f, d3f


def _f32(fn: np.ufunc, x: np.ndarray) -> np.ndarray:
    """``fn(x)`` evaluated in float32, returned as float64.

    numpy's float32 transcendental functions are SIMD-vectorised and ~10× faster
    than float64 ones; their 6e-8 relative error is a few 1e-8 m here, two orders
    below what the smoothing resolves.
    """
    return fn(x.astype(np.float32)).astype(np.float64)


def smooth_step(x: np.ndarray) -> np.ndarray:
    """C¹ ramp from 0 (x ≤ 0) to 1 (x ≥ 1)."""
    t = np.clip(x, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def radial_shape(
    theta: np.ndarray,
    deflection: np.ndarray,
    theta_c: np.ndarray,
    radius: float,
    decay: float | np.ndarray,
    mu2: float | np.ndarray,
    swell: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Inward radial deflection ``w(θ)`` of a belt strip and ``dw/dθ``.

    Parameters
    ----------
    theta : ndarray, shape (n, m)
        Hub-frame polar angles, rad, in [−π, π].
    deflection, theta_c, swell : ndarray, shape (n,)
        Deflection δ at the contact centre (m), half contact angle θ_c (rad),
        amplitude ``c`` of the free-ring swelling (m, positive outward);
        ``swell=None`` leaves the swelling out.
    radius : float
        Undeformed radius R of the strip's neutral line, m.
    decay, mu2 : float or ndarray, shape (n,)
        Tail outside the patch (see :func:`tail_basis`): mean decay rate λ per
        rad and μ² per rad².

    Returns
    -------
    w, dw : ndarray, shape (n, m)
        Inward deflection (m) and its θ-derivative (m/rad).
    """
    w, dw = _even_shape(np.abs(theta), deflection, theta_c, radius, decay, mu2, swell, slope=True)
    return w, np.sign(theta) * dw


def _even_shape(
    abs_t: np.ndarray,
    deflection: np.ndarray,
    theta_c: np.ndarray,
    radius: float | np.ndarray,
    decay: float | np.ndarray,
    mu2: float | np.ndarray,
    swell: np.ndarray | None,
    *,
    slope: bool,
) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`radial_shape` on ``|θ|`` (shape (n, m)); ``dw`` is d/d|θ|, or None without ``slope``."""
    d = deflection[:, None]
    tc = theta_c[:, None]
    radius, decay, mu2 = (np.reshape(v, (-1, 1)) if np.ndim(v) else v for v in (radius, decay, mu2))
    h = radius - d  # distance of the flat neutral line from the hub
    clipped = np.minimum(abs_t, tc)
    inv_cos = 1.0 / _f32(np.cos, clipped)
    flat_w = radius - h * inv_cos
    cos_c = np.cos(tc)
    w_e = radius - h / cos_c
    dw_e = -h * np.sin(tc) / cos_c**2
    xi = abs_t - tc
    np.maximum(xi, 0.0, out=xi)
    ec, es = tail_basis(xi, decay, mu2)
    b = dw_e + decay * w_e
    inside = abs_t <= tc
    w = np.where(inside, flat_w, w_e * ec + b * es)
    dw = None
    if slope:
        flat_dw = -h * _f32(np.sin, clipped) * inv_cos * inv_cos
        tail_dw = (b - decay * w_e) * ec + (w_e * mu2 - decay * b) * es
        dw = np.where(inside, flat_dw, tail_dw)
    if swell is not None:
        c = swell[:, None]
        half = 0.5 * (1.0 - _f32(np.cos, abs_t))
        w -= c * half * half
        if dw is not None:
            dw -= c * half * _f32(np.sin, abs_t)
    return w, dw


def tail_basis(xi: np.ndarray, decay: float | np.ndarray, mu2: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two free solutions of the belt outside the patch, ``e^{−λξ}C(ξ)`` and ``e^{−λξ}S(ξ)``.

    A tensioned beam on an elastic foundation, ``EI w'''' − T w'' + k w = 0``, has
    two solutions that decay away from the patch, ``e^{−s₁ξ}`` and ``e^{−s₂ξ}``;
    with ``λ = (s₁ + s₂)/2`` and ``μ² = λ² − s₁s₂`` they are spanned by
    ``e^{−λξ}C`` and ``e^{−λξ}S`` with ``C = cosh μξ``, ``S = sinh(μξ)/μ`` for
    ``μ² > 0`` (two real decay rates: tension-dominated) and ``C = cos kξ``,
    ``S = sin(kξ)/k``, ``k² = −μ²`` for ``μ² < 0`` (a damped wave:
    bending-dominated).  In both cases ``C(0) = 1``, ``C'(0) = 0``, ``S(0) = 0``,
    ``S'(0) = 1``, ``C' = μ²S`` and ``S' = C``, so the tail of value ``w_e`` and
    slope ``w'_e`` at ξ = 0 is ``w_e·EC + (w'_e + λw_e)·ES``.

    Parameters
    ----------
    xi : ndarray, shape (n, m)
        Distance from the patch edge, ≥ 0 (any unit; λ and μ in its inverse).
    decay, mu2 : float or ndarray broadcasting to (n, 1)
        λ > 0 and μ², with μ² < λ² so that both solutions decay.

    Returns
    -------
    ec, es : ndarray, shape (n, m)
    """
    decay = np.asarray(decay, dtype=float)
    mu2 = np.asarray(mu2, dtype=float)
    over = mu2 > 0.0

    def real_rates() -> tuple[np.ndarray, np.ndarray]:
        mu = np.sqrt(np.maximum(mu2, 1e-24))
        slow = _f32(np.exp, -(decay - mu) * xi)
        # (e^{−(λ−μ)ξ} − e^{−(λ+μ)ξ})/(2μ) without cancellation as μ → 0.
        diff = -_f32(np.expm1, -2.0 * mu * xi)
        return slow * (1.0 - 0.5 * diff), slow * diff / (2.0 * mu)

    def damped_wave() -> tuple[np.ndarray, np.ndarray]:
        k = np.sqrt(np.maximum(-mu2, 1e-24))
        env = _f32(np.exp, -decay * xi)
        kx = k * xi
        return env * _f32(np.cos, kx), env * _f32(np.sin, kx) / k

    if over.all():
        return real_rates()
    if not over.any():
        return damped_wave()
    (c1, s1), (c2, s2) = real_rates(), damped_wave()
    return np.where(over, c1, c2), np.where(over, s1, s2)


@functools.lru_cache(maxsize=8)
def _half_nodes(m_half: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arc-length nodes ``θ_j = πj/m_half`` on [0, π] and the swelling shape ``((1 − cos θ)/2)²`` and its slope.

    Condition-independent, so cached (read-only arrays).
    """
    grid = np.pi * np.arange(m_half + 1) / m_half
    half = 0.5 * (1.0 - np.cos(grid))
    sq, dsq = half * half, half * np.sin(grid)
    for a in (grid, sq, dsq):
        a.setflags(write=False)
    return grid, sq, dsq


@functools.lru_cache(maxsize=8)
def _half_material(n_grid: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Material points with ``τ ≥ 0`` and how they fill the full grid by the mirror ``τ → −τ``.

    Returns ``tau_pos`` (the angles ``τ_k ≥ 0`` followed by π, which stands for
    ``τ_0 = −π``), ``k_pos`` (their grid indices, without the last) and
    ``k_neg = N − k_pos`` (the grid indices of ``−τ``).
    """
    k_pos = np.arange((n_grid + 1) // 2, n_grid)
    tau_pos = np.append(-np.pi + 2.0 * np.pi * k_pos / n_grid, np.pi)
    k_neg = n_grid - k_pos
    for a in (tau_pos, k_pos, k_neg):
        a.setflags(write=False)
    return tau_pos, k_pos, k_neg


def material_map(
    deflection: np.ndarray,
    theta_c: np.ndarray,
    radius: float | np.ndarray,
    decay: float | np.ndarray,
    mu2: float | np.ndarray,
    n_grid: int,
    *,
    refine: int = 2,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inextensible belt strip: hub angle and radius of each material point.

    Parameters
    ----------
    deflection, theta_c : ndarray, shape (n,)
        δ (m) and half contact angle θ_c (rad) of the strip.
    radius : float or ndarray, shape (n,)
        Undeformed radius R of the strip's neutral line, m (one per row:
        several strips can share one call).
    decay, mu2 : float or ndarray, shape (n,)
        Tail shape (:func:`tail_basis`), per rad and per rad².
    n_grid : int
        Points of the material grid ``τ_k = −π + 2πk/n_grid``.
    refine : int, keyword-only
        Arc-length nodes per material point (the inverse map is a cubic Hermite
        interpolant on them; 2 keeps its error far below the smoothing).

    Returns
    -------
    theta : ndarray, shape (n, n_grid)
        Hub-frame angle θ(τ_k) of each material point, rad.
    r : ndarray, shape (n, n_grid)
        Its distance from the wheel axis, m.
    swell : ndarray, shape (n,)
        Outward swelling amplitude ``c`` of the free ring, m.

    Notes
    -----
    The shape is even in θ, so the map is odd: ``θ(−τ) = −θ(τ)``, ``r(−τ) = r(τ)``.
    Everything is computed on the half ``θ, τ ∈ [0, π]`` and mirrored, which
    halves the work; the result is the same as on the full circle.
    """
    n = deflection.shape[0]
    m_half = max(1, (refine * n_grid) // 2)
    grid, sq, dsq = _half_nodes(m_half)
    step = np.pi / m_half
    radius_row = np.broadcast_to(np.asarray(radius, dtype=float), (n,))
    target = 2.0 * np.pi * radius_row
    half_grid = np.broadcast_to(grid, (n, m_half + 1))
    w0, dw0 = _even_shape(half_grid, deflection, theta_c, radius, decay, mu2, None, slope=True)
    r0 = radius_row[:, None] - w0

    def perimeter_and_speed(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        x = r0 + c[:, None] * sq
        y = dw0 - c[:, None] * dsq
        speed = np.sqrt(x * x + y * y)
        # Periodic trapezoid over the circle = twice the trapezoid over [0, π].
        total = 2.0 * step * (speed.sum(axis=1) - 0.5 * (speed[:, 0] + speed[:, -1]))
        return total, speed, x, y

    # The swelling amplitude c closes the perimeter at 2πR.  P(c) is smooth: its
    # second-order Taylor polynomial at c = 0 (exact derivatives, no extra square
    # root) leaves a perimeter error of ~1e-9 m, like two fixed-point steps did.
    p0, speed, x, y = perimeter_and_speed(np.zeros(n))

    def periodic_sum(v: np.ndarray) -> np.ndarray:
        return 2.0 * step * (v.sum(axis=1) - 0.5 * (v[:, 0] + v[:, -1]))

    inv = 1.0 / speed
    proj = (x * sq - y * dsq) * inv  # ∂speed/∂c
    dp = periodic_sum(proj)
    d2p = periodic_sum((sq * sq + dsq * dsq - proj * proj) * inv)  # ∂²speed/∂c²
    gap = target - p0
    # Root of gap = dp c + d2p c²/2 nearest to the linear one (numerically stable form).
    swell = 2.0 * gap / (dp + np.sqrt(np.maximum(dp * dp + 2.0 * d2p * gap, 0.25 * dp * dp)))
    _perimeter, speed, _x, _y = perimeter_and_speed(swell)
    # Cumulative arc length from θ = 0 (trapezoid).
    cum = np.empty((n, m_half + 1))
    cum[:, 0] = 0.0
    np.cumsum(speed[:, 1:] + speed[:, :-1], axis=1, out=cum[:, 1:])
    cum *= 0.5 * step
    perimeter = 2.0 * cum[:, -1]
    # Material points: arc length R τ, rescaled to the (nearly 2πR) perimeter so
    # the map closes exactly on itself.
    tau_pos, k_pos, k_neg = _half_material(n_grid)
    n_pos = tau_pos.size
    s_target = tau_pos[None, :] * (perimeter / (2.0 * np.pi))[:, None]
    # Batched search: offset each row so one flat, sorted array holds all of them.
    offset = (np.arange(n) * 4.0 * (perimeter.max() + 1.0))[:, None]
    flat_nodes = (cum + offset).ravel()
    idx = np.searchsorted(flat_nodes, (s_target + offset).ravel(), side="right") - 1
    row_start = (np.arange(n) * (m_half + 1))[:, None]
    local = np.clip(idx.reshape(n, n_pos) - row_start, 0, m_half - 1)
    idx = local + row_start
    s0 = np.take(flat_nodes, idx) - offset
    h = np.take(flat_nodes, idx + 1) - offset - s0
    t0 = np.take(grid, local)
    t1 = t0 + step
    inv_speed = (1.0 / speed).ravel()
    m0 = np.take(inv_speed, idx) * h  # dθ/ds at the nodes, times the interval
    m1 = np.take(inv_speed, idx + 1) * h
    u = (s_target - s0) / h
    u2 = u * u
    u3 = u2 * u
    theta = (2 * u3 - 3 * u2 + 1) * t0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * t1 + (u3 - u2) * m1
    w, _ = _even_shape(theta, deflection, theta_c, radius, decay, mu2, swell, slope=False)
    theta_full = np.empty((n, n_grid))
    r_full = np.empty((n, n_grid))
    theta_full[:, k_pos] = theta[:, :-1]
    theta_full[:, k_neg] = -theta[:, :-1]
    theta_full[:, 0] = -np.pi
    r_pos = radius_row[:, None] - w
    r_full[:, k_pos] = r_pos[:, :-1]
    r_full[:, k_neg] = r_pos[:, :-1]
    r_full[:, 0] = r_pos[:, -1]
    return theta_full, r_full, swell


def tangential_response(
    load_per_m: np.ndarray,
    *,
    radius: float,
    pretension_N: np.ndarray,
    bending_Nm2: float,
    radial_foundation: float,
    tangential_foundation: float,
) -> np.ndarray:
    """Circumferential displacement of the ring under a tangential load.

    Parameters
    ----------
    load_per_m : ndarray, shape (n, N)
        Tangential load per unit arc length on the material grid, N/m, positive
        along axis 2 (against the travel; forward at the contact centre).
    radius : float
        Ring radius, m.
    pretension_N : ndarray, shape (n,)
        Inflation pretension T = p·b·R, N.
    bending_Nm2, radial_foundation, tangential_foundation : float
        EI (N·m²), k_r and k_t (N/m²).

    Returns
    -------
    ndarray, shape (n, N)
        Displacement along axis 2, m.
    """
    n_grid = load_per_m.shape[-1]
    harmonic = np.arange(n_grid // 2 + 1, dtype=float)
    n2 = harmonic**2
    t = pretension_N[:, None]
    stiffness = n2 * (bending_Nm2 * (n2 - 1.0) ** 2 / radius**4 + t * (n2 - 1.0) / radius**2 + radial_foundation) + tangential_foundation
    return sfft.irfft(sfft.rfft(load_per_m, axis=-1) / stiffness, n=n_grid, axis=-1)


def lateral_response(load_per_m: np.ndarray, *, radius: float, foundation: float, relaxation_m: float) -> np.ndarray:
    """Lateral belt deflection of the string model under a lateral load.

    Parameters
    ----------
    load_per_m : ndarray, shape (n, N)
        Lateral load per unit arc length, N/m, positive toward +y (left).
    radius : float
        Ring radius, m.
    foundation : float
        Lateral carcass stiffness per unit length ``c_y``, N/m².
    relaxation_m : float
        Relaxation length σ, m.

    Returns
    -------
    ndarray, shape (n, N)
        Lateral deflection, m, positive toward +y.
    """
    n_grid = load_per_m.shape[-1]
    harmonic = np.arange(n_grid // 2 + 1, dtype=float)
    stiffness = foundation * (1.0 + (harmonic * relaxation_m / radius) ** 2)
    return sfft.irfft(sfft.rfft(load_per_m, axis=-1) / stiffness, n=n_grid, axis=-1)


def split_tangential(
    u2: np.ndarray,
    *,
    edge: np.ndarray,
    decay: float | np.ndarray,
    mu2: float | np.ndarray,
) -> dict[str, np.ndarray]:
    """Split the ring's tangential response into rigid modes and a patch-respecting wave.

    The modal solution of :func:`tangential_response` ignores the road: its
    radial part ``w = −∂u2/∂τ`` would lift the belt off the flat patch.  The rigid
    modes are kept exactly (harmonic 0: wind-up, a uniform shift of the material
    map; harmonic 1: a rigid translation of the deformed belt, which moves the
    patch with it); from the local wave (harmonics ≥ 2) the radial part the road
    forbids inside the patch is removed together with its continuation outside,
    a damped wave matching value and slope at each edge (what the extra contact
    pressure would produce), so the remainder is C¹, zero on the patch, and
    carries the entry/exit asymmetry.  The remainder's mean is moved to the free
    ring (the perimeter stays), and the circumferential part follows from
    inextensibility, ``∂u2/∂τ = −u1``.

    Parameters
    ----------
    u2 : ndarray, shape (n, N)
        Ring displacement along axis 2, m, on the material grid.
    edge : ndarray, shape (n,)
        Half contact angle on the material grid, rad.
    decay, mu2 : float or ndarray, shape (n,)
        Continuation outside the patch (:func:`tail_basis`), per rad and per rad².

    Returns
    -------
    dict
        ``rotation`` (n,) wind-up displacement along axis 2, m; ``translation``
        (n, 2) rigid belt translation (x forward, z up), m; ``u1`` and ``u2``
        (n, N) the local wave's inward radial and axis-2 displacement, m.
    """
    n, n_grid = u2.shape
    tau, free, centre_phase = _tangential_grid(n_grid)
    spec = sfft.rfft(u2, axis=-1)
    harmonic = np.arange(spec.shape[-1], dtype=float)
    rotation = spec[:, 0].real / n_grid
    # Harmonic 1 on the grid τ_k = −π + 2πk/N is −(2/N)(Re X₁ cos τ − Im X₁ sin τ);
    # the u2 of a translation E is Ex cos τ − Ez sin τ.
    ex = -2.0 / n_grid * spec[:, 1].real
    ez = -2.0 / n_grid * spec[:, 1].imag
    local = spec.copy()
    local[:, :2] = 0.0
    if n_grid % 2 == 0:
        local[:, -1] = 0.0
    # Coefficients of the real series Σ_h weight·Re(coef_h e^{ihτ}) on the shifted grid.
    weight = np.where((harmonic == 0) | (harmonic == n_grid / 2), 1.0, 2.0)
    coef = local * (weight * np.exp(1j * harmonic * np.pi) / n_grid)[None, :]
    # u1 = −∂u2/∂τ and its τ-derivative at the two edges ±e: with
    # A = −ih·coef, Re(A e^{ihτ}) = Re A cos hτ − Im A sin hτ (cos even, sin odd).
    he = harmonic[None, :] * edge[:, None]
    cos_he, sin_he = np.cos(he), np.sin(he)
    a0 = -1j * harmonic * coef  # order 0: u1
    a1 = harmonic**2 * coef  # order 1: ∂u1/∂τ
    c0, s0 = (a0.real * cos_he).sum(axis=1), (a0.imag * sin_he).sum(axis=1)
    c1, s1 = (a1.real * cos_he).sum(axis=1), (a1.imag * sin_he).sum(axis=1)
    value = np.stack([c0 + s0, c0 - s0], axis=1)  # entry (−e), exit (+e)
    slope = np.stack([-(c1 + s1), c1 - s1], axis=1)  # d/dξ, ξ away from the patch
    decay = np.reshape(decay, (-1, 1)) if np.ndim(decay) else decay
    mu2 = np.reshape(mu2, (-1, 1)) if np.ndim(mu2) else mu2
    b = slope + decay * value
    u1_local = sfft.irfft(-1j * harmonic * local, n=n_grid, axis=-1)
    e0 = edge[:, None]
    abs_tau = np.abs(tau)[None, :]
    inside = abs_tau <= e0
    xi = np.maximum(abs_tau - e0, 0.0)
    exit_side = (tau > 0)[None, :]
    v = np.where(exit_side, value[:, 1:], value[:, :1])
    bb = np.where(exit_side, b[:, 1:], b[:, :1])
    ec, es = tail_basis(xi, decay, mu2)
    continuation = v * ec + bb * es
    u1 = np.where(inside, 0.0, u1_local - continuation)
    u1 -= (u1.mean(axis=1) / free.mean())[:, None] * free[None, :]
    # ∂u2/∂τ = −u1, spectrally (u1 has zero mean now); anchor u2 at the contact centre.
    spec1 = sfft.rfft(u1, axis=-1)
    inv = np.zeros_like(harmonic)
    inv[1:] = 1.0 / harmonic[1:]
    u2_wave = sfft.irfft(1j * spec1 * inv, n=n_grid, axis=-1)
    centre = n_grid // 2
    u2_centre = (coef * centre_phase[None, :]).real.sum(axis=1)
    u2_wave += (u2_centre - u2_wave[:, centre])[:, None]
    return {"rotation": rotation, "translation": np.stack([ex, ez], axis=1), "u1": u1, "u2": u2_wave}


@functools.lru_cache(maxsize=8)
def _tangential_grid(n_grid: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Material grid τ, the free-ring shape ``((1 − cos τ)/2)²`` and ``e^{ihτ}`` at the centre sample (cached)."""
    tau = -np.pi + 2.0 * np.pi * np.arange(n_grid) / n_grid
    free = (0.5 * (1.0 - np.cos(tau))) ** 2
    centre_phase = np.exp(1j * np.arange(n_grid // 2 + 1) * tau[n_grid // 2])
    for a in (tau, free, centre_phase):
        a.setflags(write=False)
    return tau, free, centre_phase


def translate(theta: np.ndarray, r: np.ndarray, translation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Polar coordinates after a rigid translation ``E = (x forward, z up)`` in the hub frame.

    Parameters
    ----------
    theta, r : ndarray, shape (n, k, N)
    translation : ndarray, shape (n, 2), m

    Returns
    -------
    theta, r : ndarray, shape (n, k, N)
    """
    ex = translation[:, 0][:, None, None]
    ez = translation[:, 1][:, None, None]
    s, c = _f32(np.sin, theta), _f32(np.cos, theta)
    radial = r - ex * s - ez * c  # r + E·e_out
    along = -ex * c + ez * s  # E·∂e_out/∂θ
    # |along/radial| ≲ 0.1, so a float32 arctan is accurate to ~1e-8 rad.
    new_r = np.sqrt(radial * radial + along * along)  # no overflow risk: ~0.3 m
    along /= radial
    return theta + _f32(np.arctan, along), new_r
