"""foma report: self-contained report.html and figures/*.png from a run folder."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from scenarios.apps import cli
from scenarios.outputs.recording import synthetic_run, write_recording
from scenarios.outputs.report import build_figures, improvement_pct, metrics_table, write_report
from scenarios.outputs.runfolder import OUTPUT_MARKER, load_run, make_run, save_run

CHROMIUM = Path("/usr/bin/chromium")
FIGURES = ("yaw_rate", "heading_deviation", "lateral_deviation", "wheel_angle", "motor_voltage", "paths")


@pytest.fixture(scope="module")
def reported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    save_run(synthetic_run(duration_s=3.0, step_s=2e-3), folder)
    assert cli.main(["report", str(folder)]) == 0
    return folder


def test_html_embeds_every_figure_and_the_table(reported: Path) -> None:
    text = (reported / "report.html").read_text(encoding="utf-8")
    images = re.findall(r'<img alt="([a-z_]+)" src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    assert [name for name, _ in images] == list(FIGURES)
    for name, data in images:
        assert base64.b64decode(data) == (reported / "figures" / f"{name}.png").read_bytes()
    assert 'src="http' not in text and "<link" not in text and "<script" not in text  # self-contained
    table = text[text.index('<table id="metrics">') : text.index("</table>")]
    for v in ("driver_only", "foma_pid", "foma_lqr", "foma_ff", "ideal_actuator"):
        assert f">{v}<" in table
    assert "peak heading dev. from intended [deg]" in table and "lateral dev. from intended at end [m]" in table
    assert "[rad" not in table
    assert table.count(" %)") == 4 * 3  # four variants x three metrics of the synthetic summary


def test_pngs_non_empty_with_labelled_axes(reported: Path) -> None:
    for name in FIGURES:
        png = (reported / "figures" / f"{name}.png").read_bytes()
        assert png.startswith(b"\x89PNG") and len(png) > 10_000
    figs = build_figures(load_run(reported))
    assert list(figs) == list(FIGURES)
    for name, fig in figs.items():
        (ax,) = fig.axes
        assert re.search(r"\[.+\]", ax.get_xlabel()), name
        assert re.search(r"\[.+\]", ax.get_ylabel()), name
        assert "rad" not in ax.get_ylabel(), name  # angles in degrees
        assert len(ax.get_lines()) >= 5, name


def test_improvement_and_fallback_metrics(tmp_path: Path) -> None:
    assert improvement_pct(0.2, 1.0) == pytest.approx(80.0)
    assert improvement_pct(1.5, 1.0) == pytest.approx(-50.0)
    assert improvement_pct(1.0, 0.0) is None
    full = synthetic_run(duration_s=3.0, step_s=2e-3, variants=["driver_only", "foma_ff"])
    run = make_run({"scenario": full.summary["scenario"]}, full.traces)
    names, values, computed = metrics_table(run)
    assert computed == {"driver_only", "foma_ff"}
    assert "peak_heading_dev_rad" in names and "peak_correction_rate_rad_s" in names
    assert values["foma_ff"]["peak_heading_dev_rad"] < values["driver_only"]["peak_heading_dev_rad"]
    save_run(run, tmp_path)
    text = write_report(tmp_path).read_text()
    assert "computed from the traces" in text


def test_bad_folder_leaves_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    save_run(synthetic_run(duration_s=0.5, step_s=2e-3, variants=["driver_only"]), tmp_path)
    (tmp_path / "summary.json").write_text('{"variants": ')
    assert cli.main(["report", str(tmp_path)]) == 2
    assert "malformed JSON" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [OUTPUT_MARKER, "summary.json", "traces"]


def test_report_rerun_replaces_previous(tmp_path: Path) -> None:
    save_run(synthetic_run(duration_s=0.5, step_s=2e-3, variants=["driver_only", "foma_pid"]), tmp_path)
    write_report(tmp_path)
    (tmp_path / "figures" / "stale.png").write_bytes(b"x")
    write_report(tmp_path)
    assert sorted(p.stem for p in (tmp_path / "figures").iterdir()) == sorted(FIGURES)
    assert sorted(p.name for p in tmp_path.iterdir()) == [OUTPUT_MARKER, "figures", "report.html", "summary.json",
                                                          "traces"]


@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium not installed (apt-get install chromium)")
def test_renders_in_headless_chromium(reported: Path, tmp_path: Path) -> None:
    shot = tmp_path / "report.png"
    subprocess.run(
        [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}",
         "--window-size=1200,4000", f"--screenshot={shot}", (reported / "report.html").as_uri()],
        check=True, timeout=60, capture_output=True,
    )  # fmt: skip
    assert shot.stat().st_size > 50_000  # six figures and the table, not a blank page
    dom = subprocess.run(
        [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'p2'}",
         "--dump-dom", (reported / "report.html").as_uri()],
        check=True, timeout=60, capture_output=True, text=True,
    ).stdout  # fmt: skip
    assert dom.count("data:image/png;base64,") == len(FIGURES)


def _has_run_command() -> bool:
    return "run" in cli.build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]


@pytest.mark.skipif(not _has_run_command(), reason="'foma run' not in scenarios/apps/cli.py")
def test_flagship_run_then_recording_and_report(tmp_path: Path) -> None:
    flagship = Path(__file__).resolve().parents[1] / "scenarios" / "library" / "broadside_105mm_8x8.yaml"
    out = tmp_path / "flagship"
    assert cli.main(["run", str(flagship), "--out", str(out)]) == 0
    run = load_run(out)
    assert "driver_only" in run.variants
    rrd = write_recording(out)
    assert rrd.stat().st_size > 0
    assert write_report(out).is_file()
    assert len(list((out / "figures").glob("*.png"))) == len(FIGURES)
    shutil.rmtree(out)
