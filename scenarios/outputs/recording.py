"""Rerun recordings of a run: ``DIR/run.rrd`` with a stored layout, and a live sink.

Entity layout (one subtree per variant, so variants overlay and toggle)::

    /variants/<variant>/yaw_rate/actual         Scalars  [rad/s]
    /variants/<variant>/yaw_rate/reference      Scalars  [rad/s]
    /variants/<variant>/heading_dev             Scalars  [rad]
    /variants/<variant>/lateral_dev             Scalars  [m]
    /variants/<variant>/sideslip                Scalars  [rad]
    /variants/<variant>/lateral_accel           Scalars  [m/s^2]
    /variants/<variant>/wheel_angle/command     Scalars  [rad]  (also actual, driver, correction)
    /variants/<variant>/motor_voltage           Scalars  [V]
    /variants/<variant>/motor_current           Scalars  [A]
    /variants/<variant>/recoil_force            Scalars  [N]
    /variants/<variant>/dist_yaw_moment         Scalars  [N m]
    /variants/<variant>/topdown/hull            LineStrips2D, hull outline at every sample
    /variants/<variant>/topdown/gun             Arrows2D, gun direction at every sample
    /variants/<variant>/topdown/path            LineStrips2D, path driven so far (every ~100 ms)
    /variants/<variant>/topdown/reference_path  LineStrips2D, intended path so far
    /variants/<variant>/topdown/recoil          Arrows2D, recoil force at each shot so far

Everything is on the ``sim_time`` duration timeline. The top-down view shows world x to
the right and world y (left of the initial heading) up: the 2-D view's y axis points down,
so the y coordinate is logged negated. Series are sent with the columnar API, one
``send_columns`` call per series for a whole run (:func:`write_recording`) or per
~100 ms block (:class:`LiveSink`).
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from scenarios.core.parameters import ParameterError
from scenarios.outputs.runfolder import (
    TRACE_COLUMNS,
    ReferenceTracker,
    RunData,
    atomic_output,
    gun_world_angle,
    hull_polygons,
    load_run,
    make_run,
    shot_indices,
    variant_colour,
)

APPLICATION_ID = "foma"
TIMELINE = "sim_time"
RRD_NAME = "run.rrd"

#: time-series panels: (entity sub-path shared by the panel's series, title with units)
PANELS: tuple[tuple[str, str], ...] = (
    ("yaw_rate", "Yaw rate, actual and reference [rad/s]"),
    ("heading_dev", "Heading deviation [rad]"),
    ("lateral_dev", "Lateral deviation [m]"),
    ("sideslip", "Sideslip [rad]"),
    ("lateral_accel", "Lateral acceleration [m/s²]"),
    ("wheel_angle", "Road-wheel angle: command, actual, driver, correction [rad]"),
    ("motor_voltage", "Motor voltage [V]"),
    ("motor_current", "Motor current [A]"),
    ("recoil_force", "Recoil force [N]"),
    ("dist_yaw_moment", "Disturbance yaw moment [N·m]"),
)

#: series: (entity sub-path, source column, label suffix, lightness 0..1, line width)
SERIES: tuple[tuple[str, str, str, float, float], ...] = (
    ("yaw_rate/actual", "yaw_rate_rad_s", "actual", 0.0, 2.0),
    ("yaw_rate/reference", "yaw_rate_ref_rad_s", "reference", 0.5, 1.0),
    ("heading_dev", "heading_dev_rad", "", 0.0, 2.0),
    ("lateral_dev", "lateral_dev_m", "", 0.0, 2.0),
    ("sideslip", "sideslip_rad", "", 0.0, 2.0),
    ("lateral_accel", "lateral_accel_m_s2", "", 0.0, 2.0),
    ("wheel_angle/command", "wheel_angle_cmd_rad", "command", 0.45, 1.0),
    ("wheel_angle/actual", "wheel_angle_rad", "actual", 0.0, 2.0),
    ("wheel_angle/driver", "driver_wheel_angle_rad", "driver", 0.65, 1.0),
    ("wheel_angle/correction", "foma_correction_rad", "correction", 0.3, 1.0),
    ("motor_voltage", "motor_voltage_v", "", 0.0, 1.5),
    ("motor_current", "motor_current_a", "", 0.0, 1.5),
    ("recoil_force", "recoil_force_n", "", 0.0, 1.5),
    ("dist_yaw_moment", "dist_mz_nm", "", 0.0, 1.5),
)

GUN_LENGTH_M = 6.0
RECOIL_ARROW_M = 8.0  # arrow length of the largest recoil force of the run
PATH_POINT_SPACING_S = 0.01
BLOCK_S = 0.1


def entity_name(variant: str) -> str:
    """Variant name as one entity-path part (letters, digits, ``_``, ``-``)."""
    return re.sub(r"[^A-Za-z0-9_\-]", "_", variant) or "_"


def variant_root(variant: str) -> str:
    return f"/variants/{entity_name(variant)}"


def _shade(rgb: tuple[int, int, int], lightness: float) -> list[int]:
    return [round(c + (255 - c) * lightness) for c in rgb]


def _flip(points: np.ndarray) -> np.ndarray:
    """World (x, y) to 2-D view coordinates (y down on screen)."""
    out = np.array(points, dtype=np.float32, copy=True)
    out[..., 1] *= -1.0
    return out


# ---------------------------------------------------------------- blueprint


def make_blueprint(variants: Sequence[str], bounds: tuple[float, float, float, float] | None = None) -> rrb.Blueprint:
    """Top-down view on the left, the time-series panels in a grid on the right."""
    roots = [variant_root(v) for v in variants]
    panels = [
        rrb.TimeSeriesView(
            name=title,
            origin="/",
            contents=[f"+ {root}/{key}/**" for root in roots],
            plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop, visible=True),
        )
        for key, title in PANELS
    ]
    kwargs: dict[str, Any] = {}
    if bounds is not None:
        kwargs["visual_bounds"] = rrb.VisualBounds2D(x_range=bounds[:2], y_range=bounds[2:])
    topdown = rrb.Spatial2DView(
        name="Top-down: paths, hull, gun, recoil [m] (x right, y up)",
        origin="/",
        contents=[f"+ {root}/topdown/**" for root in roots],
        **kwargs,
    )
    return rrb.Blueprint(
        rrb.Horizontal(topdown, rrb.Grid(*panels, grid_columns=2), column_shares=[2, 3]),
        rrb.TimePanel(expanded=True),
        collapse_panels=False,
    )


def _bounds(run: RunData) -> tuple[float, float, float, float]:
    xs = np.concatenate([c["x_m"] for c in run.traces.values()])
    ys = -np.concatenate([c["y_m"] for c in run.traces.values()])
    margin = 10.0
    x0, x1 = float(xs.min()) - margin, float(xs.max()) + margin
    y0, y1 = float(ys.min()) - margin, float(ys.max()) + margin
    half = 0.5 * max(x1 - x0, y1 - y0) * 0.35  # the path is long and thin; keep the hull visible
    ym = 0.5 * (y0 + y1)
    return x0, x1, min(y0, ym - half), max(y1, ym + half)


# ---------------------------------------------------------------- sending


def _send_styles(rec: rr.RecordingStream, variant: str, order: Sequence[str]) -> None:
    root = variant_root(variant)
    rgb = variant_colour(variant, list(order))
    for sub, _col, label, lightness, width in SERIES:
        name = f"{variant} {label}".strip()
        rec.log(f"{root}/{sub}", rr.SeriesLines(colors=[_shade(rgb, lightness)], names=[name], widths=[width]),
                static=True)  # fmt: skip
    rec.log(f"{root}/topdown/hull", rr.LineStrips2D.from_fields(colors=[rgb], radii=[0.08]), static=True)
    rec.log(f"{root}/topdown/gun", rr.Arrows2D.from_fields(colors=[_shade(rgb, 0.2)], radii=[0.12]), static=True)
    rec.log(f"{root}/topdown/path", rr.LineStrips2D.from_fields(colors=[rgb], radii=[0.05], labels=[variant]),
            static=True)  # fmt: skip
    rec.log(f"{root}/topdown/reference_path",
            rr.LineStrips2D.from_fields(colors=[_shade(rgb, 0.6)], radii=[0.03]), static=True)  # fmt: skip
    rec.log(f"{root}/topdown/recoil", rr.Arrows2D.from_fields(colors=[[220, 30, 30]], radii=[0.15]), static=True)


def _send_samples(
    rec: rr.RecordingStream,
    variant: str,
    cols: Mapping[str, np.ndarray],
    derived: Mapping[str, np.ndarray],
    gun_angle: np.ndarray,
    hulls: np.ndarray,
) -> None:
    """Every per-sample series of one block (or a whole run): one ``send_columns`` per entity."""
    root = variant_root(variant)
    times = rr.TimeColumn(TIMELINE, duration=cols["time_s"])
    for sub, col, _label, _l, _w in SERIES:
        values = derived[col] if col in derived else cols[col]
        rr.send_columns(f"{root}/{sub}", indexes=[times], columns=rr.Scalars.columns(scalars=values), recording=rec)
    n = hulls.shape[0]
    rr.send_columns(
        f"{root}/topdown/hull",
        indexes=[times],
        columns=rr.LineStrips2D.columns(strips=_flip(hulls)).partition(np.ones(n, dtype=np.int64)),
        recording=rec,
    )
    origins = _flip(np.column_stack((cols["x_m"], cols["y_m"])))
    vectors = _flip(np.column_stack((np.cos(gun_angle), np.sin(gun_angle))) * GUN_LENGTH_M)
    rr.send_columns(f"{root}/topdown/gun", indexes=[times],
                    columns=rr.Arrows2D.columns(origins=origins, vectors=vectors), recording=rec)  # fmt: skip


def _send_paths(
    rec: rr.RecordingStream, variant: str, times_s: np.ndarray, paths: list[np.ndarray], refs: list[np.ndarray]
) -> None:
    """Paths so far, one row per entry of ``times_s``."""
    root = variant_root(variant)
    idx = [rr.TimeColumn(TIMELINE, duration=times_s)]
    ones = np.ones(len(paths), dtype=np.int64)
    rr.send_columns(f"{root}/topdown/path", indexes=idx,
                    columns=rr.LineStrips2D.columns(strips=[_flip(p) for p in paths]).partition(ones),
                    recording=rec)  # fmt: skip
    rr.send_columns(f"{root}/topdown/reference_path", indexes=idx,
                    columns=rr.LineStrips2D.columns(strips=[_flip(p) for p in refs]).partition(ones),
                    recording=rec)  # fmt: skip


def _world_force(cols: Mapping[str, np.ndarray], k: int, gun_angle: np.ndarray) -> np.ndarray:
    """Recoil force on the hull in world axes at sample ``k`` (body ``dist_fx/fy`` rotated by heading)."""
    fx, fy = float(cols["dist_fx_n"][k]), float(cols["dist_fy_n"][k])
    if fx == 0.0 and fy == 0.0:  # no planar components recorded: along the bore, against the gun
        f = abs(float(cols["recoil_force_n"][k]))
        return -f * np.array([np.cos(gun_angle[k]), np.sin(gun_angle[k])])
    c, s = np.cos(cols["heading_rad"][k]), np.sin(cols["heading_rad"][k])
    return np.array([c * fx - s * fy, s * fx + c * fy])


def _send_shots(rec: rr.RecordingStream, variant: str, shots: list[tuple[float, np.ndarray, np.ndarray]],
                scale_m_per_n: float, first: int = 0) -> None:  # fmt: skip
    """Recoil arrows: at the time of shot ``i`` (from ``first`` on) every arrow of shots ``0..i``."""
    if len(shots) <= first:
        return
    times = np.array([s[0] for s in shots[first:]])
    origins = [_flip(np.array([s[1] for s in shots[: i + 1]])) for i in range(first, len(shots))]
    vectors = [_flip(np.array([s[2] for s in shots[: i + 1]]) * scale_m_per_n) for i in range(first, len(shots))]
    lengths = np.array([len(o) for o in origins], dtype=np.int64)
    rr.send_columns(
        f"{variant_root(variant)}/topdown/recoil",
        indexes=[rr.TimeColumn(TIMELINE, duration=times)],
        columns=rr.Arrows2D.columns(origins=np.concatenate(origins), vectors=np.concatenate(vectors)).partition(
            lengths
        ),
        recording=rec,
    )


def _decimation(times_s: np.ndarray) -> int:
    dt = float(np.median(np.diff(times_s))) if times_s.size > 1 else PATH_POINT_SPACING_S
    return max(1, round(PATH_POINT_SPACING_S / dt))


def log_run(rec: rr.RecordingStream, run: RunData) -> None:
    """Log every variant of ``run`` into ``rec`` (whole-run columnar calls)."""
    order = run.variants
    peak_force = max(float(np.abs(c["recoil_force_n"]).max()) for c in run.traces.values())
    scale = RECOIL_ARROW_M / peak_force if peak_force > 0 else 0.0
    for variant, cols in run.traces.items():
        _send_styles(rec, variant, order)
        derived = ReferenceTracker().update(cols)
        gun = gun_world_angle(run.summary, cols)
        _send_samples(rec, variant, cols, derived, gun, hull_polygons(run.summary, cols))
        t = cols["time_s"]
        step = _decimation(t)
        block = max(1, round(BLOCK_S / float(np.median(np.diff(t)))))
        ends = list(range(block, t.size, block))
        if not ends or ends[-1] != t.size - 1:
            ends.append(t.size - 1)
        xy = np.column_stack((cols["x_m"], cols["y_m"]))
        ref = np.column_stack((derived["x_ref_m"], derived["y_ref_m"]))
        paths = [np.vstack((xy[: e + 1 : step], xy[e])) for e in ends]
        refs = [np.vstack((ref[: e + 1 : step], ref[e])) for e in ends]
        _send_paths(rec, variant, t[ends], paths, refs)
        shots = [
            (float(t[k]), xy[k].copy(), _world_force(cols, int(k), gun)) for k in shot_indices(cols["recoil_force_n"])
        ]
        _send_shots(rec, variant, shots, scale)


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
    with atomic_output(out) as tmp:
        rec = new_recording()
        rec.save(tmp, default_blueprint=make_blueprint(run.variants, _bounds(run)))
        log_run(rec, run)
        rec.flush()
        rec.disconnect()
    return out


# ---------------------------------------------------------------- live sink


class LiveSink:
    """Buffers samples of one variant in preallocated arrays and sends ~100 ms blocks.

    For a 1 kHz loop: :meth:`append` costs a row copy; every ``block_s`` of samples
    :meth:`flush` sends each series with one ``send_columns`` call, in the same entity
    layout as :func:`write_recording`. ``rec`` is any recording stream: connected to a
    viewer (``rec.connect_grpc()`` / ``rec.spawn()``) or saved to a file (tests).
    Columns are :data:`TRACE_COLUMNS` plus any of ``extra_columns``
    (e.g. ``heading_dev_rad``, ``lateral_dev_m``).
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
    ) -> None:
        if not base_step_s > 0 or not block_s >= base_step_s:
            raise ParameterError("LiveSink: need base_step_s > 0 and block_s >= base_step_s")
        self.rec, self.variant = rec, variant
        self.summary = summary or {}
        self.columns: tuple[str, ...] = TRACE_COLUMNS + tuple(c for c in extra_columns if c not in TRACE_COLUMNS)
        self.index = {c: i for i, c in enumerate(self.columns)}
        self.capacity = max(1, round(block_s / base_step_s))
        self._buf = np.zeros((self.capacity, len(self.columns)))
        self._n = 0
        self._tracker = ReferenceTracker()
        self._path_step = max(1, round(PATH_POINT_SPACING_S / base_step_s))
        self._path_cap = 4096
        self._path = np.zeros((self._path_cap, 2))
        self._ref = np.zeros((self._path_cap, 2))
        self._path_n = 0
        self._since_point = 0
        self._shots: list[tuple[float, np.ndarray, np.ndarray]] = []
        self._pulse: tuple[float, float, np.ndarray, np.ndarray] | None = None  # (|F|, t, xy, F)
        self._scale = recoil_scale_m_per_n
        self._threshold = shot_threshold_n
        self.blocks_sent = 0
        self.samples_sent = 0
        _send_styles(rec, variant, list(variant_order or [variant]))

    def append(self, row: Sequence[float] | np.ndarray) -> None:
        """One sample, values in :attr:`columns` order."""
        self._buf[self._n] = row
        self._n += 1
        if self._n == self.capacity:
            self.flush()

    def _grow_path(self) -> None:
        self._path_cap *= 2
        self._path = np.resize(self._path, (self._path_cap, 2))
        self._ref = np.resize(self._ref, (self._path_cap, 2))

    def flush(self) -> None:
        """Send the buffered samples (if any) as one block."""
        n = self._n
        if n == 0:
            return
        block = self._buf[:n]
        cols = {c: block[:, i].copy() for c, i in self.index.items()}
        derived = self._tracker.update(cols)
        gun = gun_world_angle(self.summary, cols)
        _send_samples(self.rec, self.variant, cols, derived, gun, hull_polygons(self.summary, cols))
        # path points every PATH_POINT_SPACING_S, plus the newest sample
        first = (self._path_step - self._since_point) % self._path_step
        picks = np.arange(first, n, self._path_step)
        self._since_point = (n - 1 - picks[-1]) + 1 if picks.size else self._since_point + n
        while self._path_n + picks.size + 1 > self._path_cap:
            self._grow_path()
        k = self._path_n
        self._path[k : k + picks.size] = np.column_stack((cols["x_m"][picks], cols["y_m"][picks]))
        self._ref[k : k + picks.size] = np.column_stack((derived["x_ref_m"][picks], derived["y_ref_m"][picks]))
        self._path_n += picks.size
        m = self._path_n
        last_xy = np.array([[cols["x_m"][-1], cols["y_m"][-1]]])
        last_ref = np.array([[derived["x_ref_m"][-1], derived["y_ref_m"][-1]]])
        _send_paths(self.rec, self.variant, cols["time_s"][-1:], [np.vstack((self._path[:m], last_xy))],
                    [np.vstack((self._ref[:m], last_ref))])  # fmt: skip
        # shots: a pulse is complete when the force falls back under the threshold
        done_before = len(self._shots)
        force = np.abs(cols["recoil_force_n"])
        for j in np.flatnonzero((force > self._threshold) | (self._pulse is not None)):
            if force[j] > self._threshold:
                if self._pulse is None or force[j] > self._pulse[0]:
                    xy = np.array([cols["x_m"][j], cols["y_m"][j]])
                    self._pulse = (float(force[j]), float(cols["time_s"][j]), xy, _world_force(cols, int(j), gun))
            elif self._pulse is not None:
                _f, t_peak, xy, f_world = self._pulse
                self._shots.append((t_peak, xy, f_world))
                self._pulse = None
        _send_shots(self.rec, self.variant, self._shots, self._scale, first=done_before)
        self.blocks_sent += 1
        self.samples_sent += n
        self._n = 0

    def close(self) -> None:
        """Flush the last partial block and any pulse still under way."""
        self.flush()
        if self._pulse is not None:
            _f, t_peak, xy, f_world = self._pulse
            self._shots.append((t_peak, xy, f_world))
            self._pulse = None
            _send_shots(self.rec, self.variant, self._shots, self._scale, first=len(self._shots) - 1)


# ---------------------------------------------------------------- viewer


def resolve_rrd(path: str | os.PathLike[str]) -> Path:
    """``DIR`` -> ``DIR/run.rrd``; a file is taken as it is. Missing -> :class:`ParameterError`."""
    p = Path(path)
    if p.is_dir():
        p = p / RRD_NAME
    if not p.is_file():
        raise ParameterError(f"{p}: no such recording (run 'foma run' first, or give a .rrd file)")
    return p


def open_viewer(path: str | os.PathLike[str]) -> int:
    """Open an existing recording in the Rerun viewer (user command only; never in tests)."""
    import subprocess

    rrd = resolve_rrd(path)
    exe = Path(sys.executable).with_name("rerun")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "rerun"]
    return subprocess.call([*cmd, str(rrd)])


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
