"""Tyre lateral force and aligning moment: PAC2002 pure-slip Magic Formula.

Sign convention (ISO 8855 / TYDEX W-axis, the convention of the published coefficients): x forward,
y left, z up; slip angle ``alpha = v_y,wheel / v_x,wheel`` (positive when the contact patch moves to
the left of the wheel heading); a positive slip angle gives a negative lateral force and a positive
(self-aligning) moment. Camber is zero, turn slip is absent and every PAC2002 scale factor is 1
except the nominal-load scale ``LFZO`` and the friction scale ``LMUY`` (road-friction factor).

The coefficients travel as one flat float64 array with the layout given by the ``MF_*`` indices, so
that the functions compile with numba and are called from the vehicle derivatives.
``sin(2 atan q) = 2q/(1 + q^2)`` and ``cos(atan q) = 1/sqrt(1 + q^2)`` are used to save
transcendental calls; they are identities, not approximations.
"""

from __future__ import annotations

import math

import numpy as np

from scenarios.core.jit import kernel
from scenarios.core.vecmath import atan4, cos4, sin4

MF_FNOMIN_N = 0
MF_R0_M = 1
MF_LFZO = 2
MF_PCY1 = 3
MF_PDY1 = 4
MF_PDY2 = 5
MF_PEY1 = 6
MF_PEY2 = 7
MF_PEY3 = 8
MF_PKY1 = 9
MF_PKY2 = 10
MF_PHY1 = 11
MF_PHY2 = 12
MF_PVY1 = 13
MF_PVY2 = 14
MF_QBZ1 = 15
MF_QBZ2 = 16
MF_QBZ3 = 17
MF_QBZ9 = 18
MF_QBZ10 = 19
MF_QCZ1 = 20
MF_QDZ1 = 21
MF_QDZ2 = 22
MF_QDZ6 = 23
MF_QDZ7 = 24
MF_QEZ1 = 25
MF_QEZ2 = 26
MF_QEZ3 = 27
MF_QEZ4 = 28
MF_QHZ1 = 29
MF_QHZ2 = 30
MF_N_COEFFS = 31

#: Names of the coefficient-array entries, in index order (PAC2002 names, lower case).
MF_COEFF_NAMES = (
    "fnomin_n", "unloaded_radius_m", "lfzo",
    "pcy1", "pdy1", "pdy2", "pey1", "pey2", "pey3", "pky1", "pky2", "phy1", "phy2", "pvy1", "pvy2",
    "qbz1", "qbz2", "qbz3", "qbz9", "qbz10", "qcz1", "qdz1", "qdz2", "qdz6", "qdz7",
    "qez1", "qez2", "qez3", "qez4", "qhz1", "qhz2",
)

#: Asymmetry terms (ply steer, conicity: force/moment offsets and the residual moment). A vehicle
#: with mirrored left/right tyres cancels them at equal loads; :func:`symmetrised` removes them.
MF_ASYMMETRY_INDICES = (MF_PHY1, MF_PHY2, MF_PVY1, MF_PVY2, MF_QHZ1, MF_QHZ2, MF_QDZ6, MF_QDZ7)


def symmetrised(c: np.ndarray) -> np.ndarray:
    """Copy of coefficient array ``c`` with the asymmetry terms set to zero.

    The result is an odd force characteristic ``F_y(-alpha) = -F_y(alpha)`` and an odd aligning
    moment, i.e. the tyre of a single-track model that carries no ply-steer/conicity artefacts
    (with them, lateral load transfer alone would create a side force at zero slip).
    """
    out = np.array(c, dtype=np.float64)
    out[list(MF_ASYMMETRY_INDICES)] = 0.0
    return out


@kernel(inline="always")
def _mf_force_terms(alpha_rad, fz_n, c, mu_scale):
    """Load-dependent terms of :func:`mf_force`: ``(D_y, C_y, E_y, B_y alpha_y, S_Vy)``.

    ``F_y = D_y sin(C_y atan(B alpha - E_y (B alpha - atan(B alpha)))) + S_Vy``; all zero but ``C_y``
    for ``fz_n <= 0``, which makes that expression exactly 0.
    """
    cy = c[MF_PCY1]
    if fz_n <= 0.0:
        return 0.0, cy, 0.0, 0.0, 0.0
    fz0 = c[MF_FNOMIN_N] * c[MF_LFZO]
    dfz = (fz_n - fz0) / fz0
    alpha_y = alpha_rad + c[MF_PHY1] + c[MF_PHY2] * dfz
    svy = fz_n * (c[MF_PVY1] + c[MF_PVY2] * dfz) * mu_scale
    dy = (c[MF_PDY1] + c[MF_PDY2] * dfz) * mu_scale * fz_n
    sgn = 1.0 if alpha_y >= 0.0 else -1.0
    ey = (c[MF_PEY1] + c[MF_PEY2] * dfz) * (1.0 - c[MF_PEY3] * sgn)
    if ey > 1.0:
        ey = 1.0
    q = fz_n / (c[MF_PKY2] * fz0)
    kya = c[MF_PKY1] * fz0 * 2.0 * q / (1.0 + q * q)
    return dy, cy, ey, kya / (cy * dy) * alpha_y, svy


@kernel
def mf_force(alpha_rad, fz_n, c, mu_scale):
    """PAC2002 pure-slip lateral force of one tyre (N, ISO sign).

    Args:
        alpha_rad: slip angle (rad, ISO sign).
        fz_n: vertical load (N); a load <= 0 (wheel lifted) gives zero force.
        c: coefficient array (layout ``MF_*``).
        mu_scale: road-friction scale LMUY (1 = the surface of the fit), > 0.
    """
    if fz_n <= 0.0:
        return 0.0
    dy, cy, ey, bay, svy = _mf_force_terms(alpha_rad, fz_n, c, mu_scale)
    return dy * math.sin(cy * math.atan(bay - ey * (bay - math.atan(bay)))) + svy


@kernel
def mf_force8(alpha_rad, fz_n, c, mu_scale):
    """:func:`mf_force` of eight tyres at once (8-tuples of slip angles in rad and loads in N).

    Each of ``atan``, ``atan``, ``sin`` is two four-lane calls (:mod:`scenarios.core.vecmath`) placed
    side by side, so that the processor overlaps the two independent chains (the vehicle evaluates four
    axles per call). With libmvec the result is within a few ulp of :func:`mf_force`, with the libm
    lanes bit for bit. On the 2-core AMD EPYC VM the vector calls take 70 instead of 180 ns per four
    tyres; on an Intel Xeon the scalar calls were once measured faster (``scenarios/NOTES.md``, speed).
    """
    d0, c0, e0, b0, s0 = _mf_force_terms(alpha_rad[0], fz_n[0], c, mu_scale)
    d1, c1, e1, b1, s1 = _mf_force_terms(alpha_rad[1], fz_n[1], c, mu_scale)
    d2, c2, e2, b2, s2 = _mf_force_terms(alpha_rad[2], fz_n[2], c, mu_scale)
    d3, c3, e3, b3, s3 = _mf_force_terms(alpha_rad[3], fz_n[3], c, mu_scale)
    d4, c4, e4, b4, s4 = _mf_force_terms(alpha_rad[4], fz_n[4], c, mu_scale)
    d5, c5, e5, b5, s5 = _mf_force_terms(alpha_rad[5], fz_n[5], c, mu_scale)
    d6, c6, e6, b6, s6 = _mf_force_terms(alpha_rad[6], fz_n[6], c, mu_scale)
    d7, c7, e7, b7, s7 = _mf_force_terms(alpha_rad[7], fz_n[7], c, mu_scale)
    i0, i1, i2, i3 = atan4((b0, b1, b2, b3))
    i4, i5, i6, i7 = atan4((b4, b5, b6, b7))
    o0, o1, o2, o3 = atan4((b0 - e0 * (b0 - i0), b1 - e1 * (b1 - i1), b2 - e2 * (b2 - i2), b3 - e3 * (b3 - i3)))
    o4, o5, o6, o7 = atan4((b4 - e4 * (b4 - i4), b5 - e5 * (b5 - i5), b6 - e6 * (b6 - i6), b7 - e7 * (b7 - i7)))
    n0, n1, n2, n3 = sin4((c0 * o0, c1 * o1, c2 * o2, c3 * o3))
    n4, n5, n6, n7 = sin4((c4 * o4, c5 * o5, c6 * o6, c7 * o7))
    return (d0 * n0 + s0, d1 * n1 + s1, d2 * n2 + s2, d3 * n3 + s3,
            d4 * n4 + s4, d5 * n5 + s5, d6 * n6 + s6, d7 * n7 + s7)


@kernel(inline="always")
def _trail_terms(alpha_rad, fz_n, c):
    """Load-dependent terms of :func:`mf_pneumatic_trail`: ``(D_t, C_t, B_t a_t, E_t0, B_t C_t a_t)``, with
    ``E_t = E_t0 (1 + q_EZ4 (2/pi) atan(B_t C_t a_t))`` (for ``fz_n > 0``)."""
    fz0 = c[MF_FNOMIN_N] * c[MF_LFZO]
    dfz = (fz_n - fz0) / fz0
    alpha_t = alpha_rad + c[MF_QHZ1] + c[MF_QHZ2] * dfz
    bt = c[MF_QBZ1] + c[MF_QBZ2] * dfz + c[MF_QBZ3] * dfz * dfz
    ct = c[MF_QCZ1]
    dt = fz_n * (c[MF_QDZ1] + c[MF_QDZ2] * dfz) * c[MF_R0_M] / fz0
    et0 = c[MF_QEZ1] + c[MF_QEZ2] * dfz + c[MF_QEZ3] * dfz * dfz
    return dt, ct, bt * alpha_t, et0, bt * ct * alpha_t


@kernel(inline="always")
def _trail_curvature(et0, atan_bcat, c):
    """``E_t`` (at most 1) from ``E_t0`` and ``atan(B_t C_t a_t)`` (:func:`_trail_terms`)."""
    et = et0 * (1.0 + c[MF_QEZ4] * (2.0 / math.pi) * atan_bcat)
    return 1.0 if et > 1.0 else et


@kernel
def mf_pneumatic_trail(alpha_rad, fz_n, c):
    """PAC2002 pneumatic trail ``t`` (m, positive behind the contact centre) of one tyre.

    ``t = D_t cos(C_t atan(B_t a_t - E_t (B_t a_t - atan(B_t a_t)))) cos(alpha)``, ``a_t = alpha + S_Ht``;
    the aligning moment is ``M_z = -t F_y + M_zr``. Zero for ``fz_n <= 0``.
    """
    if fz_n <= 0.0:
        return 0.0
    dt, ct, bat, et0, bcat = _trail_terms(alpha_rad, fz_n, c)
    et = _trail_curvature(et0, math.atan(bcat), c)
    return dt * math.cos(ct * math.atan(bat - et * (bat - math.atan(bat)))) * math.cos(alpha_rad)


@kernel(inline="always")
def _moment_from_trail(alpha_rad, fz_n, fy_n, trail, cos_alpha, c, mu_scale):
    """``M_z = -t F_y + M_zr`` [N m] from the trail ``t`` [m] and ``cos(alpha)`` (for ``fz_n > 0``)."""
    dr0 = c[MF_QDZ6] + c[MF_QDZ7] * (fz_n - c[MF_FNOMIN_N] * c[MF_LFZO]) / (c[MF_FNOMIN_N] * c[MF_LFZO])
    if dr0 == 0.0:
        return -trail * fy_n
    fz0 = c[MF_FNOMIN_N] * c[MF_LFZO]
    dfz = (fz_n - fz0) / fz0
    shy = c[MF_PHY1] + c[MF_PHY2] * dfz
    svy = fz_n * (c[MF_PVY1] + c[MF_PVY2] * dfz) * mu_scale
    q = fz_n / (c[MF_PKY2] * fz0)
    kya = c[MF_PKY1] * fz0 * 2.0 * q / (1.0 + q * q)
    cy = c[MF_PCY1]
    by = kya / (cy * (c[MF_PDY1] + c[MF_PDY2] * dfz) * mu_scale * fz_n)
    alpha_r = alpha_rad + shy + svy / kya
    br = c[MF_QBZ9] / mu_scale + c[MF_QBZ10] * by * cy
    mzr = fz_n * dr0 * c[MF_R0_M] * mu_scale * cos_alpha / math.sqrt(1.0 + (br * alpha_r) ** 2)
    return -trail * fy_n + mzr


@kernel
def mf_moment(alpha_rad, fz_n, fy_n, c, mu_scale):
    """PAC2002 aligning moment (N*m, ISO sign) of one tyre, given its force ``fy_n`` from :func:`mf_force`."""
    if fz_n <= 0.0:
        return 0.0
    trail = mf_pneumatic_trail(alpha_rad, fz_n, c)
    return _moment_from_trail(alpha_rad, fz_n, fy_n, trail, math.cos(alpha_rad), c, mu_scale)


@kernel(inline="always")
def _lane_moment(alpha_rad, fz_n, fy_n, trail, cos_alpha, c, mu_scale):
    """:func:`_moment_from_trail`, 0 for ``fz_n <= 0`` (a lane of :func:`mf_moment4`)."""
    if fz_n <= 0.0:
        return 0.0
    return _moment_from_trail(alpha_rad, fz_n, fy_n, trail, cos_alpha, c, mu_scale)


@kernel
def mf_moment4(alpha_rad, fz_n, fy_n, c, mu_scale):
    """:func:`mf_moment` of four tyres at once (4-tuples of slip angles [rad], loads [N], forces [N]).

    The trail's three ``atan`` and two ``cos`` are four-lane calls (:mod:`scenarios.core.vecmath`): with
    libmvec within a few ulp of :func:`mf_moment`, with the libm lanes bit for bit.
    """
    d0, c0, b0, e0, g0 = _trail_terms(alpha_rad[0], fz_n[0], c)
    d1, c1, b1, e1, g1 = _trail_terms(alpha_rad[1], fz_n[1], c)
    d2, c2, b2, e2, g2 = _trail_terms(alpha_rad[2], fz_n[2], c)
    d3, c3, b3, e3, g3 = _trail_terms(alpha_rad[3], fz_n[3], c)
    k0, k1, k2, k3 = atan4((g0, g1, g2, g3))
    e0, e1, e2, e3 = (_trail_curvature(e0, k0, c), _trail_curvature(e1, k1, c), _trail_curvature(e2, k2, c),
                      _trail_curvature(e3, k3, c))
    a0, a1, a2, a3 = atan4((b0, b1, b2, b3))
    o0, o1, o2, o3 = atan4((b0 - e0 * (b0 - a0), b1 - e1 * (b1 - a1), b2 - e2 * (b2 - a2), b3 - e3 * (b3 - a3)))
    n0, n1, n2, n3 = cos4((c0 * o0, c1 * o1, c2 * o2, c3 * o3))
    q0, q1, q2, q3 = cos4(alpha_rad)
    return (_lane_moment(alpha_rad[0], fz_n[0], fy_n[0], d0 * n0 * q0, q0, c, mu_scale),
            _lane_moment(alpha_rad[1], fz_n[1], fy_n[1], d1 * n1 * q1, q1, c, mu_scale),
            _lane_moment(alpha_rad[2], fz_n[2], fy_n[2], d2 * n2 * q2, q2, c, mu_scale),
            _lane_moment(alpha_rad[3], fz_n[3], fy_n[3], d3 * n3 * q3, q3, c, mu_scale))


@kernel
def mf_lateral(alpha_rad, fz_n, c, mu_scale):
    """Lateral force (N) and aligning moment (N*m) of one tyre: ``(F_y, M_z)``, ISO sign."""
    fy = mf_force(alpha_rad, fz_n, c, mu_scale)
    return fy, mf_moment(alpha_rad, fz_n, fy, c, mu_scale)


@kernel
def mf_axle(alpha_rad, fz_left_n, fz_right_n, c, mu_scale):
    """Lateral force and aligning moment of one axle: left tyre plus the mirrored right tyre.

    The right tyre is mounted as the mirror image of the left one, so its characteristic is
    ``F_yR(alpha) = -F_y(-alpha)`` and ``M_zR(alpha) = -M_z(-alpha)``.

    Returns:
        (axle F_y in N, axle M_z in N*m), ISO sign.
    """
    fl, ml = mf_lateral(alpha_rad, fz_left_n, c, mu_scale)
    fr, mr = mf_lateral(-alpha_rad, fz_right_n, c, mu_scale)
    return fl - fr, ml - mr


def axle_slopes(fz_axle_n: float, c: np.ndarray, mu_scale: float) -> tuple[float, float]:
    """Cornering and aligning stiffness of a symmetric axle at zero slip (N/rad, N*m/rad).

    Central difference of :func:`mf_axle` with step 1e-6 rad: the truncation error is of order
    (1e-6)^2 times the relative curvature, far below 1e-9, and the round-off about 1e-10 relative.
    Cornering stiffness is returned positive (``F_y = -C * alpha``), aligning stiffness positive
    (``M_z = +C_M * alpha``).
    """
    h = 1e-6
    half = 0.5 * fz_axle_n
    fp, mp = mf_axle(h, half, half, c, mu_scale)
    fm, mm = mf_axle(-h, half, half, c, mu_scale)
    return -(fp - fm) / (2.0 * h), (mp - mm) / (2.0 * h)
