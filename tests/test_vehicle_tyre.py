"""PAC2002 Magic Formula: hand-evaluated reference values and the stiffness/trail facts of DESIGN.md §4."""

import math

import numba
import numpy as np
import pytest

from scenarios.core import vecmath
from vehicle import tyre
from vehicle.params import TyreParams, load_tyre_coefficients

SET = "goodyear_335_65r22_5_g275"
FZ0 = 21674.0


def coefficient_array(lfzo=1.0):
    return TyreParams(model="magic_formula", coefficient_set=SET, nominal_load_scale=lfzo,
                      road_friction_scale=1.0, relaxation_length_m=0.75,
                      relaxation_enabled=False).coefficient_array()


def hand_mf(alpha, fz, mu=1.0):
    """PAC2002 pure lateral slip written out term by term from the published coefficients (camber 0)."""
    pcy1, pdy1, pdy2, pey1, pey2 = 1.2742, -0.73151, 0.10076, 0.069355, -0.045834
    pky1, pky2, phy1, pvy1 = -12.265, 2.3291, 4.1814e-3, 7.8979e-3
    qbz1, qbz2, qbz3, qbz9, qcz1 = 10.231, -2.8746, -9.9609, 0.5, 1.4
    qdz1, qdz2, qdz6, qdz7 = 0.079179, -0.024616, -2.2134e-3, -1.0696e-3
    qez1, qez2, qez3, qez4, qhz1, qhz2 = -0.20626, -0.58411, -3.2451, 0.45327, 1.2666e-3, -6.9367e-3
    r0 = 0.4987
    dfz = (fz - FZ0) / FZ0
    shy = phy1
    svy = fz * pvy1 * mu
    ay = alpha + shy
    dy = (pdy1 + pdy2 * dfz) * mu * fz
    ey = pey1 + pey2 * dfz
    kya = pky1 * FZ0 * math.sin(2 * math.atan(fz / (pky2 * FZ0)))
    by = kya / (pcy1 * dy)
    fy = dy * math.sin(pcy1 * math.atan(by * ay - ey * (by * ay - math.atan(by * ay)))) + svy
    at = alpha + qhz1 + qhz2 * dfz
    bt = qbz1 + qbz2 * dfz + qbz3 * dfz ** 2
    dt = fz * (qdz1 + qdz2 * dfz) * r0 / FZ0
    et = min((qez1 + qez2 * dfz + qez3 * dfz ** 2) * (1 + qez4 * 2 / math.pi * math.atan(bt * qcz1 * at)), 1.0)
    t = dt * math.cos(qcz1 * math.atan(bt * at - et * (bt * at - math.atan(bt * at)))) * math.cos(alpha)
    ar = alpha + shy + svy / kya
    mzr = fz * (qdz6 + qdz7 * dfz) * r0 * mu * math.cos(math.atan(qbz9 / mu * ar)) * math.cos(alpha)
    return fy, -t * fy + mzr


# Reference points span the fit's load range (10.75-30.6 kN) and slips from the linear range to
# beyond the force peak, on both sides (the curve is not odd because of the offsets).
POINTS = [(fz, a) for fz in (10752.0, 21674.0, 30578.0) for a in (-0.2, -0.05, -0.01, 0.0, 0.004, 0.03, 0.12)]


@pytest.mark.parametrize("fz,alpha", POINTS)
def test_matches_hand_evaluation(fz, alpha):
    # Same formula evaluated in a different order: agreement to a few ulp; 1e-12 relative leaves
    # room for the atan/sin round-off, and 1e-9 N absolute for the zero crossings.
    fy, mz = tyre.mf_lateral(alpha, fz, coefficient_array(), 1.0)
    fy_ref, mz_ref = hand_mf(alpha, fz)
    assert fy == pytest.approx(fy_ref, rel=1e-12, abs=1e-9)
    assert mz == pytest.approx(mz_ref, rel=1e-12, abs=1e-9)


@numba.njit
def _eight_lane_and_scalar(alpha, fz, c, mu):
    lanes = np.empty_like(alpha)
    scalar = np.empty_like(alpha)
    for i in range(0, alpha.size, 8):
        out = tyre.mf_force8(
            (alpha[i], alpha[i + 1], alpha[i + 2], alpha[i + 3], alpha[i + 4], alpha[i + 5], alpha[i + 6],
             alpha[i + 7]),
            (fz[i], fz[i + 1], fz[i + 2], fz[i + 3], fz[i + 4], fz[i + 5], fz[i + 6], fz[i + 7]), c, mu)
        for j in range(8):
            lanes[i + j] = out[j]
            scalar[i + j] = tyre.mf_force(alpha[i + j], fz[i + j], c, mu)
    return lanes, scalar


def test_eight_tyre_force_is_the_scalar_force():
    # mf_force8 evaluates the same terms as mf_force, eight tyres side by side: with the libm lanes the
    # same libm calls (bit for bit); with libmvec's atan and sin, each within 4 ulp, the force is within
    # a few ulp (1e-13 relative leaves a factor 20 over three chained calls, 1e-9 N the zero crossings)
    rng = np.random.default_rng(2)
    alpha = rng.normal(0.0, 0.15, 40_000)
    fz = rng.uniform(-5e3, 6e4, 40_000)
    fz[::7] = 0.0  # lifted wheels (fz <= 0) carry exactly nothing
    for mu in (1.0, 0.4):
        lanes, scalar = _eight_lane_and_scalar(alpha, fz, coefficient_array(), mu)
        if vecmath.backend() == "libm":
            np.testing.assert_array_equal(lanes, scalar)
        else:
            np.testing.assert_allclose(lanes, scalar, rtol=1e-13, atol=1e-9)
        assert np.all(lanes[fz <= 0.0] == 0.0)


@numba.njit
def _four_moments_and_scalar(alpha, fz, c, mu):
    lanes = np.empty_like(alpha)
    scalar = np.empty_like(alpha)
    for i in range(0, alpha.size, 4):
        fy = (tyre.mf_force(alpha[i], fz[i], c, mu), tyre.mf_force(alpha[i + 1], fz[i + 1], c, mu),
              tyre.mf_force(alpha[i + 2], fz[i + 2], c, mu), tyre.mf_force(alpha[i + 3], fz[i + 3], c, mu))
        out = tyre.mf_moment4((alpha[i], alpha[i + 1], alpha[i + 2], alpha[i + 3]),
                              (fz[i], fz[i + 1], fz[i + 2], fz[i + 3]), fy, c, mu)
        for j in range(4):
            lanes[i + j] = out[j]
            scalar[i + j] = tyre.mf_moment(alpha[i + j], fz[i + j], fy[j], c, mu)
    return lanes, scalar


@pytest.mark.parametrize("symmetric", [False, True], ids=["published", "symmetrised"])
def test_four_tyre_moment_is_the_scalar_moment(symmetric):
    # as the force: bit for bit with the libm lanes; with libmvec's atan and cos (within 4 ulp each) a few
    # ulp of the moment (1e-12 relative over five chained calls, 1e-9 N m at the zero crossings). The
    # published set has the residual moment (q_DZ6, q_DZ7), the symmetrised one not.
    rng = np.random.default_rng(3)
    alpha = rng.normal(0.0, 0.15, 40_000)
    fz = rng.uniform(-5e3, 6e4, 40_000)
    fz[::7] = 0.0
    c = tyre.symmetrised(coefficient_array()) if symmetric else coefficient_array()
    for mu in (1.0, 0.4):
        lanes, scalar = _four_moments_and_scalar(alpha, fz, c, mu)
        if vecmath.backend() == "libm":
            np.testing.assert_array_equal(lanes, scalar)
        else:
            np.testing.assert_allclose(lanes, scalar, rtol=1e-12, atol=1e-9)
        assert np.all(lanes[fz <= 0.0] == 0.0)


def test_coefficient_file_is_the_published_set():
    coeffs, sources = load_tyre_coefficients(SET)
    assert coeffs.fnomin_n == FZ0 and coeffs.pky1 == -12.265 and coeffs.qdz1 == 0.079179
    assert all(sources[name] for name in sources)


@pytest.mark.parametrize("fz", [10752.0, 21674.0, 30578.0])
def test_slope_at_zero_effective_slip_is_kya(fz):
    # At alpha_y = 0 the derivative of D sin(C atan(B x - E(B x - atan B x))) is exactly B*C*D = K_ya.
    # Central difference with h = 1e-6 rad: truncation ~h^2 * F'''/F' ~ 1e-10, round-off ~1e-9.
    c = coefficient_array()
    a0 = -c[tyre.MF_PHY1]
    h = 1e-6
    slope = (tyre.mf_lateral(a0 + h, fz, c, 1.0)[0] - tyre.mf_lateral(a0 - h, fz, c, 1.0)[0]) / (2 * h)
    kya = -12.265 * FZ0 * math.sin(2 * math.atan(fz / (2.3291 * FZ0)))
    assert slope == pytest.approx(kya, rel=1e-7)


def test_cornering_stiffness_and_trail_at_nominal_load():
    # DESIGN.md §4: about 193 kN/rad per tyre and about 40 mm pneumatic trail at 21.7 kN.
    c = coefficient_array()
    kya = -12.265 * FZ0 * math.sin(2 * math.atan(1 / 2.3291))
    assert -kya == pytest.approx(193e3, rel=0.005)  # "about": DESIGN rounds to 3 digits
    trail_at_zero_slip = tyre.mf_pneumatic_trail(-c[tyre.MF_QHZ1], FZ0, c)
    # at a_t = 0 and dfz = 0: t = D_t cos(alpha) = Q_DZ1 R_0 cos(Q_HZ1)
    assert trail_at_zero_slip == pytest.approx(0.079179 * 0.4987 * math.cos(1.2666e-3), rel=1e-12)
    assert 0.035 < trail_at_zero_slip < 0.045
    # Symmetric axle at 2 x 21.7 kN: cornering stiffness twice the tyre's, aligning stiffness
    # positive (self-aligning) and of size trail x cornering stiffness (within the residual moment).
    c_axle, cm_axle = tyre.axle_slopes(2 * FZ0, c, 1.0)
    assert c_axle == pytest.approx(-2 * kya, rel=5e-3)  # S_Hy = 4 mrad moves the slope point off alpha_y = 0: -0.3 %
    assert cm_axle > 0.0
    assert cm_axle == pytest.approx(trail_at_zero_slip * c_axle, rel=0.1)


def test_peak_force_is_d_and_friction_scales_it():
    # sin(...) reaches 1 because C_y > 1: max |F_y - S_Vy| = |D_y| (grid of 1e-5 rad: error < 1e-6).
    c = coefficient_array()
    alphas = np.linspace(0.0, 0.6, 60001)
    for mu in (1.0, 0.5):
        fy = np.array([tyre.mf_lateral(a, FZ0, c, mu)[0] for a in alphas]) - FZ0 * 7.8979e-3 * mu
        assert np.max(np.abs(fy)) == pytest.approx(0.73151 * mu * FZ0, rel=1e-6)
    # friction scale leaves K_ya unchanged (PAC2002: K_ya has no LMUY): the slope at alpha_y = 0
    # (central difference, see test_slope_at_zero_effective_slip_is_kya) is the same for both.
    h, a0 = 1e-6, -c[tyre.MF_PHY1]
    slopes = [(tyre.mf_lateral(a0 + h, FZ0, c, mu)[0] - tyre.mf_lateral(a0 - h, FZ0, c, mu)[0]) / (2 * h)
              for mu in (1.0, 0.5)]
    assert slopes[1] == pytest.approx(slopes[0], rel=1e-7)


def test_axle_is_odd_and_lifted_wheel_carries_nothing():
    c = coefficient_array()
    for a in (0.001, 0.02, 0.3):
        f, m = tyre.mf_axle(a, 2e4, 2e4, c, 1.0)
        fm, mm = tyre.mf_axle(-a, 2e4, 2e4, c, 1.0)
        assert (fm, mm) == (-f, -m)  # exact: the mirrored right tyre cancels the offsets
        assert f < 0.0  # ISO: positive slip, negative force
    assert tyre.mf_lateral(0.05, 0.0, c, 1.0) == (0.0, 0.0)
    assert tyre.mf_lateral(0.05, -10.0, c, 1.0) == (0.0, 0.0)


def test_nominal_load_scale_scales_the_tyre():
    # LFZO scales FNOMIN: at Fz = LFZO*FNOMIN the scaled tyre has LFZO times the nominal stiffness.
    c1, c2 = coefficient_array(1.0), coefficient_array(2.0)
    k1 = tyre.axle_slopes(2 * FZ0, c1, 1.0)[0]
    k2 = tyre.axle_slopes(4 * FZ0, c2, 1.0)[0]
    assert k2 == pytest.approx(2 * k1, rel=1e-9)
