"""run.rrd from a run folder and the live sink, read back with Rerun's own reader (no viewer), and ``foma view``."""

from __future__ import annotations

import json
import math
import os
import re
import socket
import subprocess
import sys
import time
import uuid
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from scenarios.apps import cli
from scenarios.core.parameters import ParameterError
from scenarios.outputs import viewer
from scenarios.outputs.recording import LiveSink, new_recording, synthetic_run, write_recording
from scenarios.outputs.recording_blueprint import LEGEND_FRAME_PX, LEGEND_ROW_PX, TAB_SERIES, legend_range
from scenarios.outputs.recording_layout import (
    DEG,
    HULL_SPACING_S,
    PATH_CHUNK_S,
    SERIES,
    WHEEL_SERIES,
    series_by_key,
    variant_root,
)
from scenarios.outputs.recording_text import metric_heading
from scenarios.outputs.road_frame import nice_exaggeration
from scenarios.outputs.runfolder import TRACE_COLUMNS, derived_signals, hull_outline_m, load_run, save_run

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = ["driver_only", "foma_pid", "foma_lqr", "foma_ff", "ideal_actuator", "foma_mpc"]
NEW_METRIC = "peak_made_up_angle_rad"  # a metric the recording has never heard of


@dataclass
class Recording:
    temporal: dict[str, list] = field(default_factory=lambda: defaultdict(list))
    static: dict[str, list] = field(default_factory=lambda: defaultdict(list))
    containers: dict[str, dict] = field(default_factory=dict)
    views: dict[str, dict] = field(default_factory=lambda: defaultdict(dict))
    root: str = ""

    def static_value(self, entity: str, column: str):
        for chunk in self.static[entity]:
            batch = chunk.to_record_batch()
            if column in batch.schema.names:
                return batch.column(column).to_pylist()[-1]
        raise KeyError((entity, column))


def read_rrd(path: Path) -> Recording:
    """Chunks by entity, and the blueprint as containers and views keyed by their ids."""
    reader = RrdReader(path)
    rec = Recording()
    for chunk in reader.stream():
        (rec.static if chunk.is_static else rec.temporal)[chunk.entity_path].append(chunk)
    for bp in reader.blueprints():
        for chunk in reader.stream(store=bp):
            batch = chunk.to_record_batch()
            parts = chunk.entity_path.strip("/").split("/")
            values = {n: batch.column(n).to_pylist()[-1] for n in batch.schema.names if ":" in n}
            if parts[0] == "container":
                rec.containers.setdefault(parts[1], {}).update(values)
            elif parts[0] == "view":
                rec.views[parts[1]].update(values)
            elif parts[0] == "viewport" and "ViewportBlueprint:root_container" in values:
                rec.root = str(uuid.UUID(bytes=bytes(values["ViewportBlueprint:root_container"][0])))
    return rec


def children(rec: Recording, container_id: str) -> list[tuple[str, str]]:
    """(kind, id) of a container's contents, ``kind`` is ``container`` or ``view``."""
    return [tuple(c.split("/")) for c in rec.containers[container_id]["ContainerBlueprint:contents"]]


def views_under(rec: Recording, container_id: str) -> list[dict]:
    out = []
    for kind, ident in children(rec, container_id):
        out += [rec.views[ident]] if kind == "view" else views_under(rec, ident)
    return out


def name_of(props: dict) -> str:
    value = props.get("ViewBlueprint:display_name") or props.get("ContainerBlueprint:display_name")
    return value[0] if isinstance(value, list) else value


def series_values(chunks: list, column: str = "Scalars:scalars") -> tuple[np.ndarray, list]:
    """(sim_time in s, rows) of an entity, sorted by time."""
    t, rows = [], []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        t.append(batch.column("sim_time").cast("int64").to_numpy() * 1e-9)
        rows += batch.column(column).to_pylist()
    t_all = np.concatenate(t)
    order = np.argsort(t_all, kind="stable")
    return t_all[order], [rows[i] for i in order]


def scalars(chunks: list) -> tuple[np.ndarray, np.ndarray]:
    t, rows = series_values(chunks)
    return t, np.array([r[0] for r in rows])


def synthetic(duration_s: float = 3.0, variants=VARIANTS, shots=(1.0, 2.0)):
    run = synthetic_run(duration_s=duration_s, step_s=1e-3, variants=variants, shot_times_s=shots)
    for v in run.summary["variants"].values():
        v["metrics"][NEW_METRIC] = 0.01
    run.summary["scenario"]["as_written"] = {"name": "synthetic", "description": "a made-up run"}
    return run


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    save_run(synthetic(), folder)
    write_recording(folder)
    return folder


@pytest.fixture(scope="module")
def recording(run_folder: Path) -> Recording:
    return read_rrd(run_folder / "run.rrd")


def test_every_series_in_its_unit_named_with_it(run_folder: Path, recording: Recording) -> None:
    """Each series: one sample per step, the SI column times its factor (deg for angles), the unit in the name."""
    run = load_run(run_folder)
    for v in VARIANTS:
        cols = run.traces[v]
        source = {**cols, **derived_signals(cols), "offset_m": cols["y_m"]}  # no road: from the first heading line
        for s in (*SERIES, *(w[0] for w in WHEEL_SERIES)):
            path = f"{variant_root(v)}/{s.key}"
            name = recording.static_value(path, "SeriesLines:names")[0]
            assert name == f"{v} {s.label} [{s.unit}]" and name.endswith(f"[{s.unit}]")
            t, y = scalars(recording.temporal[path])
            np.testing.assert_allclose(t, cols["time_s"], atol=1e-9)
            np.testing.assert_allclose(y, source[s.column] * s.factor, rtol=1e-12, atol=1e-9)
    angle_units = {s.unit for s in SERIES if s.column.endswith(("_rad", "_rad_s"))}
    assert angle_units == {"deg", "deg/s"} and pytest.approx(180 / math.pi, rel=1e-15) == DEG
    assert {p.split("/")[2] for p in recording.temporal if p.startswith("/variants/")} == set(VARIANTS)
    for chunks in recording.temporal.values():
        assert all(c.timeline_names == ["sim_time"] for c in chunks)


def test_road_offset_is_the_path_error_of_a_recorded_road(tmp_path: Path) -> None:
    """A recorded lane change: the distance from the road is the path-error function's, every 10 ms and linear in
    the distance driven between; the synthetic vehicle drives straight, so it is minus the road's own offset."""
    from scenarios.runtime.manoeuvres import build_path, path_errors
    from scenarios.runtime.schema import LaneChange

    run = synthetic(duration_s=1.0, variants=["driver_only"], shots=(0.5,))
    change = {"kind": "lane_change", "start_m": 2.0, "length_m": 6.0, "offset_m": 0.5}
    run.summary["scenario"]["manoeuvre"] = change
    rec = read_rrd(write_recording(run, out=tmp_path / "road.rrd"))
    _t, offset = scalars(rec.temporal[f"{variant_root('driver_only')}/road_offset_m"])
    cols = run.traces["driver_only"]
    exact = path_errors(build_path(LaneChange(**change), 30.0), cols["x_m"], cols["y_m"])
    assert np.abs(exact).max() > 0.4
    # between the 10 ms points (0.11 m apart) the exact distance to the polyline bends at its vertices (0.25 m
    # apart): on a cosine of curvature <= pi^2 0.5 / (2 * 6^2) = 0.069 1/m the two differ by at most the chord
    # errors 0.069 * (0.25^2 + 0.111^2) / 8 = 6.4e-4 m
    np.testing.assert_allclose(offset, exact, atol=6.4e-4)
    np.testing.assert_allclose(offset[::10], exact[::10], atol=1e-12)  # measured every 10 ms
    assert rec.static_value("/topdown/road", "LineStrips2D:labels") == ["road centre line"]


def test_topdown_hulls_true_size_with_stretched_heading(run_folder: Path, recording: Recording) -> None:
    """Hull every 10 ms at (distance, K x offset), its outline the true size, its bow turned by atan(K tan psi)."""
    run = load_run(run_folder)
    cols = run.traces["driver_only"]
    largest = max(float(np.abs(c["y_m"]).max()) for c in run.traces.values())
    length = float(np.hypot(np.diff(cols["x_m"]), np.diff(cols["y_m"])).sum())
    k_lat = nice_exaggeration(largest, length)
    assert k_lat > 1.0 and k_lat * largest <= 0.12 * length  # drawn, not lost in a 3 m hull
    t, rows = series_values(recording.temporal[f"{variant_root('driver_only')}/topdown/hull"], "LineStrips2D:strips")
    np.testing.assert_allclose(t, cols["time_s"][:: round(HULL_SPACING_S / 1e-3)], atol=1e-9)
    front, rear, half = hull_outline_m(run.summary)
    i = int(np.argmax(np.abs(cols["heading_rad"][:: round(HULL_SPACING_S / 1e-3)])))
    k = i * round(HULL_SPACING_S / 1e-3)
    poly = np.array(rows[i][0]) * [1.0, -1.0]  # one strip per row; y is logged negated (2-D view y down)
    rear_right, front_right, bow = poly[0], poly[1], poly[2]
    psi = cols["heading_rad"][k]
    assert abs(psi) > 1e-3
    angle = np.arctan2(front_right[1] - rear_right[1], front_right[0] - rear_right[0])
    assert angle == pytest.approx(np.arctan2(k_lat * np.sin(psi), np.cos(psi)), abs=1e-5)
    assert np.hypot(*(poly[4] - poly[0])) == pytest.approx(2 * half, rel=1e-5)  # width not stretched
    centre = bow - (front * np.cos(angle), front * np.sin(angle))
    distance = float(np.hypot(np.diff(cols["x_m"][: k + 1]), np.diff(cols["y_m"][: k + 1])).sum())
    np.testing.assert_allclose(centre, [distance, k_lat * cols["y_m"][k]], atol=1e-3)  # float32 positions


def test_path_each_point_logged_within_its_second(run_folder: Path, recording: Recording) -> None:
    """One path entity per second; each grows block by block and its last strip holds that second's points."""
    cols = load_run(run_folder).traces["foma_pid"]
    chunks = sorted(p for p in recording.temporal if p.startswith(f"{variant_root('foma_pid')}/topdown/path/"))
    assert len(chunks) == math.ceil(cols["time_s"][-1] / PATH_CHUNK_S + 1e-9)
    whole = []
    for i, path in enumerate(chunks):
        t, rows = series_values(recording.temporal[path], "LineStrips2D:strips")
        assert len(rows) <= PATH_CHUNK_S / 0.1 + 1  # one row per 100 ms block
        assert np.all(np.diff([len(r[0]) for r in rows]) > 0)  # growing
        last = np.array(rows[-1][0])
        whole.append(last if i == 0 else last[1:])  # each later strip starts at the previous one's end
    points = np.vstack(whole) * [1.0, -1.0]
    n = cols["time_s"].size
    sent = np.union1d(np.arange(0, n, round(HULL_SPACING_S / 1e-3)), np.arange(99, n, 100))  # and each block's end
    assert points.shape[0] == sent.size  # every point once
    distance = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(cols["x_m"]), np.diff(cols["y_m"])))))
    np.testing.assert_allclose(points[:, 0], distance[sent], atol=1e-4)  # float32 positions
    k_lat = float(np.median(points[sent > 1100, 1] / cols["y_m"][sent[sent > 1100]]))
    np.testing.assert_allclose(points[:, 1], k_lat * cols["y_m"][sent], atol=1e-4)


def test_blueprint_tabs_views_and_legends(run_folder: Path, recording: Recording) -> None:
    reader = RrdReader(run_folder / "run.rrd")
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    root = recording.containers[recording.root]
    assert root["ContainerBlueprint:container_kind"] == [1]  # tabs
    tabs = [recording.containers[i] for _kind, i in children(recording, recording.root)]
    names = [name_of(t) for t in tabs]
    assert names == ["yaw & heading", "road-wheel: command against actual", "steering motor", "disturbance & loads",
                     "top-down", "scenario & metrics"]  # fmt: skip
    by_tab = {name: views_under(recording, i) for name, (_k, i) in zip(names, children(recording, recording.root),
                                                                          strict=True)}  # fmt: skip
    for tab, keys in TAB_SERIES:
        views = by_tab[tab]
        assert [name_of(v) for v in views] == [f"{series_by_key()[k].title} [{series_by_key()[k].unit}]" for k in keys]
        legends = [v["PlotLegend:visible"] == [True] for v in views]
        assert legends == [True] + [False] * (len(views) - 1)  # one legend per tab
        lo, hi = views[0]["ScalarAxis:range"][0]
        assert hi > lo
    wheel = by_tab["road-wheel: command against actual"]
    assert [name_of(v).split(":")[0] for v in wheel] == VARIANTS  # one command-against-actual view per variant
    for v, view in zip(VARIANTS, wheel, strict=True):
        assert view["ViewContents:query"] == [f"+ {variant_root(v)}/{s.key}" for s, *_ in WHEEL_SERIES]
        assert view["PlotLegend:visible"] == [False] and "[deg]" in name_of(view)
        assert all(colour in name_of(view) for _s, _rgb, colour, _w in WHEEL_SERIES)
    plan, offset = by_tab["top-down"]
    assert plan["ViewBlueprint:class_identifier"] == ["2D"] and "VisualBounds2D:range" in plan
    assert re.search(r"x\d+ \(hulls true size\)", name_of(plan))
    assert name_of(offset) == "Distance from the road (left +) [m]"
    assert [v["ViewBlueprint:class_identifier"] for v in by_tab["scenario & metrics"]] == [["TextDocument"],
                                                                                            ["TextLog"]]
    for views in by_tab.values():
        for view in views:
            if view["ViewBlueprint:class_identifier"] == ["TimeSeries"]:
                assert re.search(r"\[[^\]]+\]", name_of(view)), name_of(view)  # every plot title has its unit


def test_legend_band_stays_free_of_data(recording: Recording) -> None:
    """The legend's band (rows x row height + frame, of the plot's height) lies above every sample."""
    lo, hi = legend_range(-2.0, 3.0, rows=6, plot_px=300.0)
    band = (6 * LEGEND_ROW_PX + LEGEND_FRAME_PX) / 300.0
    top_of_data = 3.0 + 0.05 * 5.0
    assert (hi - top_of_data) / (hi - lo) == pytest.approx(band, rel=1e-12)
    assert lo == pytest.approx(-2.0 - 0.05 * 5.0, rel=1e-12)
    yaw = series_by_key()["yaw_rate_deg_s"]
    data_hi = max(scalars(recording.temporal[f"{variant_root(v)}/{yaw.key}"])[1].max() for v in VARIANTS)
    view = next(v for v in recording.views.values() if name_of(v) == f"{yaw.title} [{yaw.unit}]")
    lo, hi = view["ScalarAxis:range"][0]
    assert (hi - data_hi) / (hi - lo) > (len(VARIANTS) * LEGEND_ROW_PX + LEGEND_FRAME_PX) / 290.0


def test_text_panel_lists_every_variant_and_metric(run_folder: Path, recording: Recording) -> None:
    text = recording.static_value("/about", "TextDocument:text")[0]
    assert recording.static_value("/about", "TextDocument:media_type") == ["text/markdown"]
    assert text.startswith("# synthetic") and "a made-up run" in text
    header = next(line for line in text.splitlines() if line.startswith("| metric"))
    assert header.split("|")[3:-1] == [f" {v} " for v in VARIANTS]
    metrics = json.loads((run_folder / "summary.json").read_text())["variants"]["foma_pid"]["metrics"]
    for name, value in metrics.items():
        label, unit, factor = metric_heading(name)
        row = next(line for line in text.splitlines() if line.startswith(f"| {label} |"))
        assert row.split("|")[2].strip() == unit
        assert float(row.split("|")[4]) == pytest.approx(value * factor, rel=1e-3)
    assert metric_heading(NEW_METRIC)[1:] == ("deg", 180 / math.pi)


def test_shots_on_the_timeline(recording: Recording) -> None:
    t, rows = series_values(recording.temporal["/events"], "TextLog:text")
    np.testing.assert_allclose(t, [1.006, 2.006], atol=1e-9)  # the synthetic pulses peak 6 ms after the shot
    assert rows[0][0].startswith("shot 1 at 1.006 s: peak recoil 400 kN")
    assert recording.static_value("/topdown/shots", "Points2D:labels") == ["shot 1 (1.01 s)", "shot 2 (2.01 s)"]
    for v in VARIANTS:
        t, rows = series_values(recording.temporal[f"{variant_root(v)}/topdown/recoil"], "Arrows2D:vectors")
        assert t.size == 2 and [len(r) for r in rows] == [1, 2]  # at each shot, every shot so far


def test_in_memory_traces_and_logging_cost(tmp_path: Path) -> None:
    run = synthetic_run(duration_s=10.0, step_s=1e-3)  # the realistic size: 10 s at 1 ms, 5 variants
    t0 = time.perf_counter()
    out = write_recording(traces=run.traces, summary=run.summary, out=tmp_path / "mem.rrd")
    elapsed = time.perf_counter() - t0
    print(f"run.rrd for 5 variants x 10001 samples: {elapsed:.3f} s")
    assert out.is_file()
    assert [p.name for p in tmp_path.iterdir()] == ["mem.rrd"]  # no temp file left


def test_live_sink_sends_the_rows_of_the_whole_run(tmp_path: Path) -> None:
    run = synthetic_run(duration_s=1.05, step_s=1e-3, variants=["foma_pid"], shot_times_s=(0.5,))
    run.summary["scenario"]["manoeuvre"] = {"kind": "straight"}  # a road, measured block by block when live
    cols = run.traces["foma_pid"]
    write_recording(run, out=tmp_path / "whole.rrd")
    whole = read_rrd(tmp_path / "whole.rrd")
    rec = new_recording()
    rec.save(tmp_path / "live.rrd")
    sink = LiveSink(rec, "foma_pid", base_step_s=1e-3, summary=run.summary, lateral_exaggeration=_exaggeration(whole),
                    recoil_scale_m_per_n=8.0 / 4.0e5)  # fmt: skip
    data = np.column_stack([cols[c] for c in TRACE_COLUMNS])
    for row in data:
        sink.append(row)
    sink.close()
    rec.flush()
    rec.disconnect()
    assert sink.capacity == 100 and sink.blocks_sent == 11 and sink.samples_sent == data.shape[0]
    live = read_rrd(tmp_path / "live.rrd")
    assert set(live.temporal) == set(whole.temporal)  # same entity layout
    for path in whole.temporal:
        column = next(n for n in whole.temporal[path][0].to_record_batch().schema.names
                      if n.endswith((":scalars", ":strips", ":vectors", ":text")))  # fmt: skip
        t_l, rows_l = series_values(live.temporal[path], column)
        t_w, rows_w = series_values(whole.temporal[path], column)
        np.testing.assert_allclose(t_l, t_w, atol=1e-9, err_msg=path)
        if column.endswith(":text"):
            assert rows_l == rows_w
            continue
        for a, b in zip(rows_l, rows_w, strict=True):
            np.testing.assert_allclose(np.array(a, dtype=float), np.array(b, dtype=float), rtol=1e-6, atol=1e-4,
                                       err_msg=path)  # float32 positions of a 12 m path  # fmt: skip


def _exaggeration(rec: Recording) -> float:
    name = next(name_of(v) for v in rec.views.values() if "hulls true size" in (name_of(v) or ""))
    return float(re.search(r" x(\d+(?:\.\d+)?) \(hulls", name).group(1))


def _expect_bad(folder: Path, capsys: pytest.CaptureFixture[str], command: str = "report") -> str:
    with pytest.raises(ParameterError):
        write_recording(folder)
    assert cli.main([command, str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"foma {command}: error:")
    if folder.is_dir():
        assert not (folder / "run.rrd").exists() and not (folder / "report.html").exists()
        assert not any(p.name.endswith(".tmp") for p in folder.iterdir())
    return err


def test_bad_run_folders(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert "no such run folder" in _expect_bad(tmp_path / "absent", capsys)
    good = save_run(synthetic_run(duration_s=0.2, step_s=1e-3, variants=["driver_only", "foma_pid"]), tmp_path / "g")

    def copy(name: str) -> Path:
        dst = tmp_path / name
        (dst / "traces").mkdir(parents=True)
        (dst / "summary.json").write_bytes((good / "summary.json").read_bytes())
        for p in (good / "traces").iterdir():
            (dst / "traces" / p.name).write_bytes(p.read_bytes())
        return dst

    d = copy("no_summary")
    (d / "summary.json").unlink()
    assert "summary.json: missing" in _expect_bad(d, capsys)
    d = copy("bad_json")
    (d / "summary.json").write_text("{not json")
    assert "malformed JSON" in _expect_bad(d, capsys)
    d = copy("list_json")
    (d / "summary.json").write_text("[1, 2]")
    assert "expected an object" in _expect_bad(d, capsys)
    d = copy("missing_trace")
    (d / "traces" / "foma_pid.csv").unlink()
    assert "foma_pid" in _expect_bad(d, capsys)
    d = copy("missing_column")
    text = (d / "traces" / "foma_pid.csv").read_text().replace("yaw_rate_rad_s,", "yaw_rate_x,", 1)
    (d / "traces" / "foma_pid.csv").write_text(text)
    assert "yaw_rate_rad_s" in _expect_bad(d, capsys)
    d = copy("non_numeric")
    lines = (d / "traces" / "driver_only.csv").read_text().splitlines()
    lines[3] = "abc" + lines[3][lines[3].index(",") :]
    (d / "traces" / "driver_only.csv").write_text("\n".join(lines))
    assert "non-numeric" in _expect_bad(d, capsys)
    d = copy("no_traces")
    for p in (d / "traces").iterdir():
        p.unlink()
    (d / "traces").rmdir()
    assert "traces" in _expect_bad(d, capsys)


def test_view_missing_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["view", str(tmp_path)]) == 2  # folder without run.rrd: no viewer is spawned
    assert "no such recording" in capsys.readouterr().err


def test_display_problem_names_the_missing_display(tmp_path: Path) -> None:
    assert viewer.display_problem({}) == "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    absent = next(n for n in range(90, 200) if not Path(f"/tmp/.X11-unix/X{n}").exists())
    assert f"DISPLAY=:{absent} has no X server socket" in viewer.display_problem({"DISPLAY": f":{absent}"})
    assert "is not HOST:NUMBER" in viewer.display_problem({"DISPLAY": "nonsense"})
    (tmp_path / "wayland-7").touch()
    assert viewer.display_problem({"WAYLAND_DISPLAY": "wayland-7", "XDG_RUNTIME_DIR": str(tmp_path)}) is None
    assert "has no socket" in viewer.display_problem({"WAYLAND_DISPLAY": "wayland-8", "XDG_RUNTIME_DIR": str(tmp_path)})


def test_web_viewer_that_cannot_start_says_why_in_one_line(run_folder: Path, monkeypatch, capsys) -> None:
    monkeypatch.setattr(viewer, "rerun_command", lambda: [sys.executable, "-c", "print('no web viewer here')"])
    assert viewer.serve_web(run_folder / "run.rrd", "no display") == 1
    err = capsys.readouterr().err.strip()
    assert err == "foma view: no display; the web viewer did not start: no web viewer here"


def test_view_without_display_serves_the_web_viewer_on_loopback(run_folder: Path) -> None:
    """``foma view`` with DISPLAY and WAYLAND_DISPLAY unset: one line with a 127.0.0.1 address, stopped after 2 s."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    result = subprocess.run([sys.executable, "-m", "scenarios.apps.cli", "view", str(run_folder), "--serve-for", "2"],
                            capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr and "panicked" not in result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 1
    found = re.fullmatch(r"foma view: no display \(DISPLAY and WAYLAND_DISPLAY are unset\); web viewer at "
                         r"http://127\.0\.0\.1:(\d+)/\?url=rerun%2Bhttp%3A%2F%2F127\.0\.0\.1%3A(\d+)%2Fproxy "
                         r"\(stops after 2 s or Ctrl\+C\)", lines[0])  # fmt: skip
    assert found, lines[0]
    for port in map(int, found.groups()):  # the server is gone once the command has returned
        with socket.socket() as s:
            s.settimeout(1.0)
            assert s.connect_ex(("127.0.0.1", port)) != 0


def test_recording_is_not_the_global_stream() -> None:
    rec = new_recording()
    assert rr.get_global_data_recording() is not rec
