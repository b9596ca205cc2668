"""run.rrd from a run folder and the live sink, read back with Rerun's own reader (no viewer)."""

from __future__ import annotations

import json
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from scenarios.apps import cli
from scenarios.core.parameters import ParameterError
from scenarios.outputs.recording import (
    PANELS,
    SERIES,
    LiveSink,
    new_recording,
    synthetic_run,
    variant_root,
    write_recording,
)
from scenarios.outputs.runfolder import TRACE_COLUMNS, derived_signals, load_run, save_run

VARIANTS = ["driver_only", "foma_pid", "foma_lqr", "foma_ff", "ideal_actuator"]
TOPDOWN = ("hull", "gun", "path", "reference_path", "recoil")


def read_rrd(path: Path) -> tuple[dict[str, list], dict[str, int], list[str]]:
    """Temporal chunks by entity, static row counts by entity, and the blueprint's view names."""
    reader = RrdReader(path)
    temporal: dict[str, list] = defaultdict(list)
    static: dict[str, int] = defaultdict(int)
    for chunk in reader.stream():
        if chunk.is_static:
            static[chunk.entity_path] += chunk.num_rows
        else:
            temporal[chunk.entity_path].append(chunk)
    names = []
    for bp in reader.blueprints():
        for chunk in reader.stream(store=bp):
            batch = chunk.to_record_batch()
            if "ViewBlueprint:display_name" in batch.schema.names:
                names += [n for row in batch.column("ViewBlueprint:display_name").to_pylist() for n in row or []]
    return temporal, static, names


def series_values(chunks: list) -> tuple[np.ndarray, np.ndarray]:
    """(sim_time in s, scalar) of a Scalars entity, sorted by time."""
    t, y = [], []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        t.append(batch.column("sim_time").cast("int64").to_numpy() * 1e-9)
        y.append(np.array([row[0] for row in batch.column("Scalars:scalars").to_pylist()]))
    t_all, y_all = np.concatenate(t), np.concatenate(y)
    order = np.argsort(t_all, kind="stable")
    return t_all[order], y_all[order]


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    save_run(synthetic_run(duration_s=3.0, step_s=1e-3, variants=VARIANTS, shot_times_s=(1.0, 2.0)), folder)
    write_recording(folder)
    return folder


def test_entities_and_one_sample_per_step(run_folder: Path) -> None:
    temporal, static, _ = read_rrd(run_folder / "run.rrd")
    run = load_run(run_folder)
    for v in VARIANTS:
        root = variant_root(v)
        t_ref = run.traces[v]["time_s"]
        for sub, col, *_ in SERIES:
            path = f"{root}/{sub}"
            assert static[path] >= 1, f"{path}: no series style"
            t, y = series_values(temporal[path])
            assert t.size == t_ref.size, f"{path}: {t.size} samples for {t_ref.size} steps"
            np.testing.assert_allclose(t, t_ref, atol=1e-9)
            source = derived_signals(run.traces[v]) if col in ("heading_dev_rad", "lateral_dev_m") else run.traces[v]
            np.testing.assert_allclose(y, source[col], rtol=1e-12, atol=1e-12)
        for sub in ("hull", "gun"):
            assert sum(c.num_rows for c in temporal[f"{root}/topdown/{sub}"]) == t_ref.size
        assert sum(c.num_rows for c in temporal[f"{root}/topdown/recoil"]) == 2  # one row per shot
        assert sum(c.num_rows for c in temporal[f"{root}/topdown/path"]) == 30  # every 100 ms
    assert {p.split("/")[2] for p in temporal} == set(VARIANTS)
    for chunks in temporal.values():
        assert all(c.timeline_names == ["sim_time"] for c in chunks)


def test_blueprint_stored_with_every_panel(run_folder: Path) -> None:
    reader = RrdReader(run_folder / "run.rrd")
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    _, _, names = read_rrd(run_folder / "run.rrd")
    for _key, title in PANELS:
        assert title in names
        assert "[" in title and "]" in title  # unit in the title
    assert any(n.startswith("Top-down") for n in names)
    assert len(names) == len(PANELS) + 1


def test_hull_polygon_rotates_with_heading(run_folder: Path) -> None:
    temporal, _, _ = read_rrd(run_folder / "run.rrd")
    cols = load_run(run_folder).traces["driver_only"]
    k = int(np.argmax(np.abs(cols["heading_rad"])))
    assert abs(cols["heading_rad"][k]) > 1e-3
    rows = [r for c in temporal[f"{variant_root('driver_only')}/topdown/hull"]
            for r in c.to_record_batch().column("LineStrips2D:strips").to_pylist()]  # fmt: skip
    poly = np.array(rows[k][0])  # one strip per row; y is logged negated (2-D view y down)
    rear_right, front_right = poly[0], poly[1]
    angle = np.arctan2(-(front_right[1] - rear_right[1]), front_right[0] - rear_right[0])
    assert angle == pytest.approx(cols["heading_rad"][k], abs=1e-5)
    centre = poly[:5].mean(axis=0)
    assert abs(centre[0] - cols["x_m"][k]) < 5.0


def test_in_memory_traces_and_logging_cost(tmp_path: Path) -> None:
    run = synthetic_run(duration_s=10.0, step_s=1e-3)  # the realistic size: 10 s at 1 ms, 5 variants
    t0 = time.perf_counter()
    out = write_recording(traces=run.traces, summary=run.summary, out=tmp_path / "mem.rrd")
    elapsed = time.perf_counter() - t0
    print(f"run.rrd for 5 variants x 10001 samples: {elapsed:.3f} s")
    assert out.is_file() and elapsed < 10.0
    assert [p.name for p in tmp_path.iterdir()] == ["mem.rrd"]  # no temp file left


def test_live_sink_blocks_match_whole_run(tmp_path: Path) -> None:
    run = synthetic_run(duration_s=1.05, step_s=1e-3, variants=["foma_pid"], shot_times_s=(0.5,))
    cols = run.traces["foma_pid"]
    rec = new_recording()
    rec.save(tmp_path / "live.rrd")
    sink = LiveSink(rec, "foma_pid", base_step_s=1e-3, summary=run.summary, recoil_scale_m_per_n=2e-5)
    data = np.column_stack([cols[c] for c in TRACE_COLUMNS])
    for row in data:
        sink.append(row)
    sink.close()
    rec.flush()
    rec.disconnect()
    assert sink.capacity == 100 and sink.blocks_sent == 11 and sink.samples_sent == data.shape[0]
    live, _, _ = read_rrd(tmp_path / "live.rrd")
    write_recording(run, out=tmp_path / "whole.rrd")
    whole, _, _ = read_rrd(tmp_path / "whole.rrd")
    assert set(live) == set(whole)  # same entity layout
    for sub, *_ in SERIES:
        path = f"{variant_root('foma_pid')}/{sub}"
        assert len(live[path]) >= 1
        t_l, y_l = series_values(live[path])
        t_w, y_w = series_values(whole[path])
        assert t_l.size == data.shape[0]
        np.testing.assert_allclose(t_l, t_w, atol=1e-9)
        np.testing.assert_allclose(y_l, y_w, rtol=1e-9, atol=1e-12)
    recoil = live[f"{variant_root('foma_pid')}/topdown/recoil"]
    assert sum(c.num_rows for c in recoil) == 1
    assert sum(c.num_rows for c in live[f"{variant_root('foma_pid')}/topdown/path"]) == 11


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
    summary = json.loads((good / "summary.json").read_text())
    assert "variants" in summary


def test_view_missing_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["view", str(tmp_path)]) == 2  # folder without run.rrd: no viewer is spawned
    assert "no such recording" in capsys.readouterr().err


def test_recording_is_not_the_global_stream() -> None:
    rec = new_recording()
    assert rr.get_global_data_recording() is not rec
