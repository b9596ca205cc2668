"""Fail-safe input: every bad input is one stderr line naming the file, the key and what is expected, with
the documented exit status, and nothing is written or deleted.

Cases run in process through :func:`scenarios.apps.cli.main` (one subprocess at the end checks the console
entry point); each class of input the fuzzing found gets its case: unreadable YAML (not UTF-8, deep,
alias bomb, duplicate key, oversize), implausible values, run memory, output locations, measured logs,
sweeps, the command line itself and internal errors.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import scenarios.apps.run  # noqa: F401 - the commands' modules, imported here so no timing below includes them
import scenarios.apps.sweep  # noqa: F401
from scenarios.apps import cli
from scenarios.apps.cli import EXIT_BAD_INPUT, EXIT_FAILED, main
from scenarios.core.parameters import MAX_YAML_BYTES
from scenarios.outputs.files import OUTPUT_MARKER, check_output_location
from scenarios.runtime.schema import LIBRARY_DIR

FLAGSHIP = LIBRARY_DIR / "broadside_105mm_8x8.yaml"


def _flagship() -> dict:
    return yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def refused(capsys, argv: list[str], *words: str, status: int = EXIT_BAD_INPUT) -> str:
    """Run ``foma argv``: the status, one stderr line without a traceback, holding every word."""
    code = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == status, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


# ------------------------------------------------------------------------------ unreadable YAML

def _bomb(levels: int = 9) -> str:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines)


def _description_bomb(path: Path) -> bytes:
    """The flagship with an alias bomb as its description (a billion strings if expanded)."""
    data = _flagship()
    del data["description"]
    return (yaml.safe_dump(data) + "description:\n  " + _bomb().replace("\n", "\n  ") + "\n").encode()


YAML_CASES = {
    "not_utf8": (lambda p: FLAGSHIP.read_bytes().replace(b"Flagship", b"Flagship \xff\xfe", 1),
                 ["not UTF-8", "byte 0xff", "expected a UTF-8 YAML file"]),
    "deep_nesting": (lambda p: b"schema_version: 1\ndescription: " + b"[" * 500 + b"]" * 500 + b"\n",
                     ["line 2", "nested more than 32 levels"]),
    "alias_bomb_in_description": (_description_bomb, ["aliases expand to more than 10000 nodes"]),
    "duplicate_key": (lambda p: FLAGSHIP.read_bytes() + b"speed_km_h: 60\n",
                      ["duplicate key 'speed_km_h'", "at most once"]),
    "recursive_alias": (lambda p: b"schema_version: 1\ndescription: &d [1, *d]\n", ["recursive"]),
}


@pytest.mark.parametrize("case", list(YAML_CASES))
@pytest.mark.parametrize("command", ["check", "run"])
def test_unreadable_yaml_is_one_line(tmp_path, capsys, case, command):
    make, words = YAML_CASES[case]
    path = tmp_path / "scenario.yaml"
    path.write_bytes(make(path))
    out = tmp_path / "out"
    t0 = time.perf_counter()
    line = refused(capsys, [command, str(path)] + (["--out", str(out)] if command == "run" else []),
                   str(path), *words)
    assert time.perf_counter() - t0 < 5.0, line  # the bomb is refused, not expanded
    assert _tree(tmp_path) == ["scenario.yaml"]


def test_oversize_file_is_refused_before_reading(tmp_path, capsys):
    path = tmp_path / "huge.yaml"
    with path.open("wb") as fh:  # a sparse 50 MB file: no time spent writing it
        fh.truncate(50 * 1024 * 1024)
    t0 = time.perf_counter()
    refused(capsys, ["check", str(path)], str(path), "larger than the", f"{MAX_YAML_BYTES // 1024} KiB")
    assert time.perf_counter() - t0 < 1.0


def test_sweep_alias_bomb_is_refused_fast(tmp_path, capsys):
    path = tmp_path / "sweep.yaml"
    path.write_text(_bomb() + "\n", encoding="utf-8")
    t0 = time.perf_counter()
    refused(capsys, ["sweep", str(path), "--out", str(tmp_path / "out")], str(path), "aliases expand")
    assert time.perf_counter() - t0 < 5.0
    assert _tree(tmp_path) == ["sweep.yaml"]


# ------------------------------------------------------------------------------ implausible values

def _set(path: str, value):
    def edit(d: dict) -> None:
        *parents, last = path.split(".")
        node = d
        for part in parents:
            node = node.setdefault(part, {}) if not part.isdigit() else node[int(part)]
        node[int(last) if last.isdigit() else last] = value
    return edit


VALUE_CASES = {
    "yaw_inertia_tiny": (_set("vehicle.overrides", {"yaw_inertia_kgm2": 1e-9}),
                         ["vehicle.overrides", "yaw_inertia_kgm2", "plausible range", "DESIGN.md"]),
    "cg_100m_high": (_set("vehicle.overrides", {"cg_height_m": 100.0}),
                     ["vehicle.overrides", "cg_height_m", "plausible range 0.3 to 3"]),
    "mass_1e308": (_set("vehicle.overrides", {"mass_kg": 1e308}), ["vehicle.overrides", "mass_kg", "plausible"]),
    "unknown_vehicle_field": (_set("vehicle.overrides", {"colour": 1}), ["vehicle.overrides.colour", "unknown"]),
    "steering_override": (_set("actuator.plant_overrides", {"wheel_inertia_kgm2": 1e-9}),
                          ["actuator.plant_overrides", "wheel_inertia_kgm2", "plausible range"]),
    "burst_rate_1e-30": (_set("firing.events.0.rate_rounds_per_min", 1e-30),
                         ["firing.events.0.rate_rounds_per_min", "greater than or equal to 1"]),
    "slow_burst_past_the_end": (_set("firing.events.0", {"time_s": 2.0, "rounds": 3, "rate_rounds_per_min": 1.0}),
                                ["firing.events.0", "not before the end"]),
    "schedule_not_increasing": (
        _set("turret", {"mode": "scheduled", "geometry": _flagship()["turret"]["geometry"],
                        "schedule": [{"time_s": 1.0, "azimuth_deg": 0, "elevation_deg": 0},
                                     {"time_s": 1.0, "azimuth_deg": 90, "elevation_deg": 0}],
                        "azimuth_rate_deg_s": 40, "elevation_rate_deg_s": 20}),
        ["turret: schedule", "increase strictly"]),
    "variant_bad_feedback": (_set("variants", ["driver_only", {"name": "x", "feedback": "bogus"}]),
                             ["variants.1.feedback", "'none', 'pid', 'lqr' or 'preview'", "bogus"]),
    "variant_not_a_name": (_set("variants", ["driver_only", 7]), ["variants.1", "built-in variant name"]),
    "step_1e-9_memory": (_set("base_step_s", 1e-9), ["duration_s/base_step_s", "GiB", "expected a shorter"]),
    "600s_at_1e-5_memory": (lambda d: d.update(duration_s=600, base_step_s=1e-5),
                            ["duration_s/base_step_s", "more than the 4 GiB"]),
}


@pytest.mark.parametrize("case", list(VALUE_CASES))
def test_implausible_values_name_file_and_key(tmp_path, capsys, case):
    edit, words = VALUE_CASES[case]
    data = _flagship()
    edit(data)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    refused(capsys, ["check", str(path)], f"{path}: ", *words)
    assert _tree(tmp_path) == ["scenario.yaml"]


def test_every_bundled_preset_is_plausible():
    """The ranges are wider than every preset: the bundled vehicles, guns, plants and rigs load."""
    import firing
    import vehicle
    from steering.parameters import list_plant_presets, list_rig_presets, load_plant_preset, load_rig_preset

    for name in vehicle.list_presets():
        vehicle.load_preset(name)
    for name in firing.list_guns():
        firing.load_gun(name)
    for name in list_plant_presets():
        load_plant_preset(name)
    for name in list_rig_presets():
        load_rig_preset(name)


def test_recording_memory_is_counted_for_run(tmp_path, capsys, monkeypatch):
    """``foma run`` adds the recording to the estimate (and says --no-rrd leaves it out) before running."""
    from scenarios.apps import run as run_module
    from scenarios.runtime import resolve as resolve_module

    monkeypatch.setattr(resolve_module, "MAX_RUN_BYTES", 60 * 1024**2)  # the flagship: 30 MB, 96 MB recorded
    monkeypatch.setattr(run_module, "run_resolved", lambda *a, **k: pytest.fail("simulated"))
    refused(capsys, ["run", str(FLAGSHIP), "--out", str(tmp_path / "o")], str(FLAGSHIP), "--no-rrd")
    assert _tree(tmp_path) == []


# ------------------------------------------------------------------------------ output locations

@pytest.fixture
def no_simulation(monkeypatch):
    """The output location is checked before the simulation: a run that starts fails the test."""
    from scenarios.apps import run as run_module

    monkeypatch.setattr(run_module, "run_resolved", lambda *a, **k: pytest.fail("simulated before the --out check"))


def _user_folder(tmp_path: Path) -> Path:
    out = tmp_path / "important"
    out.mkdir()
    (out / "precious.txt").write_text("mine")
    return out


def _user_file(tmp_path: Path) -> Path:
    out = tmp_path / "afile"
    out.write_text("mine")
    return out


def _under_a_file(tmp_path: Path) -> Path:
    return _user_file(tmp_path) / "sub" / "run"


OUT_CASES = {
    "user_folder": (_user_folder, ["exists and was not written by foma", OUTPUT_MARKER, "expected a new or empty"]),
    "user_file": (_user_file, ["is a file", "never replaced"]),
    "under_a_file": (_under_a_file, ["afile is a file, not a folder"]),
}


@pytest.mark.parametrize("case", list(OUT_CASES))
@pytest.mark.parametrize("command", ["run", "actuator", "validate"])
def test_output_location_refused_before_work(tmp_path, capsys, no_simulation, monkeypatch, case, command):
    import steering.validation

    monkeypatch.setattr(steering.validation, "build_validation", lambda d: pytest.fail("validated before --out"))
    make, words = OUT_CASES[case]
    out = make(tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    argv = ["validate", "--out", str(out)] if command == "validate" else [command, str(FLAGSHIP), "--out", str(out)]
    refused(capsys, argv, "--out", str(out), *words)
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


def test_unwritable_location_is_refused(tmp_path, capsys, no_simulation):
    """/proc refuses new folders even to root (a chmod would not stop root)."""
    refused(capsys, ["run", str(FLAGSHIP), "--out", "/proc/foma_out"], "--out /proc/foma_out", "cannot write in /proc")


def test_sweep_folder_rules(tmp_path, capsys):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(yaml.safe_dump({"schema_version": 1, "name": "s", "base": str(FLAGSHIP),
                                     "parameters": [{"path": "speed_km_h", "values": [30]}],
                                     "sampling": {"method": "grid"}}), encoding="utf-8")
    out = _user_folder(tmp_path)
    refused(capsys, ["sweep", str(sweep), "--out", str(out)], "--out", "not written by foma")
    assert sorted(p.name for p in out.iterdir()) == ["precious.txt"]


def test_ownership_rule(tmp_path):
    """Replaced: a marked folder, an empty folder, a file inside a marked folder; refused: everything else."""
    from scenarios.core.parameters import ParameterError
    from scenarios.outputs.runfolder import write_marker

    ours = tmp_path / "ours"
    ours.mkdir()
    write_marker(ours, "foma run")
    (ours / "summary.json").write_text("{}")
    empty = tmp_path / "empty"
    empty.mkdir()
    assert check_output_location(ours) == ours
    assert check_output_location(empty) == empty
    assert check_output_location(ours / "figures") == ours / "figures"
    assert check_output_location(ours / "summary.json", directory=False) == ours / "summary.json"
    with pytest.raises(ParameterError, match="never replaces a file"):
        check_output_location(_user_file(tmp_path), directory=False)
    with pytest.raises(ParameterError, match="is a folder"):
        check_output_location(ours, directory=False)


# ------------------------------------------------------------------------------ measured logs

HEADER = "time_s,wheel_angle_cmd_deg,wheel_angle_deg"


def _log(rows: int = 20, span_s: float = 0.02, angle: float = 1.0) -> list[str]:
    t = np.linspace(0.0, span_s, rows)
    return [HEADER] + [f"{x:.9g},{angle},{angle}" for x in t]


LOG_CASES = {
    "blank_lines_only": ("\n".join([HEADER, "", "", ""]) + "\n", ["0 sample(s)", "at least 10"]),
    "one_row_and_a_blank": ("\n".join([HEADER, "0,1,1", ""]) + "\n", ["1 sample(s)", "at least 10"]),
    "span_1e9_s": ("\n".join(_log()[:-1] + ["1e9,1,1"]) + "\n", ["time_s", "spans 1e+09 s", "at most 600 s"]),
    "wheel_1000_rad": ("\n".join(_log()).replace("wheel_angle_deg", "wheel_angle_rad").replace(",1.0\n", ",1000\n")
                       .replace("_deg,wheel_angle_rad", "_rad,wheel_angle_rad") + "\n",
                       ["wheel_angle_rad", "peak 1000", "beyond 60 deg"]),
    "ragged_row": ("\n".join(_log()[:5] + ["0.5,1"]) + "\n", ["line 6", "2 value(s), expected 3"]),
    "not_a_number": ("\n".join(_log()[:5] + ["0.5,x,1"]) + "\n", ["line 6", "expected a number"]),
    "nan": ("\n".join(_log()[:5] + ["0.5,nan,1"]) + "\n", ["line 6", "finite"]),
    "time_not_increasing": ("\n".join(_log()[:12] + ["0,1,1"]) + "\n", ["time must increase strictly"]),
    "no_input_column": ("time_s,wheel_angle_deg\n" + "\n".join(f"{i},1" for i in range(12)) + "\n",
                        ["needs exactly one input column"]),
    "not_utf8": (b"time_s,wheel_angle_cmd_deg,wheel_angle_deg\n0,1,\xff\n", ["not UTF-8", "expected a UTF-8 CSV"]),
}


@pytest.mark.parametrize("case", list(LOG_CASES))
def test_bad_measured_log(tmp_path, capsys, case):
    text, words = LOG_CASES[case]
    log = tmp_path / "log.csv"
    log.write_bytes(text if isinstance(text, bytes) else text.encode())
    refused(capsys, ["validate", "--measured", str(log), "--out", str(tmp_path / "out")], str(log), *words)
    assert _tree(tmp_path) == ["log.csv"]


def test_blank_lines_between_samples_are_skipped(tmp_path):
    from steering.measured import read_measured_csv

    rows = _log()
    log = tmp_path / "log.csv"
    log.write_text("\n".join(rows[:5] + ["", "  "] + rows[5:] + ["", ""]) + "\n", encoding="utf-8")
    assert read_measured_csv(log)["time_s"].size == 20


# ------------------------------------------------------------------------------ sweeps

def test_sweep_with_one_bad_point_writes_nothing(tmp_path, capsys):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(yaml.safe_dump({
        "schema_version": 1, "name": "s", "base": str(FLAGSHIP),
        "parameters": [{"path": "vehicle.overrides.yaw_inertia_kgm2", "values": [2.16e5, 2.0e5, 1e-9]}],
        "sampling": {"method": "grid"}}), encoding="utf-8")
    refused(capsys, ["sweep", str(sweep), "--out", str(tmp_path / "out"), "--workers", "0"],
            f"{sweep}: run 2", "yaw_inertia_kgm2", "plausible range")
    assert _tree(tmp_path) == ["s.yaml"]


# ------------------------------------------------------------------------------ the command line

@pytest.mark.parametrize("argv, words", [
    (["run"], ["foma run: error:", "required", "SCENARIO.yaml", "foma run --help"]),
    (["bogus"], ["foma: error:", "invalid choice"]),
    (["hil", "s.yaml", "--bus", "virtual:x", "--duration", "1e308"], ["--duration", "expected seconds in (0, 86400]"]),
    (["rig", "--bus", "virtual:x", "--duration", "nan"], ["--duration"]),
    (["sweep", "s.yaml", "--out", "o", "--workers", "-1"], ["--workers", "expected 0 or more"]),
    (["hil", "s.yaml", "--bus", "virtual:x", "--spin-ms", "inf"], ["--spin-ms", "finite"]),
])
def test_command_line_errors_are_one_line(capsys, argv, words):
    refused(capsys, argv, *words)


def test_internal_error_is_one_line_with_a_hint(capsys, monkeypatch):
    def broken(args):
        raise RuntimeError("something\nbroke")

    monkeypatch.setattr(cli, "_cmd_list", broken)
    refused(capsys, ["list"], "foma list: internal error: RuntimeError: something broke", "--debug",
            status=EXIT_FAILED)
    assert main(["list", "--debug"]) == EXIT_FAILED
    assert "Traceback" in capsys.readouterr().err


def test_console_script_one_line(tmp_path):
    """The real entry point (one subprocess): a non-UTF-8 scenario, status 2, one line."""
    path = tmp_path / "bad.yaml"
    path.write_bytes(b"\xff\xfe")
    proc = subprocess.run([sys.executable, "-m", "scenarios.apps.cli", "check", str(path)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "not UTF-8" in proc.stderr


@pytest.mark.parametrize("command", ["tune", "bench"])
def test_user_file_is_not_replaced_by_tune_or_bench(tmp_path, capsys, command):
    target = tmp_path / "mine.yaml"
    target.write_text("mine")
    option = "--out" if command == "tune" else "--json"
    argv = ["tune", "pid_tune", "--out", str(target)] if command == "tune" else ["bench", "--json", str(target)]
    refused(capsys, argv, option, str(target), "not written by foma")
    assert target.read_text() == "mine" and _tree(tmp_path) == ["mine.yaml"]
