"""Bad scenario input: exit status 2, one line on stderr naming the field, no traceback, no output.

Each case writes a variant of the flagship scenario to a temporary file and runs ``foma run`` (in
process through :func:`scenarios.apps.cli.main`, plus one real console-script run) with ``--out`` pointing
at a folder that must not exist afterwards.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import foma_control
from scenarios.apps.cli import EXIT_BAD_INPUT, main
from scenarios.runtime.schema import LIBRARY_DIR

FLAGSHIP = LIBRARY_DIR / "broadside_105mm_8x8.yaml"


def _flagship() -> dict:
    return yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))


def _write(tmp_path: Path, data: dict | str) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
    return path


def _run_bad(tmp_path: Path, capsys, path: Path | str, command: str = "run") -> str:
    out_dir = tmp_path / "out"
    argv = [command, str(path)] + (["--out", str(out_dir)] if command == "run" else [])
    status = main(argv)
    captured = capsys.readouterr()
    assert status == EXIT_BAD_INPUT
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    assert not out_dir.exists()
    assert not any(p.name.startswith(".out") for p in tmp_path.iterdir()), "temporary output left behind"
    return lines[0]


def _typo(d):
    d["actuator"]["aligning_momnet"] = d["actuator"].pop("aligning_moment")


def _misspelt_required(d):
    d["speed_kmh"] = d.pop("speed_km_h")


def _wrong_type(d):
    d["speed_km_h"] = "fast"


def _out_of_range(d):
    d["turret"]["elevation_deg"] = 120


def _quoted_number(d):
    d["duration_s"] = "10"


def _unknown_preset(d):
    d["vehicle"]["preset"] = "8x8_boxer"


def _not_multiple(d):
    d["controllers"]["overrides"] = {"period_s": 0.0045}


def _shot_off_grid(d):
    d["firing"]["events"][0]["time_s"] = 2.0004


def _unknown_override(d):
    d["controllers"]["overrides"] = {"lqr.max_heading": 0.01}


def _bad_variant(d):
    d["variants"] = ["driver_only", "foma_pdi"]


def _lqr_weights_no_variant_reads(d):
    d["variants"] = ["driver_only", "foma_lqr"]
    d["controllers"]["overrides"] = {"lqr.max_heading_rad": 0.002}


def _pid_wheel_gain_negative(d):
    d["controllers"]["overrides"] = {"pid.wheel_gain": -1.0}


def _late_share_without_window(d):
    d["controllers"]["overrides"] = {"preview.late_share": 0.03, "feedforward.confirm_window_s": 0.0}


CASES = [
    (_typo, ["actuator.aligning_momnet", "unknown key", "aligning_moment"]),
    (_misspelt_required, ["speed_kmh", "unknown key", "did you mean 'speed_km_h'"]),
    (_wrong_type, ["speed_km_h", "number"]),
    (_out_of_range, ["turret.fixed.elevation_deg", "85"]),
    (_quoted_number, ["duration_s", "number"]),
    (_unknown_preset, ["vehicle preset '8x8_boxer'", "8x8_boxer_like"]),
    (_not_multiple, ["controllers.period_s", "multiple"]),
    (_shot_off_grid, ["firing.events.0.time_s", "multiple"]),
    (_unknown_override, ["controllers.overrides.lqr.max_heading", "max_heading_rad"]),
    (_bad_variant, ["variants", "foma_pid"]),
    (_lqr_weights_no_variant_reads, ["controllers.overrides.lqr.max_heading_rad", "lqr_feedback_only"]),
    (_late_share_without_window, ["preview.late_share", "confirm_window_s > 0"]),
    (_pid_wheel_gain_negative, ["controllers.overrides.pid.wheel_gain", "greater than or equal to 0"]),
]


@pytest.mark.parametrize("edit, words", CASES, ids=[c[0].__name__.strip("_") for c in CASES])
def test_bad_field_is_named(tmp_path, capsys, edit, words):
    data = _flagship()
    edit(data)
    line = _run_bad(tmp_path, capsys, _write(tmp_path, data))
    for word in words:
        assert word in line, line


def test_a_preset_without_newer_groups_names_every_missing_field(tmp_path, capsys):
    """A controller preset written before fields were added (e.g. by an older ``foma tune``): one line that
    names all the missing fields, not the first alone."""
    preset = yaml.safe_load((Path(foma_control.__file__).parent / "presets" / "foma_default.yaml").read_text())
    del preset["lqr_feedback_only"]
    del preset["preview"]["late_share"]
    (tmp_path / "old_preset.yaml").write_text(yaml.safe_dump(preset))
    data = _flagship()
    data["controllers"]["preset"] = "old_preset.yaml"
    line = _run_bad(tmp_path, capsys, _write(tmp_path, data))
    assert "lqr_feedback_only" in line and "also missing" in line and "preview.late_share" in line, line


def test_missing_file(tmp_path, capsys):
    line = _run_bad(tmp_path, capsys, tmp_path / "nope.yaml")
    assert "nope.yaml" in line and "no such file" in line


def test_malformed_yaml(tmp_path, capsys):
    path = _write(tmp_path, "schema_version: 1\nname: [unclosed\n")
    line = _run_bad(tmp_path, capsys, path)
    assert "malformed YAML" in line and "line" in line


def test_wrong_schema_version(tmp_path, capsys):
    data = _flagship()
    data["schema_version"] = 7
    assert "schema_version" in _run_bad(tmp_path, capsys, _write(tmp_path, data))


@pytest.mark.parametrize("command", ["check", "show"])
def test_check_and_show_report_the_same_errors(tmp_path, capsys, command):
    data = _flagship()
    _typo(data)
    assert "aligning_momnet" in _run_bad(tmp_path, capsys, _write(tmp_path, data), command)


def test_console_script_has_no_traceback(tmp_path):
    """The installed entry point, as a user runs it (one subprocess: the rest run in process)."""
    data = _flagship()
    _wrong_type(data)
    path = _write(tmp_path, data)
    proc = subprocess.run(
        [sys.executable, "-m", "scenarios.apps.cli", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "speed_km_h" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


def test_every_bundled_scenario_validates(capsys):
    from scenarios.runtime.schema import list_library

    names = [n for n, _ in list_library()]
    for required in (
        "broadside_105mm_8x8",
        "burst_30mm_8x8",
        "double_lane_change_105mm_8x8",
        "low_friction_105mm_8x8",
        "stabilised_turn_105mm_8x8",
        "broadside_105mm_6x6",
        "burst_30mm_4x4",
    ):
        assert required in names
    assert main(["list"]) == 0
    assert "INVALID" not in capsys.readouterr().out


def test_show_prints_resolved_si_values(capsys):
    assert main(["show", "broadside_105mm_8x8"]) == 0
    shown = yaml.safe_load(capsys.readouterr().out)
    assert shown["speed_m_s"] == pytest.approx(40 / 3.6, rel=1e-15)  # the km/h edge conversion, exact
    assert shown["turret"]["azimuth_rad"] == pytest.approx(1.5707963267948966, rel=1e-15)
    assert shown["vehicle"]["mass_kg"] == 36800
    assert shown["shot_times_s"] == [2.0]


def test_version_is_printed(capsys):
    from importlib.metadata import version

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"foma {version('foma')}"
