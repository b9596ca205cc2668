"""Rerun recordings of a run: ``DIR/run.rrd`` with a stored layout, and a live sink.

Entity layout and units: :mod:`scenarios.outputs.recording_layout`; the stored viewer layout:
:mod:`scenarios.outputs.recording_blueprint`; the top-down frame: :mod:`scenarios.outputs.road_frame`.
Series are sent with the columnar API, one ``send_columns`` call per series for a whole run
(:func:`write_recording`) or per ~100 ms block (:class:`LiveSink`). The top-down entities go block by
block in both (:class:`TopDownSender`), so a live sink and a whole run send the same rows: each path
point at most ``PATH_CHUNK_S / BLOCK_S`` times (its second's strip grows block by block).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from scenarios.core.parameters import ParameterError
from scenarios.outputs.recording_blueprint import TAB_SERIES, TopDownLayout, make_blueprint
from scenarios.outputs.recording_layout import (
    ABOUT_PATH,
    EVENTS_PATH,
    HULL_SPACING_S,
    PATH_CHUNK_S,
    SERIES,
    TIMELINE,
    TOPDOWN_PATH,
    WHEEL_SERIES,
    entity_name,
    path_chunk_entity,
    series_by_key,
    variant_root,
)
from scenarios.outputs.recording_text import scenario_markdown, shot_message
from scenarios.outputs.road_frame import RoadFrame, nice_125, nice_exaggeration, road_polyline
from scenarios.outputs.runfolder import (
    TRACE_COLUMNS,
    ReferenceTracker,
    RunData,
    atomic_output,
    gun_world_angle,
    hull_body_m,
    hull_outline_m,
    load_run,
    make_run,
    shot_indices,
    variant_colour,
)
from scenarios.outputs.viewer import RRD_NAME

__all__ = ["APPLICATION_ID", "RRD_NAME", "TIMELINE", "LiveSink", "TopDownSender", "entity_name", "log_run",
           "new_recording", "synthetic_run", "variant_root", "write_recording"]

APPLICATION_ID = "foma"
GUN_LENGTH_M = 6.0
RECOIL_ARROW_M = 8.0  # arrow length of the largest recoil force of the run
BLOCK_S = 0.1
#: lateral exaggeration of a live sink's top-down view (a whole run picks its own, :func:`nice_exaggeration`)
LIVE_EXAGGERATION = 20.0
SCALE_ALONG_M = 10.0


def _flip(points: np.ndarray) -> np.ndarray:
    """View (x, y up) to 2-D view coordinates (y down on screen)."""
    out = np.array(points, dtype=np.float32, copy=True)
    out[..., 1] *= -1.0
    return out


def _times(t_s: np.ndarray) -> list[rr.TimeColumn]:
    return [rr.TimeColumn(TIMELINE, duration=np.asarray(t_s, dtype=np.float64))]


# ---------------------------------------------------------------- series


def send_styles(rec: rr.RecordingStream, variant: str, order: Sequence[str]) -> None:
    """Static name (with unit), colour and width of every series and top-down entity of ``variant``."""
    root = variant_root(variant)
    rgb = variant_colour(variant, list(order))
    for s in SERIES:
        rec.log(f"{root}/{s.key}", rr.SeriesLines(colors=[rgb], names=[s.name(variant)], widths=[1.5]), static=True)
    for s, colour, _colour_name, width in WHEEL_SERIES:
        rec.log(f"{root}/{s.key}", rr.SeriesLines(colors=[colour], names=[s.name(variant)], widths=[width]),
                static=True)  # fmt: skip
    rec.log(f"{root}/topdown/hull", rr.LineStrips2D.from_fields(colors=[rgb], radii=[0.12], draw_order=30.0),
            static=True)  # fmt: skip
    rec.log(f"{root}/topdown/gun", rr.Arrows2D.from_fields(colors=[rgb], radii=[0.15], draw_order=31.0), static=True)
    rec.log(f"{root}/topdown/recoil", rr.Arrows2D.from_fields(colors=[[230, 40, 40]], radii=[0.2], draw_order=32.0),
            static=True)  # fmt: skip


def send_series(rec: rr.RecordingStream, variant: str, cols: Mapping[str, np.ndarray],
                extra: Mapping[str, np.ndarray]) -> None:  # fmt: skip
    """Every series of :data:`SERIES` and :data:`WHEEL_SERIES` whose column is there, one call each."""
    root = variant_root(variant)
    times = _times(cols["time_s"])
    for s in (*SERIES, *(w[0] for w in WHEEL_SERIES)):
        values = extra.get(s.column, cols.get(s.column))
        if values is None or not np.isfinite(values).any():  # e.g. the motor of the ideal actuator (NaN)
            continue
        rr.send_columns(f"{root}/{s.key}", indexes=times,
                        columns=rr.Scalars.columns(scalars=np.asarray(values) * s.factor), recording=rec)  # fmt: skip


# ---------------------------------------------------------------- top-down


def _stretched(angle_rad: np.ndarray, exaggeration: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit direction of ``angle_rad`` (against the road) after stretching the lateral axis."""
    c, s = np.cos(angle_rad), exaggeration * np.sin(angle_rad)
    norm = np.hypot(c, s)
    return c / norm, s / norm


class TopDownSender:
    """One variant's hull, gun, path and recoil arrows in the along-road view, block by block.

    View coordinates: x the distance driven [m], y the distance from the road times ``exaggeration``.
    Hulls keep their true size; a hull's and the gun's directions are stretched as the lateral axis
    is. Hull and gun every :data:`HULL_SPACING_S`; the path in one entity per :data:`PATH_CHUNK_S`,
    whose strip grows by each block's points; recoil arrows: at each shot, every shot so far.
    """

    def __init__(self, rec: rr.RecordingStream, variant: str, summary: Mapping[str, Any] | None, *,
                 exaggeration: float, recoil_scale_m_per_n: float, order: Sequence[str]) -> None:  # fmt: skip
        self.rec, self.variant, self.k = rec, variant, float(exaggeration)
        self.summary = dict(summary or {})
        self.body = hull_body_m(self.summary)
        self.colour = variant_colour(variant, list(order))
        self.scale = recoil_scale_m_per_n
        self._slot = -1  # last HULL_SPACING_S slot sent
        self._chunks: dict[int, list[np.ndarray]] = {}
        self._last_point: np.ndarray | None = None
        self._shots: list[tuple[float, np.ndarray, np.ndarray]] = []

    def view_xy(self, frame: Mapping[str, np.ndarray]) -> np.ndarray:
        return np.column_stack((frame["distance_m"], self.k * frame["offset_m"]))

    def send(self, cols: Mapping[str, np.ndarray], frame: Mapping[str, np.ndarray],
             block_ends: np.ndarray | None = None) -> None:  # fmt: skip
        """Samples of one block, or of several whose last indices are ``block_ends`` (a whole run sends the
        rows its blocks would); ``frame`` is :meth:`RoadFrame.update` of the same samples."""
        t = cols["time_s"]
        slots = np.floor(t / HULL_SPACING_S + 1e-6).astype(np.int64)
        new = np.flatnonzero(slots > np.maximum.accumulate(np.concatenate(([self._slot], slots[:-1]))))
        if slots.size:
            self._slot = max(self._slot, int(slots.max()))
        xy = self.view_xy(frame)
        if new.size:
            self._send_hulls(cols, frame, xy, new)
        ends = np.array([t.size - 1]) if block_ends is None else np.asarray(block_ends, dtype=np.int64)
        picks = np.union1d(new, ends)
        self._send_path(t[picks], xy[picks], np.isin(picks, ends))

    def _send_hulls(self, cols: Mapping[str, np.ndarray], frame: Mapping[str, np.ndarray], xy: np.ndarray,
                    idx: np.ndarray) -> None:  # fmt: skip
        root = variant_root(self.variant)
        rel = frame["relative_heading_rad"][idx]
        c, s = _stretched(rel, self.k)
        bx, by = self.body[:, 0], self.body[:, 1]
        hulls = np.empty((idx.size, bx.size, 2))
        hulls[:, :, 0] = xy[idx, 0, None] + c[:, None] * bx - s[:, None] * by
        hulls[:, :, 1] = xy[idx, 1, None] + s[:, None] * bx + c[:, None] * by
        times = _times(cols["time_s"][idx])
        rr.send_columns(f"{root}/topdown/hull", indexes=times,
                        columns=rr.LineStrips2D.columns(strips=_flip(hulls)).partition(np.ones(idx.size, np.int64)),
                        recording=self.rec)  # fmt: skip
        gun_rel = gun_world_angle(self.summary, cols)[idx] - cols["heading_rad"][idx]
        gc, gs = _stretched(rel + gun_rel, self.k)
        vectors = np.column_stack((gc, gs)) * GUN_LENGTH_M
        rr.send_columns(f"{root}/topdown/gun", indexes=times,
                        columns=rr.Arrows2D.columns(origins=_flip(xy[idx]), vectors=_flip(vectors)),
                        recording=self.rec)  # fmt: skip

    def _send_path(self, t: np.ndarray, points: np.ndarray, block_end: np.ndarray) -> None:
        """Path points; a row of a chunk's strip so far at each block end and where a block leaves the chunk."""
        chunk_of = np.floor(t / PATH_CHUNK_S + 1e-6).astype(np.int64)
        emit = block_end | np.append(chunk_of[1:] != chunk_of[:-1], True)
        for chunk in map(int, np.unique(chunk_of)):
            sel = np.flatnonzero(chunk_of == chunk)
            entity = path_chunk_entity(self.variant, chunk)
            strip = self._chunks.get(chunk)
            if strip is None:
                strip = self._chunks[chunk] = [] if self._last_point is None else [self._last_point]
                self.rec.log(entity, rr.LineStrips2D.from_fields(colors=[self.colour], radii=[0.1], draw_order=20.0),
                             static=True)  # fmt: skip
            base = len(strip)
            strip.extend(points[sel])
            self._last_point = points[sel[-1]]
            rows = np.flatnonzero(emit[sel])
            whole = _flip(np.array(strip))
            rr.send_columns(entity, indexes=_times(t[sel[rows]]),
                            columns=rr.LineStrips2D.columns(strips=[whole[: base + r + 1] for r in rows]).partition(
                                np.ones(rows.size, np.int64)), recording=self.rec)  # fmt: skip

    def shot(self, cols: Mapping[str, np.ndarray], frame: Mapping[str, np.ndarray]) -> None:
        """Record the shot at the one sample of ``cols`` (``frame`` its :class:`RoadFrame` coordinates) and send
        the arrows of every shot so far."""
        k = 0
        rel = float(frame["relative_heading_rad"][k])
        fx, fy = float(cols["dist_fx_n"][k]), float(cols["dist_fy_n"][k])
        if fx == 0.0 and fy == 0.0:  # no planar components recorded: along the bore, against the gun
            gun_rel = float(gun_world_angle(self.summary, cols)[k] - cols["heading_rad"][k])
            f = abs(float(cols["recoil_force_n"][k]))
            fx, fy = -f * math.cos(gun_rel), -f * math.sin(gun_rel)
        along = math.cos(rel) * fx - math.sin(rel) * fy
        across = math.sin(rel) * fx + math.cos(rel) * fy
        length = self.scale * math.hypot(fx, fy)
        norm = math.hypot(along, self.k * across) or 1.0
        vector = np.array([along, self.k * across]) / norm * length
        t_shot = float(cols["time_s"][k])
        self._shots.append((t_shot, self.view_xy(frame)[k], vector))
        origins = _flip(np.array([s[1] for s in self._shots]))
        vectors = _flip(np.array([s[2] for s in self._shots]))
        rr.send_columns(f"{variant_root(self.variant)}/topdown/recoil", indexes=_times([t_shot]),
                        columns=rr.Arrows2D.columns(origins=origins, vectors=vectors).partition([len(self._shots)]),
                        recording=self.rec)  # fmt: skip


def send_topdown_statics(rec: rr.RecordingStream, variants: Sequence[str], layout: TopDownLayout,
                         length_m: float, shots: Sequence[tuple[float, float]], has_road: bool) -> None:  # fmt: skip
    """Road (the view's x axis), scale bars, variant key and shot marks (``(time_s, distance_m)``)."""
    x0, x1 = layout.x_range
    y0, y1 = layout.y_range
    label = "road centre line" if has_road else "initial heading line (no road)"
    rec.log(f"{TOPDOWN_PATH}/road", rr.LineStrips2D([[[x0, 0.0], [length_m, 0.0]]], colors=[[200, 200, 200]],
                                                    radii=[0.08], labels=[label], draw_order=10.0), static=True)
    lateral_m = nice_125(0.25 * (y1 - y0) / layout.exaggeration)
    bx, by = x0 + 0.1 * (x1 - x0), y0 + 0.15 * (y1 - y0)
    bars = [[[bx, by], [bx + SCALE_ALONG_M, by]], [[bx, by], [bx, by + lateral_m * layout.exaggeration]]]
    rec.log(f"{TOPDOWN_PATH}/scale", rr.LineStrips2D(_flip(np.array(bars)), colors=[[240, 240, 240]], radii=[0.12],
                                                     labels=[f"{SCALE_ALONG_M:g} m along",
                                                             f"{lateral_m:g} m lateral (x{layout.exaggeration:g})"],
                                                     draw_order=40.0), static=True)  # fmt: skip
    step = (y1 - y0) / 10.0
    key = np.array([[x1 - 9.0, y1 - (i + 1) * step] for i in range(len(variants))])
    rec.log(f"{TOPDOWN_PATH}/key", rr.Points2D(_flip(key), radii=[0.6], labels=list(variants),
                                               colors=[variant_colour(v, list(variants)) for v in variants],
                                               draw_order=40.0), static=True)  # fmt: skip
    if shots:
        marks = np.array([[s, y0 + 0.05 * (y1 - y0)] for _t, s in shots])
        rec.log(f"{TOPDOWN_PATH}/shots", rr.Points2D(_flip(marks), radii=[0.5], colors=[[230, 40, 40]],
                                                     labels=[f"shot {i + 1} ({t:.2f} s)" for i, (t, _s) in
                                                             enumerate(shots)], draw_order=40.0), static=True)


# ---------------------------------------------------------------- whole run


def _blocks(n: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def _finite_range(values: Sequence[np.ndarray]) -> tuple[float, float] | None:
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if v.size]
    if not finite:
        return None
    return float(min(v.min() for v in finite)), float(max(v.max() for v in finite))


class _RunGeometry:
    """Per variant: derived columns and along-road frame; the run's exaggeration and view bounds."""

    def __init__(self, run: RunData) -> None:
        length = max(float(np.hypot(np.diff(c["x_m"]), np.diff(c["y_m"])).sum()) for c in run.traces.values())
        self.road = road_polyline(run.summary, length)
        self.length_m = length
        self.extra: dict[str, dict[str, np.ndarray]] = {}
        for v, cols in run.traces.items():
            extra = ReferenceTracker().update(cols)
            extra.update(RoadFrame(self.road).update(cols))
            self.extra[v] = extra
        largest = max(float(np.max(np.abs(e["offset_m"]))) for e in self.extra.values())
        self.exaggeration = nice_exaggeration(largest, length)
        front, rear, half = hull_outline_m(run.summary)
        reach = max(self.exaggeration * largest, half) + GUN_LENGTH_M + 2.0
        self.layout = TopDownLayout(x_range=(rear - 6.0, length + front + 24.0), y_range=(-reach, reach),
                                    exaggeration=self.exaggeration)  # fmt: skip

    def legend_ranges(self, run: RunData) -> dict[str, tuple[float, float]]:
        """Data range of the views that carry a legend (the first of each tab)."""
        keys = [keys[0] for _tab, keys in TAB_SERIES]
        by_key = series_by_key()
        out: dict[str, tuple[float, float]] = {}
        for key in keys:
            s = by_key[key]
            found = _finite_range([np.asarray(self.extra[v].get(s.column, c.get(s.column, np.zeros(0)))) * s.factor
                                   for v, c in run.traces.items()])  # fmt: skip
            if found is not None:
                out[key] = found
        return out


def log_run(rec: rr.RecordingStream, run: RunData, geometry: _RunGeometry | None = None) -> None:
    """Log every variant of ``run`` into ``rec``: series in whole-run calls, the top-down view by blocks."""
    geometry = geometry or _RunGeometry(run)
    order = run.variants
    peak_force = max(float(np.abs(c["recoil_force_n"]).max()) for c in run.traces.values())
    scale = RECOIL_ARROW_M / peak_force if peak_force > 0 else 0.0
    first_shots: list[tuple[float, float, float]] = []  # (time, distance, force) of the first variant's shots
    for variant, cols in run.traces.items():
        extra = geometry.extra[variant]
        send_styles(rec, variant, order)
        send_series(rec, variant, cols, extra)
        t = cols["time_s"]
        block = max(1, round(BLOCK_S / float(np.median(np.diff(t)))))
        sender = TopDownSender(rec, variant, run.summary, exaggeration=geometry.exaggeration,
                               recoil_scale_m_per_n=scale, order=order)  # fmt: skip
        frame_keys = ("distance_m", "offset_m", "relative_heading_rad")
        shots = shot_indices(cols["recoil_force_n"])
        sender.send(cols, extra, block_ends=np.array([b - 1 for _a, b in _blocks(t.size, block)]))
        for k in shots:
            a = int(k)
            sender.shot({c: v[a : a + 1] for c, v in cols.items()}, {f: extra[f][a : a + 1] for f in frame_keys})
        if not first_shots:
            first_shots = [(float(t[k]), float(extra["distance_m"][k]), float(cols["recoil_force_n"][k]))
                           for k in shots]
    send_topdown_statics(rec, order, geometry.layout, geometry.length_m, [(t, s) for t, s, _f in first_shots],
                         geometry.road is not None)  # fmt: skip
    if first_shots:
        rr.send_columns(EVENTS_PATH, indexes=_times([t for t, _s, _f in first_shots]),
                        columns=rr.TextLog.columns(text=[shot_message(i, t, f) for i, (t, _s, f) in
                                                         enumerate(first_shots)], level=["INFO"] * len(first_shots)),
                        recording=rec)  # fmt: skip
    rec.log(ABOUT_PATH, rr.TextDocument(scenario_markdown(run.summary, order, run.metrics),
                                        media_type=rr.MediaType.MARKDOWN), static=True)  # fmt: skip


def new_recording(recording_id: str | None = None) -> rr.RecordingStream:
    """A recording stream that is not the global one and sends nowhere until a sink is set."""
    return rr.RecordingStream(APPLICATION_ID, recording_id=recording_id, make_default=False, make_thread_default=False)


def write_recording(
    source: str | os.PathLike[str] | RunData | None = None,
    *,
    traces: Mapping[str, Mapping[str, Any]] | None = None,
    summary: dict[str, Any] | None = None,
    out: str | os.PathLike[str] | None = None,
) -> Path:
    """Write ``run.rrd`` (default ``DIR/run.rrd``) with the default blueprint stored in it.

    ``source`` is a run folder or a :class:`RunData`; or give ``traces`` (variant ->
    columns) and ``summary``. The file is written next to its place and moved there
    when complete. Bad input raises :class:`ParameterError`.
    """
    if isinstance(source, RunData):
        run = source
    elif source is not None:
        run = load_run(source)
    else:
        if traces is None or summary is None:
            raise ParameterError("write_recording: give a run folder, a RunData, or traces and summary")
        run = make_run(summary, traces)
    if out is None:
        if run.folder is None:
            raise ParameterError("write_recording: in-memory traces need an output path")
        out = run.folder / RRD_NAME
    out = Path(out)
    geometry = _RunGeometry(run)
    with atomic_output(out) as tmp:
        rec = new_recording()
        rec.save(tmp, default_blueprint=make_blueprint(run.variants, geometry.layout, geometry.legend_ranges(run)))
        log_run(rec, run, geometry)
        rec.flush()
        rec.disconnect()
    return out


# ---------------------------------------------------------------- live sink


class LiveSink:
    """Buffers samples of one variant in preallocated arrays and sends ~100 ms blocks.

    For a 1 kHz loop: :meth:`append` costs a row copy; every ``block_s`` of samples
    :meth:`flush` sends each series with one ``send_columns`` call, in the same entity
    layout as :func:`write_recording` (the distance from the road measured from the line of the
    first heading when ``summary`` records no road). ``rec`` is any recording stream: connected to a viewer
    (``rec.connect_grpc()`` / ``rec.spawn()``) or saved to a file (tests). Columns are
    :data:`TRACE_COLUMNS` plus any of ``extra_columns`` (e.g. ``heading_dev_rad``, ``lateral_dev_m``).
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        variant: str,
        *,
        base_step_s: float,
        block_s: float = BLOCK_S,
        summary: dict[str, Any] | None = None,
        variant_order: Sequence[str] | None = None,
        extra_columns: Sequence[str] = (),
        recoil_scale_m_per_n: float = RECOIL_ARROW_M / 1.0e6,
        shot_threshold_n: float = 1.0e3,
        lateral_exaggeration: float = LIVE_EXAGGERATION,
        road_length_m: float = 1000.0,
    ) -> None:
        if not base_step_s > 0 or not block_s >= base_step_s:
            raise ParameterError("LiveSink: need base_step_s > 0 and block_s >= base_step_s")
        self.rec, self.variant = rec, variant
        self.summary = summary or {}
        order = list(variant_order or [variant])
        self.columns: tuple[str, ...] = TRACE_COLUMNS + tuple(c for c in extra_columns if c not in TRACE_COLUMNS)
        self.index = {c: i for i, c in enumerate(self.columns)}
        self.capacity = max(1, round(block_s / base_step_s))
        self._buf = np.zeros((self.capacity, len(self.columns)))
        self._n = 0
        self._tracker = ReferenceTracker()
        road = road_polyline(self.summary, road_length_m)
        self._frame = RoadFrame(road)
        self._topdown = TopDownSender(rec, variant, self.summary, exaggeration=lateral_exaggeration,
                                      recoil_scale_m_per_n=recoil_scale_m_per_n, order=order)  # fmt: skip
        self._pulse: tuple[float, dict[str, np.ndarray], dict[str, np.ndarray]] | None = None  # (|F|, sample, frame)
        self._threshold = shot_threshold_n
        self._log_events = variant == order[0]
        self._shots = 0
        self.blocks_sent = 0
        self.samples_sent = 0
        send_styles(rec, variant, order)

    def append(self, row: Sequence[float] | np.ndarray) -> None:
        """One sample, values in :attr:`columns` order."""
        self._buf[self._n] = row
        self._n += 1
        if self._n == self.capacity:
            self.flush()

    def flush(self) -> None:
        """Send the buffered samples (if any) as one block."""
        n = self._n
        if n == 0:
            return
        block = self._buf[:n]
        cols = {c: block[:, i].copy() for c, i in self.index.items()}
        extra = self._tracker.update(cols)
        frame = self._frame.update(cols)
        extra.update(frame)
        send_series(self.rec, self.variant, cols, extra)
        self._topdown.send(cols, frame)
        # shots: a pulse is complete when the force falls back under the threshold
        force = np.abs(cols["recoil_force_n"])
        for j in np.flatnonzero((force > self._threshold) | (self._pulse is not None)):
            if force[j] > self._threshold:
                if self._pulse is None or force[j] > self._pulse[0]:
                    self._pulse = (float(force[j]), {c: v[j : j + 1] for c, v in cols.items()},
                                   {f: v[j : j + 1] for f, v in frame.items()})  # fmt: skip
            elif self._pulse is not None:
                self._end_pulse()
        self.blocks_sent += 1
        self.samples_sent += n
        self._n = 0

    def _end_pulse(self) -> None:
        force, sample, frame = self._pulse
        self._pulse = None
        self._topdown.shot(sample, frame)
        if self._log_events:
            t = float(sample["time_s"][0])
            rr.send_columns(EVENTS_PATH, indexes=_times([t]),
                            columns=rr.TextLog.columns(text=[shot_message(self._shots, t, force)], level=["INFO"]),
                            recording=self.rec)  # fmt: skip
        self._shots += 1

    def close(self) -> None:
        """Flush the last partial block and any pulse still under way."""
        self.flush()
        if self._pulse is not None:
            self._end_pulse()


# ---------------------------------------------------------------- logging cost


def synthetic_run(duration_s: float = 10.0, step_s: float = 1e-3, variants: Sequence[str] | None = None,
                  shot_times_s: Sequence[float] = (2.0,)) -> RunData:  # fmt: skip
    """A physically plausible run (40 km/h straight, broadside shots), for tests and timing."""
    variants = list(variants or ("driver_only", "foma_pid", "foma_lqr", "foma_ff", "ideal_actuator"))
    t = np.arange(round(duration_s / step_s) + 1) * step_s
    speed = 40 / 3.6
    traces = {}
    for i, v in enumerate(variants):
        gain = 1.0 if v == "driver_only" else 0.25 / (1 + 0.3 * i)
        f = np.zeros_like(t)
        r = np.zeros_like(t)
        for ts in shot_times_s:
            tau = t - ts
            on = (tau >= 0) & (tau < 0.012)
            f[on] += 4.0e5 * np.sin(np.pi * tau[on] / 0.012)
            after = tau >= 0
            r[after] += gain * 0.05 * np.exp(-tau[after] / 0.6) * np.sin(2 * np.pi * 0.8 * tau[after])
        heading = np.concatenate(([0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * step_s)))
        x = np.concatenate(([0.0], np.cumsum(speed * np.cos(heading[1:]) * step_s)))
        y = np.concatenate(([0.0], np.cumsum(speed * np.sin(heading[1:]) * step_s)))
        corr = -0.02 * (r / 0.05) * (0 if v == "driver_only" else 1)
        drv = -0.3 * heading - 0.05 * y
        cmd = drv + corr
        act = np.concatenate((np.zeros(5), cmd[:-5]))
        volt = np.clip(200 * (cmd - act), -24, 24)
        traces[v] = {
            "time_s": t, "x_m": x, "y_m": y, "heading_rad": heading, "lateral_velocity_m_s": 0.3 * r,
            "yaw_rate_rad_s": r, "yaw_rate_ref_rad_s": np.zeros_like(t), "sideslip_rad": 0.3 * r / speed,
            "lateral_accel_m_s2": speed * r, "driver_wheel_angle_rad": drv, "foma_correction_rad": corr,
            "wheel_angle_cmd_rad": cmd, "wheel_angle_rad": act, "column_angle_rad": 20 * act,
            "motor_voltage_v": volt, "motor_current_a": 2.5 * volt, "recoil_force_n": f,
            "dist_fx_n": np.zeros_like(t), "dist_fy_n": -f, "dist_mz_nm": -0.4 * f,
        }  # fmt: skip
    metrics = {v: {"peak_heading_dev_rad": float(np.abs(c["heading_rad"]).max()),
                   "lateral_dev_at_end_m": float(abs(c["y_m"][-1])),
                   "peak_yaw_rate_dev_rad_s": float(np.abs(c["yaw_rate_rad_s"]).max())}
               for v, c in traces.items()}  # fmt: skip
    summary = {"scenario": {"turret": {"mode": "fixed", "azimuth_rad": np.pi / 2}, "time": {"base_step_s": step_s}},
               "variants": {v: {"metrics": m} for v, m in metrics.items()}}  # fmt: skip
    return make_run(summary, traces)
