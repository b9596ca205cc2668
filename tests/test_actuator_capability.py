"""The SIL actuator's capability (steering.capability, foma actuator) against closed forms and its own linearisation."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from scenarios.apps import cli
from scenarios.outputs.runfolder import OUTPUT_MARKER
from scenarios.runtime.capability import actuator_numerics, capability_warnings
from scenarios.runtime.resolve import load_resolved
from steering import capability as C
from steering import plant as P

FLAGSHIP = "broadside_105mm_8x8"
#: the flagship on its sized steering and on the paper's (piston flow on / off, two valves, two cascades)
FLAGSHIPS = (FLAGSHIP, "broadside_105mm_8x8_paper_steering")


@pytest.fixture(scope="module", params=FLAGSHIPS)
def flagship(request):
    res = load_resolved(request.param)
    plant, cascade, k_al, substeps = actuator_numerics(res)
    return res, plant, cascade, k_al, substeps


def series_compliance(res) -> float:
    """Closed form [rad/(N m)]: K_fw in parallel with K_SL in series with the worm's support (column held).

    Statics of steering.plant with the column at rest: the linkage balance
    eta_f g (T_tr + T_a) = eta_b W / N_M, T_tr = -K_tr g y_L, T_a = -K_a g y_L, gives the linkage angle
    y_L / N_M the stiffness K_col = (eta_f / eta_b) (N_M g)^2 (K_tr + K_a) against the bushing torque W.
    K_a is the assist torque per valve twist of the linearised valve at neutral: with no piston flow the
    chamber balances give d(P_l - P_r)/d(twist) = 2 alpha q0 / (A0 q'), q0 = f(dp0) and q' = f'(dp0)
    the regularised orifice law at the neutral drop dp0, A0 the neutral metering area, alpha its slope.
    """
    p = res.plant
    x0 = P.neutral_state(p.numeric())
    dp0 = 0.5 * (x0[P.X_SUPPLY_PRESSURE] - p.return_pressure_pa)
    k = p.orifice_discharge_coefficient * math.sqrt(2.0 / p.fluid_density_kg_m3)
    pt2 = p.orifice_transition_pressure_pa ** 2
    f0 = k * dp0 / (dp0 * dp0 + pt2) ** 0.25
    f1 = k * (0.5 * dp0 * dp0 + pt2) / (dp0 * dp0 + pt2) ** 1.25
    cv = p.valve_closing_twist_rad
    s0 = 0.1 * math.log(2.0)  # softplus(0) of scale 0.1 cv, over cv
    a0 = p.orifice_area_leak_m2 + (p.orifice_area_max_m2 - p.orifice_area_leak_m2) / (1.0 + s0 * s0)
    alpha = (p.orifice_area_max_m2 - p.orifice_area_leak_m2) * 2.0 * s0 / (1.0 + s0 * s0) ** 2 * 0.5 / cv
    k_assist = p.piston_lever_m_per_rad * p.piston_area_m2 * 2.0 * alpha * f0 / (a0 * f1)
    ratio = p.worm_rad_per_linkage_m * p.linkage_ratio_m_per_rad
    k_col = p.forward_efficiency / p.backward_efficiency * ratio ** 2 * (p.torsion_bar_stiffness_nm_per_rad + k_assist)
    k_series = 1.0 / (1.0 / p.linkage_stiffness_nm_per_rad + 1.0 / k_col)
    return 1.0 / (p.wheel_stiffness_nm_per_rad + k_series)


def test_static_compliance_is_the_series_spring_closed_form(flagship):
    """Tolerance 1e-7 relative (measured 2e-11): the static path is linear at rest to far below that, so
    what is left is the Jacobian's central differences (relative step 1e-9: at most 3e-7 truncation on
    the valve entries, which the series K_SL dilutes 1500 times, and about 1e-9 round-off). The worm's
    support (K_col) moves the figure by 7e-4, so the closed form without it fails."""
    res, plant, *_ = flagship
    got = C.static_compliance(plant)
    want = series_compliance(res)
    assert got == pytest.approx(want, rel=1e-7)
    linkage_only = 1.0 / (res.plant.linkage_stiffness_nm_per_rad + res.plant.wheel_stiffness_nm_per_rad)
    assert abs(got / linkage_only - 1.0) > 1e-4


def test_linear_closed_loop_matches_the_small_sine_response(flagship):
    """Gain within 1e-4 relative and phase within 1e-4 rad at 1e-5 rad amplitude (measured: 6e-6, 8e-6).

    The linear model is the loop's tick in linear form (zero-order hold of voltage and spring moment,
    the cascade's exact matrices), so what is left is: the friction and valve nonlinearity, of relative
    size (amplitude / band)^2 (the residual stops changing below 1e-5 rad amplitude); the RK4 sub-steps
    against the exact hold (2e-10 rad per degree, foma validate's convergence block); the 0.64 s
    closed-loop mode's transient after 8 s (e^-12); the curvature of the 100 s integrator mode over the
    window, which the fitted drift leaves. The tolerance is ten times the largest measured residual.
    """
    _, plant, cascade, k_al, substeps = flagship
    sys = C.linear_closed_loop(plant, cascade, k_al)
    freqs = np.array([0.5, 2.0, 5.0])
    lin = C.linear_gain(sys, freqs)
    for f, g_lin in zip(freqs, lin, strict=True):
        g = C.sine_response(float(f), 1e-5, k_al, plant, cascade, substeps, settle_s=8.0)
        assert abs(g) / abs(g_lin) == pytest.approx(1.0, abs=1e-4), f"{f} Hz gain"
        assert abs(np.angle(g / g_lin)) < 1e-4, f"{f} Hz phase"


def test_loaded_slew_is_below_the_unloaded_slew(flagship):
    _, plant, cascade, k_al, substeps = flagship
    loaded, _ = C.slew(C.SLEW_STEP_RAD, k_al, plant, cascade, substeps)
    free, _ = C.slew(C.SLEW_STEP_RAD, 0.0, plant, cascade, substeps)
    assert 0.0 < loaded < free


def test_minus_3db_interpolation_is_exact_on_a_log_linear_gain():
    """A gain falling 6 dB per octave from 0 dB at 1 Hz crosses -3 dB at 2^0.5 Hz."""
    f = np.array([0.5, 1.0, 2.0, 4.0])
    gain = 10.0 ** (-6.0 * np.log2(np.maximum(f, 1.0)) / 20.0)
    assert C.minus_3db_from_points(f, gain) == pytest.approx(math.sqrt(2.0), rel=1e-12)
    assert C.minus_3db_from_points(f[:2], gain[:2]) is None


def test_command_writes_json_and_figure(tmp_path, capsys):
    out = tmp_path / "act"
    assert cli.main(["actuator", FLAGSHIP, "--out", str(out)]) == 0
    data = json.loads((out / "actuator.json").read_text())
    assert (out / "actuator.png").stat().st_size > 0
    assert sorted(p.name for p in out.iterdir()) == [OUTPUT_MARKER, "actuator.json", "actuator.png"]
    for key in ("written_by", "scenario", "aligning_stiffness_nm_per_rad", "steps", "steps_unloaded",
                "slew_rate_loaded_rad_s", "slew_rate_unloaded_rad_s", "frequency_response", "bandwidth_minus_3db_hz",
                "bandwidth_minus_3db_linear_hz", "static_compliance_rad_per_nm", "shot_moment_peak_nm",
                "shot_deflection_rad", "shot_deflection_static_rad"):
        assert key in data, key
    assert [s["step_rad"] for s in data["steps"]] == pytest.approx(list(C.STEP_SIZES_RAD))
    assert set(data["steps"][0]) == {"step_rad", "rise_time_10_90_s", "overshoot_pct", "settling_time_2pct_s",
                                     "time_to_63pct_s", "rail_share", "peak_rate_rad_s"}
    assert "slew" in capsys.readouterr().out
    assert cli.main(["actuator", FLAGSHIP, "--out", str(out)]) == 0  # its own folder is replaced


@pytest.mark.parametrize("case", ["missing_scenario", "foreign_folder", "file_in_the_way"])
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, case):
    out = tmp_path / "act"
    scenario = FLAGSHIP
    if case == "missing_scenario":
        scenario = str(tmp_path / "nope.yaml")
    elif case == "foreign_folder":
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    else:
        out.write_text("mine")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert cli.main(["actuator", scenario, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("foma actuator: error:")
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_foma_run_warns_only_for_limits_beyond_the_actuator():
    base = {"slew_rate_loaded_rad_s": 0.08, "slew_reached_loaded_rad": 0.08, "rate_limit_rad_s": 0.08,
            "angle_limit_rad": 0.07}
    assert capability_warnings(base) == []
    fast = capability_warnings({**base, "rate_limit_rad_s": 0.35})
    assert len(fast) == 1 and "limits.rate_rad_s = 20.1 deg/s" in fast[0]
    wide = capability_warnings({**base, "angle_limit_rad": 0.1})
    assert len(wide) == 1 and "limits.angle_rad" in wide[0]


def test_shot_deflection_agrees_with_the_coupled_loop(flagship):
    """Against the full loop's driver_only run (nonlinear vehicle and tyres, relaxed aligning moment fed back):
    the peak of wheel angle minus command in the 3 s after the shot. Tolerance 6 %: the capability's
    vehicle is linear and its wheel's deflection does not move the vehicle, and in the loop the driver's
    own steering adds its tracking error to the deflection (measured: 0.2 % paper steering, 4.3 % sized)."""
    from scenarios.runtime.capability import scenario_capability
    from scenarios.runtime.columns import COL
    from scenarios.runtime.compose import build_closed_loop, simulate

    res = flagship[0]
    variant = next(v for v in res.variants if v.name == "driver_only")
    traces = simulate(build_closed_loop(res, variant, {}))
    t = traces[:, COL["time_s"]]
    shot = float(res.shot_times_s[0])
    window = (t >= shot) & (t <= shot + 3.0)
    error = traces[window, COL["wheel_angle_rad"]] - traces[window, COL["wheel_angle_cmd_rad"]]
    assert scenario_capability(res).shot_deflection_rad == pytest.approx(float(np.abs(error).max()), rel=0.06)
