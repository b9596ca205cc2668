"""Recoil sources: pulse areas, recoil-mechanism momentum/energy/stroke, measured tables, catalogue."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

import firing
from firing.catalogue import GunParams
from scenarios.core.parameters import ParameterError, validate_model

GUN_105 = firing.load_gun("105mm_class")
GUN_30 = firing.load_gun("30mm_class")


def test_catalogue_values_and_design_figures():
    assert firing.list_guns() == ["105mm_class", "30mm_class"]
    for name in firing.list_guns():
        _, sources = firing.load_gun_with_sources(name)
        assert all(s.strip() for s in sources.values())
    # DESIGN.md §5 (estimates): about 16.6 kN s (105 mm, no muzzle brake), about 0.6 kN s (30 mm);
    # "about" -> 2 % and 5 %.
    assert GUN_105.transmitted_impulse_ns == pytest.approx(16.6e3, rel=0.02)
    assert GUN_105.muzzle_brake_impulse_ns == 0.0
    assert GUN_30.transmitted_impulse_ns == pytest.approx(0.6e3, rel=0.05)
    assert GUN_30.automatic and GUN_30.round_interval_s == pytest.approx(0.3)
    with pytest.raises(ParameterError, match="did you mean '30mm_class'"):
        firing.load_gun("30mm_clas")


def gun_with(**changes):
    data = GUN_105.model_dump()
    for k, v in changes.items():
        if k.startswith("mechanism."):
            data["mechanism"][k.split(".")[1]] = v
        else:
            data[k] = v
    return validate_model(GunParams, data, "gun")


def test_bad_gun_values_name_the_field():
    with pytest.raises(ParameterError, match="recoiling_mass_kg"):
        gun_with(recoiling_mass_kg=-5.0)
    with pytest.raises(ParameterError, match="brake_design_stroke_m"):
        gun_with(**{"mechanism.brake_design_stroke_m": 0.5})
    with pytest.raises(ParameterError, match="muzzle_brake_impulse_fraction"):
        gun_with(muzzle_brake_impulse_fraction=1.2)


@pytest.mark.parametrize("shape,duration", [("half_sine", 0.04), ("trapezoid", 0.045), ("trapezoid", 0.01)])
def test_pulse_area_is_the_transmitted_impulse(shape, duration):
    r = firing.pulse_recoil(GUN_105, shot_times_s=(0.2,), shape=shape, duration_s=duration)
    breaks = [0.2, 0.2 + GUN_105.pulse_rise_time_s, 0.2 + duration - GUN_105.pulse_rise_time_s, 0.2 + duration]
    area = quad(lambda t: firing.recoil_force(t, r), 0.1, 0.4, points=breaks, limit=200, epsabs=1e-9)[0]
    assert area == pytest.approx(GUN_105.transmitted_impulse_ns, rel=1e-9)  # quad on smooth pieces
    assert firing.recoil_force(0.199, r) == 0.0 and firing.recoil_force(0.2 + duration + 1e-6, r) == 0.0
    peak = max(firing.recoil_force(t, r) for t in np.linspace(0.2, 0.2 + duration, 2001))
    closed = (
        GUN_105.transmitted_impulse_ns * math.pi / (2 * duration)
        if shape == "half_sine"
        else GUN_105.transmitted_impulse_ns / (duration - GUN_105.pulse_rise_time_s)
    )
    assert peak == pytest.approx(closed, rel=1e-6)  # grid hits the plateau / within 1e-6 of the sine top


def test_trapezoid_105_is_about_400_kn_for_about_40_ms():
    r = firing.pulse_recoil(GUN_105)
    peak = firing.recoil_force(0.02, r)
    assert peak == pytest.approx(400e3, rel=0.1)  # DESIGN.md §5 "about 400 kN for about 40 ms"


def test_burst_is_a_train_of_rounds():
    times = firing.burst_times(1.0, 5, GUN_30.rate_of_fire_rounds_per_min)
    np.testing.assert_allclose(np.diff(times), 0.3, rtol=1e-12)
    r = firing.pulse_recoil(GUN_30, shot_times_s=times)
    grid = np.linspace(0.9, 2.5, 160001)
    force = np.array([firing.recoil_force(t, r) for t in grid])
    # trapezoid rule on 1e-5 s over a 12 ms half-sine: relative error ~(pi h/T)^2/12 < 1e-6
    assert np.trapezoid(force, grid) == pytest.approx(5 * GUN_30.transmitted_impulse_ns, rel=1e-6)
    with pytest.raises(ParameterError, match="rounds"):
        firing.burst_times(0.0, 0, 200.0)


@pytest.fixture(scope="module")
def mech_105():
    return firing.mechanism_recoil(GUN_105, shot_times_s=(0.0,))


def test_gas_force_area_is_free_recoil_impulse():
    tb = GUN_105.mechanism.in_bore_time_s
    inbore = quad(lambda t: firing.gas_force(t, GUN_105), 0, tb, epsabs=1e-9)[0]
    after = quad(lambda t: firing.gas_force(t, GUN_105), tb, 1.0, epsabs=1e-9, limit=200)[0]
    assert inbore == pytest.approx(GUN_105.in_bore_impulse_ns, rel=1e-9)
    assert inbore + after == pytest.approx(GUN_105.free_recoil_impulse_ns, rel=1e-9)


@pytest.mark.parametrize("brake", [0.0, 0.1, 0.3])
def test_mechanism_transmits_free_recoil_minus_muzzle_brake(brake):
    # Momentum: the recoiling mass starts and ends at rest, so int F_trunnion = int F_gas
    # = I_free (1 - eta). Acceptance 2 %; the ODE (rtol 1e-9) gives far better.
    gun = gun_with(muzzle_brake_impulse_fraction=brake)
    table, res = firing.mechanism_recoil(gun)
    expected = gun.free_recoil_impulse_ns * (1 - brake)
    assert res.transmitted_impulse_ns == pytest.approx(expected, rel=0.02)
    assert res.transmitted_impulse_ns == pytest.approx(expected, rel=1e-6)
    # the tabulated history the loop interpolates (5e-5 s grid): within 0.1 %
    assert table.impulse_ns == pytest.approx(expected, rel=1e-3)
    assert 0.0 < res.max_recoil_m < gun.recoil_stroke_m  # stops within the stroke
    assert abs(res.final_displacement_m) < 1e-3 and abs(res.final_velocity_m_s) < 1e-3  # back in battery


def test_mechanism_energy_balance_and_pull(mech_105):
    table, res = mech_105
    # work of the gas until maximum recoil = brake + recuperator + stop energy (exact integrals
    # carried as ODE states; residual is solver error, 1e-6 relative)
    total = res.brake_energy_recoil_j + res.recuperator_energy_j + res.stop_energy_recoil_j
    assert res.recoil_energy_j == pytest.approx(total, rel=1e-6)
    assert res.brake_energy_recoil_j > 0.9 * res.recoil_energy_j  # the brake takes the recoil energy
    # order of DESIGN.md §5: a few hundred kN for a few tens of ms
    assert 300e3 < res.peak_force_n < 700e3
    assert 0.02 < res.time_of_max_recoil_s < 0.08
    assert firing.recoil_force(-1e-3, table) == 0.0 and firing.recoil_force(1.0, table) == pytest.approx(
        0.0, abs=10.0
    )  # 1e-8 m settling x 2e8 N/m stop


def test_30mm_mechanism_is_back_in_battery_before_next_round():
    table, res = firing.mechanism_recoil(GUN_30, t_end_s=GUN_30.round_interval_s)
    assert res.max_recoil_m < GUN_30.recoil_stroke_m
    assert abs(res.final_displacement_m) < 1e-3
    assert res.transmitted_impulse_ns == pytest.approx(GUN_30.transmitted_impulse_ns, rel=1e-6)


def test_measured_csv_with_units(tmp_path):
    path = tmp_path / "shot.csv"
    t_ms = np.linspace(0.0, 40.0, 81)
    f_kn = 400.0 * np.sin(np.pi * t_ms / 40.0)
    path.write_text("force_kn,time_ms\n" + "".join(f"{f},{t}\n" for t, f in zip(t_ms, f_kn, strict=True)))
    r = firing.load_measured_recoil(path, shot_times_s=(1.0,))
    assert firing.recoil_force(1.02, r) == pytest.approx(400e3, rel=1e-12)
    assert r.impulse_ns == pytest.approx(np.trapezoid(f_kn * 1e3, t_ms * 1e-3), rel=1e-12)
    # the loop's linear interpolation integrates to the same trapezoid area
    fine = np.linspace(0.99, 1.05, 60001)
    assert np.trapezoid([firing.recoil_force(t, r) for t in fine], fine) == pytest.approx(r.impulse_ns, rel=1e-6)


@pytest.mark.parametrize(
    "text,match",
    [
        ("time_s,force_lbf\n0,1\n1,2\n", "force_lbf"),
        ("time_s,force_n,extra\n0,1,2\n", "extra"),
        ("time_s,time_ms\n0,1\n", "exactly one"),
        ("time_s,force_n\n0,1\n0,2\n", "increase strictly"),
        ("time_s,force_n\n0,1\n1,abc\n", "line 3"),
        ("time_s,force_n\n0,1\n", ">= 2"),
        ("", "empty"),
    ],
)
def test_measured_csv_errors(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ParameterError, match=match):
        firing.load_measured_recoil(path)
