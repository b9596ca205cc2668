"""foma identify: bad input, the designed command's limits, and the round trip on the bundled example log.

The example log (steering/data/identify_example.csv, studies/identify_example.py) is the emulated paper rig
with link friction +30 %, linkage stiffness -30 % and dead time +30 % (26 ms), encoder quantisation and
logging noise on. The coverage of the intervals over 20 seeded trials is a study
(python -m studies.identify_coverage), not a test: it takes about 10 minutes on 2 cores.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from scenarios.apps.cli import main
from steering.excitation import MAX_COMMAND_RAD, MAX_RATE_RAD_S, candidate_designs
from steering.identification import DEFAULT_FREE_RIG, _features, _gradient_hessian, _surface, check_free
from steering.parameters import load_plant_preset, load_rig_preset
from steering.synthetic_cases import EXAMPLE_SCALES, true_rig

EXAMPLE = Path(__file__).resolve().parents[1] / "steering" / "data" / "identify_example.csv"


def _one_line_error(capsys, argv: list[str], needle: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err


def test_bad_log_gets_the_validate_measured_error(tmp_path, capsys):
    log = tmp_path / "bad.csv"
    log.write_text("time_s,wheel_angle_cmd_deg\n0,1\n", encoding="utf-8")
    _one_line_error(capsys, ["identify", str(log), "--out", str(tmp_path / "p.yaml")], "missing measured column")
    assert not (tmp_path / "p.yaml").exists()


def test_unknown_free_parameter_and_dead_time_without_rig(tmp_path, capsys):
    _one_line_error(capsys, ["identify", str(EXAMPLE), "--free", "bogus", "--out", str(tmp_path / "p.yaml")],
                    "--free: 'bogus'")
    _one_line_error(capsys, ["identify", str(EXAMPLE), "--free", "actuation_dead_time_s", "--out",
                             str(tmp_path / "p.yaml")], "needs --rig-preset")
    _one_line_error(capsys, ["identify", str(EXAMPLE), "--out", str(tmp_path / "p.txt")], "--out")


def test_defaults_and_bounds_inside_the_plausibility_ranges():
    assert check_free([], rig=True) == DEFAULT_FREE_RIG


def test_response_surface_recovers_a_quadratic():
    # an exact quadratic: minimum and Hessian back to round-off (1e-9), zero roughness
    rng = np.random.default_rng(0)
    h = np.array([[4.0, 1.0], [1.0, 2.0]])
    x_min = np.array([0.3, -0.2])
    points = [(x, 7.0 + 0.5 * (x - x_min) @ h @ (x - x_min)) for x in rng.uniform(-1.0, 1.0, (20, 2))]
    surface = _surface(points, np.zeros(2), np.ones(2))
    assert surface.minimum_x() == pytest.approx(x_min, abs=1e-9)
    assert _gradient_hessian(surface.coef, 2)[1] == pytest.approx(h, abs=1e-9)
    assert surface.roughness < 1e-9
    assert _features(np.zeros((1, 2))).shape == (1, 6)


def test_designed_commands_stay_within_the_rig_limits():
    for design in candidate_designs(10.0):
        command = design.command(1e-3)
        # the bound holds by construction; 1e-9 rad is round-off of the sum of two sines
        assert np.max(np.abs(command)) <= MAX_COMMAND_RAD + 1e-9
        # 0.5 % over the analytic peak rate: the finite difference of the fade-in's product
        assert np.max(np.abs(np.diff(command))) / 1e-3 <= MAX_RATE_RAD_S * 1.005


def test_example_log_documents_its_truth():
    rig = true_rig(EXAMPLE_SCALES)
    assert rig.plant.link_coulomb_friction_n == pytest.approx(2210.0)
    assert rig.plant.linkage_stiffness_nm_per_rad == pytest.approx(10850.0)
    assert rig.sensors.dead_ticks == 26


@pytest.mark.slow
def test_round_trip_on_the_example_log(tmp_path, capsys):
    out = tmp_path / "identified.yaml"
    assert main(["identify", str(EXAMPLE), "--rig-preset", "paper_rig", "--out", str(out), "--quiet"]) == 0
    report = json.loads((tmp_path / "identified.identify.json").read_text(encoding="utf-8"))
    est = report["estimates"]
    # tolerances: 10 % for friction and stiffness (the fit's error on this log is under 1 %; the encoder's
    # stick-slip roughness of the response makes the optimum move by a few % between seeds); the dead time to
    # the tick: it is read from the log's voltage, where one tick off costs 30 times the minimum
    # (tests/test_dead_time.py)
    assert est["link_coulomb_friction_n"]["value"] == pytest.approx(2210.0, rel=0.10)
    assert est["linkage_stiffness_nm_per_rad"]["value"] == pytest.approx(10850.0, rel=0.10)
    assert est["actuation_dead_time_s"]["value"] == pytest.approx(0.026, abs=1e-12)
    assert "voltage" in est["actuation_dead_time_s"]["method"]
    assert not report["not_identifiable"]
    # the written presets load and give the identified model
    plant, _ = load_plant_preset(str(out))
    rig_plant, imp, sources = load_rig_preset(str(tmp_path / "identified.rig.yaml"), plant=plant)
    assert "identified from identify_example.csv" in sources["plant_overrides.link_coulomb_friction_n"]
    assert imp.actuation_dead_time_s == pytest.approx(est["actuation_dead_time_s"]["value"])
    # validate --measured on the written presets: its RMS error at most 1.2 times the true parameters', and
    # the same as identify's own "after" figure (one model, one simulation)
    from steering.measured import compare_with_measurement

    check = tmp_path / "check"
    assert main(["validate", "--measured", str(EXAMPLE), "--plant-preset", str(out), "--rig-preset",
                 str(tmp_path / "identified.rig.yaml"), "--out", str(check)]) == 0
    validated = json.loads((check / "measured_comparison.json").read_text(encoding="utf-8"))
    after = validated["rms_error_rad"]
    assert after == pytest.approx(report["table2_metrics"][0]["after"]["rms_error_rad"], rel=1e-12)
    truth, _ = compare_with_measurement(EXAMPLE, true_rig(EXAMPLE_SCALES))
    assert math.isfinite(after) and after <= 1.2 * truth["rms_error_rad"]


@pytest.mark.slow
def test_a_parameter_the_log_cannot_pin_down_is_named_and_kept(tmp_path):
    # the column's 0.3 N m Coulomb friction beside the link's 2210 N (about 20 N m at the column): its interval
    # on the first 3 s of the example log is +-266 %, far over the 50 % rule, so the outcome is not marginal
    short = tmp_path / "short.csv"
    short.write_text("".join(EXAMPLE.read_text(encoding="utf-8").splitlines(keepends=True)[:3001]), encoding="utf-8")
    out = tmp_path / "short.yaml"
    assert main(["identify", str(short), "--rig-preset", "paper_rig", "--free", "link_coulomb_friction_n",
                 "column_coulomb_friction_nm", "--starts", "2", "--out", str(out), "--quiet"]) == 0
    report = json.loads((tmp_path / "short.identify.json").read_text(encoding="utf-8"))
    assert "column_coulomb_friction_nm" in report["not_identifiable"]
    assert report["estimates"]["column_coulomb_friction_nm"]["value"] is None
    plant, sources = load_plant_preset(str(out))
    assert plant.column_coulomb_friction_nm == pytest.approx(0.3)
    assert "not identifiable" in sources["column_coulomb_friction_nm"]


@pytest.mark.slow
def test_open_loop_log_on_the_model_alone():
    # an open-loop log (steering-wheel angle imposed: paper section 3) of the paper plant with kingpin friction
    # +30 %, linkage stiffness -25 %, wheel damping +25 %, exact sensors, 0.2 mrad logging noise, a 90 deg
    # sine plus a 5 deg chirp: the default model-alone set is identified, each interval holding the truth, and
    # the values within 3 % (measured: 0.2 %, 0.01 %, 0.001 %; the smooth model without a rig's stick-slip)
    from steering.experiments import preset_setup
    from steering.identification import DEFAULT_FREE_PLANT, identify, with_values
    from steering.simulate import simulate_open_loop

    base = preset_setup("paper").setup
    truth = {"wheel_coulomb_friction_nm": 8.0 * 1.3, "linkage_stiffness_nm_per_rad": 15500.0 * 0.75,
             "wheel_damping_nm_s_per_rad": 150.0 * 1.25}
    t = np.arange(6000) * 1e-3
    chirp = np.sin(2 * math.pi * (2 * t + 0.5 * t**2))
    sw = math.radians(90.0) * np.sin(2 * math.pi * 0.5 * t) + math.radians(5.0) * chirp
    traces = simulate_open_loop(sw, with_values(base, truth).plant.numeric(), 1e-3)
    rng = np.random.default_rng(0)
    log = {"time_s": t, "input_kind": "steering_wheel_angle", "input_rad": sw,
           "wheel_angle_rad": traces["wheel_angle_rad"] + rng.normal(0.0, 2e-4, t.size),
           "column_angle_rad": traces["column_angle_rad"] + rng.normal(0.0, 2e-4, t.size)}
    result = identify([log], base, DEFAULT_FREE_PLANT)
    for name, value in truth.items():
        est = result["estimates"][name]
        assert est["identifiable"], (name, est["reasons"])
        assert est["ci_low"] <= value <= est["ci_high"]
        assert est["value"] == pytest.approx(value, rel=0.03)
