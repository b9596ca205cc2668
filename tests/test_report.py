"""foma report: self-contained report.html and figures/*.png from a run folder, a one-page verdict."""

from __future__ import annotations

import base64
import html
import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from scenarios.apps import cli
from scenarios.outputs.metric_legend import BASELINE_FLOOR, change_vs_baseline, has_entry, legend
from scenarios.outputs.recording import synthetic_run, write_recording
from scenarios.outputs.report import build_figures, metrics_table, run_acceptance, write_report
from scenarios.outputs.runfolder import OUTPUT_MARKER, RunData, load_run, make_run, save_run
from scenarios.runtime import verdict
from scenarios.runtime.metrics import METRIC_NAMES

CHROMIUM = Path("/usr/bin/chromium")
FIGURES = ("deviations", "heading", "paths", "yaw_rate", "wheel_angle", "motor_voltage")
SECTIONS = ("scenario", "verdict", "checks", "metrics-section", "figures", "files")
FOMA = ("foma_pid", "foma_lqr", "foma_ff", "ideal_actuator")  # the synthetic run's
FLAGSHIP_FOMA = (*FOMA, "foma_mpc")
ANGLE_LIMIT_RAD, RATE_LIMIT_RAD_S, SUPPLY_V = 0.0698, 0.349, 24.0


def _flagship_like(run: RunData) -> RunData:
    """The synthetic run with what ``foma run`` records: description, limits, supply, every metric (the FOMA
    variants' correction rate at the rate limit), shimmy and capability; no acceptance block (computed)."""
    summary = json.loads(json.dumps(run.summary))
    scen = summary["scenario"]
    scen["as_written"] = {"description": "A synthetic broadside at 40 km/h.", "vehicle": {"preset": "8x8_boxer_like"},
                          "speed_km_h": 40, "manoeuvre": {"kind": "straight"}}
    scen["foma"] = {"limits": {"angle_rad": ANGLE_LIMIT_RAD, "rate_rad_s": RATE_LIMIT_RAD_S},
                    "feedforward": {"lead_s": 1.0}}
    scen["actuator"] = {"plant": {"supply_voltage_v": SUPPLY_V}}
    scen["shot_times_s"] = [2.0]
    for v, entry in summary["variants"].items():
        cols = run.traces[v]
        foma = v != "driver_only"
        entry["metrics"] |= {
            "peak_lateral_dev_m": float(np.abs(cols["y_m"]).max()), "peak_sideslip_rad": 0.01,
            "peak_lateral_accel_m_s2": 1.0, "peak_correction_rad": float(np.abs(cols["foma_correction_rad"]).max()),
            "peak_correction_rate_rad_s": RATE_LIMIT_RAD_S if foma else 0.0, "yaw_rate_settling_time_s": 1.0,
            "peak_path_error_m": float(np.abs(cols["y_m"]).max()),
            "path_error_at_end_m": 0.001 if v == "driver_only" else 0.0005,  # a baseline below the floor
            "shot_peak_path_error_m": float(np.abs(cols["y_m"]).max()), "shot_path_error_at_end_m": 0.0,
            "shot_peak_heading_change_rad": float(np.abs(cols["heading_rad"]).max()),
            "shot_peak_yaw_rate_change_rad_s": float(np.abs(cols["yaw_rate_rad_s"]).max()),
        }  # fmt: skip
    summary["checks"] = {
        "shimmy": {"stable": True, "growth_rate_per_s": -4.8, "frequency_hz": 14.2},
        "actuator_capability": {"slew_rate_loaded_rad_s": 0.455, "step_1deg_rise_time_10_90_s": 0.092,
                                "step_1deg_time_to_63pct_s": 0.05, "shot_deflection_rad": 0.0035},
    }  # fmt: skip
    traces = {v: dict(c) for v, c in run.traces.items()}
    traces["ideal_actuator"]["motor_voltage_v"] = np.full_like(traces["ideal_actuator"]["time_s"], np.nan)  # no motor
    return make_run(summary, traces)


@pytest.fixture(scope="module")
def reported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    save_run(_flagship_like(synthetic_run(duration_s=6.0, step_s=2e-3)), folder)
    (folder / "run.rrd").write_bytes(b"")  # the files section links it
    assert cli.main(["report", str(folder)]) == 0
    return folder


def _text(folder: Path) -> str:
    return (folder / "report.html").read_text(encoding="utf-8")


def _section(text: str, sid: str) -> str:
    start = text.index(f'<section id="{sid}">')
    return text[start : text.index("</section>", start)]


def test_html_embeds_every_figure_and_every_section(reported: Path) -> None:
    text = _text(reported)
    images = re.findall(r'data-name="([a-z_]+)" src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    assert [name for name, _ in images] == list(FIGURES)
    for name, data in images:
        assert base64.b64decode(data) == (reported / "figures" / f"{name}.png").read_bytes()
    assert 'src="http' not in text and "<link" not in text and "<script" not in text  # self-contained
    assert [s for s in SECTIONS if f'<section id="{s}">' in text] == list(SECTIONS)
    assert "A synthetic broadside at 40 km/h." in _section(text, "scenario")
    assert 'name="viewport"' in text


def test_verdict_shows_the_acceptance_lines_foma_run_prints(reported: Path) -> None:
    run = load_run(reported)
    acc = run_acceptance(run)
    lines = verdict.acceptance_lines(acc)
    assert len(lines) == 4
    section = _section(_text(reported), "verdict")
    for line, passed in lines:
        assert f'{"PASS" if passed else "FAIL"}</span> {html.escape(line)}</li>' in section
    assert html.escape(verdict.capability_line(run.summary["checks"]["actuator_capability"])) in section


def test_checks_flag_every_variant_at_the_rate_limit(reported: Path) -> None:
    rows = re.findall(r'<tr><th scope="row">(.*?)</th>(.*?)</tr>', _section(_text(reported), "checks"))
    flagged = {name.replace("<wbr>", ""): "at the rate limit" in cells for name, cells in rows}
    assert flagged == {"driver_only": False, **{v: True for v in FOMA}}
    assert "no motor" in dict((n.replace("<wbr>", ""), c) for n, c in rows)["ideal_actuator"]  # NaN voltage
    assert "no shimmy" in _section(_text(reported), "checks")


def test_metric_table_units_legend_and_near_zero_baseline(reported: Path) -> None:
    section = _section(_text(reported), "metrics-section")
    table = section[section.index('<table id="metrics">') : section.index("</table>")]
    for v in ("driver_only", *FOMA):
        assert f">{v.replace('_', '_<wbr>')}<" in table
    names, _, _ = metrics_table(load_run(reported))
    assert names == list(METRIC_NAMES)
    for m in names:
        assert f">{html.escape(legend(m).header)}<" in table
        assert f"<b>{html.escape(legend(m).header)}</b>: " in section  # one legend line per metric
    assert "[rad" not in table and "peak heading dev. [deg]" in table
    row = re.search(r"road-path error at end \[m\]</th>(.*?)</tr>", table).group(1)
    assert row.count("n/a (baseline&nbsp;≈&nbsp;0)") == 4  # 1 mm < the 5 mm floor
    correction = re.search(r"peak correction \[deg\]</th>(.*?)</tr>", table).group(1)
    assert 'class="pct' not in correction  # an effort is not compared


def test_change_against_the_baseline() -> None:
    heading = legend("peak_heading_dev_rad")
    assert change_vs_baseline(heading, 0.2, 1.0) == pytest.approx(-0.8)
    assert change_vs_baseline(heading, 1.5, 1.0) == pytest.approx(0.5)
    floor_rad = BASELINE_FLOOR["deg"] / heading.scale
    assert change_vs_baseline(heading, 1.0, 0.5 * floor_rad) == "baseline ≈ 0"
    assert change_vs_baseline(heading, 1.0, 0.0) == "baseline ≈ 0"
    assert change_vs_baseline(legend("peak_correction_rad"), 0.01, 0.02) is None
    assert change_vs_baseline(heading, math.nan, 1.0) is None
    new = legend("shot_road_path_error_m")  # a metric without an entry: unit and label from its name
    assert (new.unit, new.label, new.scale) == ("m", "shot road path error", 1.0)
    assert all(has_entry(m) for m in METRIC_NAMES)


def test_pngs_non_empty_with_labelled_axes(reported: Path) -> None:
    for name in FIGURES:
        png = (reported / "figures" / f"{name}.png").read_bytes()
        assert png.startswith(b"\x89PNG") and len(png) > 10_000
    figs = build_figures(load_run(reported))
    assert list(figs) == list(FIGURES)
    for name, fig in figs.items():
        axes = [ax for ax in fig.axes if ax.get_visible()]
        assert any(re.search(r"\[.+\]", ax.get_xlabel()) for ax in axes), name
        for ax in axes:
            assert not ax.get_ylabel() or re.search(r"\[.+\]", ax.get_ylabel()), name
            assert "rad" not in ax.get_ylabel(), name  # angles in degrees
        labels = [t.get_text() for legend_ in fig.legends for t in legend_.get_texts()]
        assert "shot" in labels, name


def test_fallback_metrics(tmp_path: Path) -> None:
    full = synthetic_run(duration_s=3.0, step_s=2e-3, variants=["driver_only", "foma_ff"])
    run = make_run({"scenario": full.summary["scenario"]}, full.traces)
    names, values, computed = metrics_table(run)
    assert computed == {"driver_only", "foma_ff"}
    assert "peak_heading_dev_rad" in names and "peak_correction_rate_rad_s" in names
    assert values["foma_ff"]["peak_heading_dev_rad"] < values["driver_only"]["peak_heading_dev_rad"]
    save_run(run, tmp_path)
    text = write_report(tmp_path).read_text()
    assert "computed from the traces" in text and "No acceptance criteria" in text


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


#: measures the page after load into a <pre id="probe"> (added to a copy: the report itself has no script)
_PROBE = """<script>addEventListener('load', () => {
  const d = document.documentElement, box = e => e.getBoundingClientRect();
  const out = {width: innerWidth, scroll_width: d.scrollWidth,
    sections: [...document.querySelectorAll('section')].map(s => s.id),
    images: [...document.images].map(i => [i.dataset.name, box(i).left, box(i).right, i.naturalWidth]),
    boxes: [...document.querySelectorAll('.scroll')].map(b => [b.firstElementChild.id, box(b).right])};
  const p = document.createElement('pre'); p.id = 'probe'; p.textContent = JSON.stringify(out);
  document.body.appendChild(p);
});</script>"""


def _chromium(args: list[str], profile: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={profile}", *args],
        check=True, timeout=60, capture_output=True, text=True)  # fmt: skip


@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium not installed (apt-get install chromium)")
@pytest.mark.parametrize("width", [800, 1400])
def test_renders_in_headless_chromium_without_overflow(reported: Path, tmp_path: Path, width: int) -> None:
    probe = tmp_path / "probe.html"
    probe.write_text(_text(reported).replace("</body>", f"{_PROBE}</body>"), encoding="utf-8")
    dom = _chromium([f"--window-size={width},1200", "--virtual-time-budget=10000", "--dump-dom", probe.as_uri()],
                    tmp_path / "p1").stdout
    found = re.search(r'<pre id="probe">(.*?)</pre>', dom)
    assert found, "the page did not finish loading"
    page = json.loads(html.unescape(found.group(1)))
    assert page["width"] == width
    assert page["scroll_width"] <= page["width"]  # nothing overflows the window horizontally
    assert page["sections"] == list(SECTIONS)
    assert [name for name, *_ in page["images"]] == list(FIGURES)
    for name, left, right, natural in page["images"]:
        assert natural > 0 and 0 <= left < right <= width, name  # decoded, and inside the window
    for box, right in page["boxes"]:
        assert right <= width, box  # a wide table scrolls inside its own box
    shot = tmp_path / "report.png"
    _chromium([f"--window-size={width},3000", "--hide-scrollbars", f"--screenshot={shot}", reported.joinpath(
        "report.html").as_uri()], tmp_path / "p2")
    assert shot.stat().st_size > 50_000  # the verdict, tables and figures, not a blank page


def _has_run_command() -> bool:
    return "run" in cli.build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]


@pytest.mark.skipif(not _has_run_command(), reason="'foma run' not in scenarios/apps/cli.py")
def test_flagship_run_then_recording_and_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    flagship = Path(__file__).resolve().parents[1] / "scenarios" / "library" / "broadside_105mm_8x8.yaml"
    out = tmp_path / "flagship"
    assert cli.main(["run", str(flagship), "--out", str(out), "--no-rrd", "--report"]) == 0
    printed = capsys.readouterr().out
    run = load_run(out)
    assert "driver_only" in run.variants
    text = _text(out)
    block = printed[printed.index("acceptance:\n") :].splitlines()[1:5]
    for line in block:  # the lines foma run prints, each with its verdict in the report
        assert html.escape(line.strip()) in _section(text, "verdict")
    at_limit = run.summary["checks"]["corrections_at_limit"]
    assert all(at_limit[v]["rate"] for v in FLAGSHIP_FOMA) and not at_limit["driver_only"]["rate"]
    rows = re.findall(r'<tr><th scope="row">(.*?)</th>(.*?)</tr>', _section(text, "checks"))
    assert {n.replace("<wbr>", "") for n, cells in rows if "at the rate limit" in cells} == set(FLAGSHIP_FOMA)
    assert set(run.summary["checks"]["motor_rail"]) == {"driver_only", "foma_pid", "foma_lqr", "foma_ff", "foma_mpc"}
    rrd = write_recording(out)
    assert rrd.stat().st_size > 0
    assert write_report(out).is_file()  # again, from the files
    assert len(list((out / "figures").glob("*.png"))) == len(FIGURES)
    shutil.rmtree(out)


@pytest.mark.parametrize("manoeuvre", [
    {"kind": "lane_change", "start_m": 20.0, "length_m": 40.0, "offset_m": 3.5},
    {"kind": "constant_radius", "entry_length_m": 10.0, "radius_m": 20.0, "direction": "right"},
    {"kind": "steer_step", "time_s": 1.0, "wheel_angle_deg": 1.0},
])  # fmt: skip
def test_the_road_of_every_manoeuvre_kind(manoeuvre: dict) -> None:
    from scenarios.outputs import report_figures
    from scenarios.outputs.report import figure_context

    run = _flagship_like(synthetic_run(duration_s=6.0, step_s=2e-3))  # 67 m: past the lane change's end at 60 m
    run.summary["scenario"]["as_written"]["manoeuvre"] = manoeuvre
    ctx = figure_context(run)
    road = manoeuvre["kind"] != "steer_step"  # an open-loop step has no road
    assert (ctx.road_xy_m is not None) == road and (ctx.road_errors_m is not None) == road
    if manoeuvre["kind"] == "lane_change":  # past the change the road is the line y = 3.5 m (left +)
        y_end = run.traces["driver_only"]["y_m"][:: report_figures.ROAD_STRIDE][-1]
        assert ctx.road_errors_m["driver_only"][-1] == pytest.approx(y_end - 3.5, abs=1e-9)  # round-off
    heading = report_figures.heading_figure(ctx)
    assert ("road heading" in [t.get_text() for t in heading.legends[0].get_texts()]) == road
    deviations = report_figures.deviations_figure(ctx)
    expected = "distance from the road [m]" if road else "lateral dev. from intended path [m]"
    assert deviations.axes[1].get_ylabel() == expected
    paths = report_figures.paths_figure(ctx)
    assert ("road (the driver's path)" in [t.get_text() for t in paths.legends[0].get_texts()]) == road



def test_a_run_that_has_not_settled_says_so(tmp_path: Path) -> None:
    run = _flagship_like(synthetic_run(duration_s=6.0, step_s=2e-3))
    run.summary["variants"]["foma_pid"]["metrics"]["yaw_rate_settling_time_s"] = None
    save_run(run, tmp_path)
    assert cli.main(["report", str(tmp_path)]) == 0
    table = _section(_text(tmp_path), "metrics-section")
    row = re.search(r"yaw-rate settling time \[s\]</th>(.*?)</tr>", table).group(1)
    assert row.count("not settled") == 1
