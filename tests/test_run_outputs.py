"""``foma run`` writes the Rerun recording by default and the report on request."""

import subprocess
import sys
from pathlib import Path

import yaml

FLAGSHIP = Path(__file__).resolve().parent.parent / "scenarios" / "library" / "broadside_105mm_8x8.yaml"


def short_flagship(tmp_path: Path) -> Path:
    data = yaml.safe_load(FLAGSHIP.read_text())
    data.update(name="short_flagship", duration_s=3.0, variants=["driver_only", "ideal_actuator"])
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def foma(*args):
    return subprocess.run(
        [sys.executable, "-m", "scenarios.apps.cli", *args], capture_output=True, text=True, timeout=600
    )


def test_run_writes_recording_and_report(tmp_path):
    out = tmp_path / "run"
    result = foma("run", str(short_flagship(tmp_path)), "--out", str(out), "--report")
    assert result.returncode == 0, result.stderr
    assert (out / "run.rrd").stat().st_size > 100_000
    assert (out / "report.html").is_file() and list((out / "figures").glob("*.png"))


def test_no_rrd_suppresses_the_recording(tmp_path):
    out = tmp_path / "run"
    result = foma("run", str(short_flagship(tmp_path)), "--out", str(out), "--no-rrd")
    assert result.returncode == 0, result.stderr
    assert (out / "summary.json").is_file() and not (out / "run.rrd").exists()
