"""Load path and turret: symmetry, signs, elevation, P x F, turret modes."""

import math

import numpy as np
import pytest

import firing
from firing.loadpath import FX, FY, FZ, MX, MY, MZ

F = 4.0e5
GEO = firing.geometry(
    ring_centre_x_m=0.5, ring_centre_y_m=0.0, ring_centre_z_m=0.9, trunnion_forward_m=0.0, trunnion_height_m=0.0
)


def loads(az, el, p=(0.5, 0.0, 0.9)):
    return firing.cg_loads(F, az, el, *p)


def test_forward_and_rear_shots():
    fwd, rear = loads(0.0, 0.0), loads(math.pi, 0.0)
    assert fwd[FX] == pytest.approx(-F) and rear[FX] == pytest.approx(F)
    for v in (fwd, rear):  # trunnion on the centre line: no side force, no yaw or roll moment
        assert abs(v[FY]) < 1e-9 * F and abs(v[MZ]) < 1e-9 * F and abs(v[MX]) < 1e-9 * F
    assert fwd[MY] == pytest.approx(0.9 * -F)  # rearward force above the CG pitches nose up (My < 0)


def test_broadside_left_right_symmetry():
    left, right = loads(math.pi / 2, 0.0), loads(-math.pi / 2, 0.0)
    assert left[FY] == pytest.approx(-F) and right[FY] == pytest.approx(F)
    np.testing.assert_allclose(left[[FY, MX, MZ]], -right[[FY, MX, MZ]], rtol=1e-12)
    np.testing.assert_allclose(left[[FX, FZ, MY]], right[[FX, FZ, MY]], atol=1e-9 * F)
    assert left[MZ] == pytest.approx(-0.5 * F)  # x_t F_y: gun left, trunnion ahead -> yaw right
    assert left[MX] == pytest.approx(0.9 * F)  # pushed right above the CG: right side down (ISO +)


@pytest.mark.parametrize("el", [0.0, 0.2, -0.1, 0.5])
def test_elevation_scales_horizontal_force_by_cosine(el):
    for az in np.linspace(-math.pi, math.pi, 13):
        v = loads(az, el)
        assert math.hypot(v[FX], v[FY]) == pytest.approx(F * math.cos(el), rel=1e-12)
        assert v[FZ] == pytest.approx(-F * math.sin(el), abs=1e-9 * F)


def test_moments_are_p_cross_f():
    rng = np.random.default_rng(3)  # seeded: reproducible sample of geometries
    for _ in range(50):
        az, el = rng.uniform(-math.pi, math.pi), rng.uniform(-0.2, 0.6)
        p = rng.uniform(-2, 2, 3)
        v = firing.cg_loads(F, az, el, *p)
        force = -F * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        np.testing.assert_allclose(v[:3], force, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(v[3:], np.cross(p, force), rtol=1e-12, atol=1e-6)


def test_turret_modes():
    fixed = firing.fixed_turret(GEO, 3 * math.pi, 0.1)
    az, el = firing.turret_angles(5.0, 1.0, fixed)
    assert az == pytest.approx(-math.pi) and el == 0.1
    stab = firing.stabilised_turret(GEO, 0.3, 0.05)
    for heading in (-0.4, 0.0, 0.25, 7.0):
        az, _ = firing.turret_angles(0.0, heading, stab)
        assert math.cos(az) == pytest.approx(math.cos(0.3 - heading)) and math.sin(az) == pytest.approx(
            math.sin(0.3 - heading)
        )
    offset = firing.geometry(
        ring_centre_x_m=0.5, ring_centre_y_m=0.1, ring_centre_z_m=0.9, trunnion_forward_m=0.6, trunnion_height_m=0.3
    )
    x, y, z = firing.trunnion_position(math.pi / 2, firing.fixed_turret(offset, 0.0, 0.0))
    assert (x, y, z) == pytest.approx((0.5, 0.7, 1.2))


def test_scheduled_turret_respects_rate_limits_and_shortest_path():
    rate = math.radians(30.0)
    sched = firing.scheduled_turret(
        GEO, [(0.0, 0.0, 0.0), (1.0, math.radians(170), 0.2), (4.0, math.radians(-170), 0.0)], rate, 0.1
    )
    ts = np.linspace(0.0, 8.0, 8001)
    angles = np.array([firing.turret_angles(t, 0.0, sched) for t in ts])
    az = np.unwrap(angles[:, 0])
    assert np.max(np.abs(np.diff(az))) / (ts[1] - ts[0]) <= rate * (1 + 1e-9)
    assert np.max(np.abs(np.diff(angles[:, 1]))) / (ts[1] - ts[0]) <= 0.1 * (1 + 1e-9)
    assert az[ts.searchsorted(1.0)] == pytest.approx(0.0)
    assert az[ts.searchsorted(3.9)] == pytest.approx(math.radians(87), abs=1e-3)  # still slewing at 30 deg/s
    # from ~87 deg to -170 deg the short way is through 180 (about 103 deg more, 3.4 s): reached by 7.5 s
    assert math.degrees(angles[ts.searchsorted(7.5), 0]) == pytest.approx(-170.0, abs=1e-6)
    assert angles[ts.searchsorted(3.0), 1] == pytest.approx(0.2)
    with pytest.raises(firing.catalogue.ParameterError, match="azimuth_rate_rad_s"):
        firing.scheduled_turret(GEO, [(0.0, 0.0, 0.0)], 0.0, 0.1)


def test_firing_loads_composes_recoil_turret_and_load_path():
    gun = firing.load_gun("105mm_class")
    r = firing.pulse_recoil(gun, shot_times_s=(0.0,))
    stab = firing.stabilised_turret(GEO, math.pi / 2, 0.0)
    for t, heading in ((0.02, 0.0), (0.01, 0.3)):
        az, el = firing.turret_angles(t, heading, stab)
        expected = firing.cg_loads(firing.recoil_force(t, r), az, el, *firing.trunnion_position(az, stab))
        np.testing.assert_array_equal(firing.firing_loads(t, heading, r, stab), expected)
