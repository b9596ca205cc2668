"""The run report's figures (matplotlib's Agg canvas: no display, no pyplot state), by file stem.

Each figure answers one question and stays readable at 800 px: per-variant panels where every
variant carries two signals (yaw rate against its reference, motor voltage as an envelope), one
chosen variant for command against actual road-wheel angle, one line per variant where a figure
compares the variants on one quantity. Angles are drawn in degrees, every axis names its unit, the
shots are in every legend. Long traces are thinned to :data:`MAX_POINTS` per line for drawing
(the figures' job is the shape; the numbers are in the tables).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from scenarios.outputs.runfolder import BASELINE, RunData, Traces, derived_signals, shot_indices, variant_colour_mpl
from scenarios.runtime.metrics import PATH_ERROR_STRIDE

DEG = 180.0 / math.pi
#: points drawn per line (a 10 s run at 1 ms has 10 001 samples; drawing cost is linear in them)
MAX_POINTS = 1500
#: width of a figure [in] at :data:`DPI` (900 px: sharp in an 800 px window, native in a wide one)
WIDTH_IN = 9.0
DPI = 100
#: the zoomed figures start this long before the feedforward's lead [s] and end this long after the last shot [s]
ZOOM_BEFORE_S = 0.25
ZOOM_AFTER_S = 3.0
#: bin of the motor-voltage envelope [s]
ENVELOPE_BIN_S = 0.005
SHOT_STYLE = {"color": "crimson", "lw": 1.0, "ls": ":"}


class Context:
    """What the figures share: the run, its shots, the zoom window, the chosen variant, the road."""

    def __init__(self, run: RunData, chosen: str, lead_s: float, supply_voltage_v: float | None,
                 road_xy_m: tuple[np.ndarray, np.ndarray] | None, road_errors_m: dict[str, np.ndarray] | None):
        self.run = run
        self.chosen = chosen
        first = next(iter(run.traces.values()))
        self.time_s = first["time_s"]
        self.shot_times_s = first["time_s"][shot_indices(first["recoil_force_n"])]
        if self.shot_times_s.size:
            lo = float(self.shot_times_s[0]) - lead_s - ZOOM_BEFORE_S
            hi = float(self.shot_times_s[-1]) + ZOOM_AFTER_S
        else:
            lo, hi = float(self.time_s[0]), float(self.time_s[-1])
        self.zoom_s = (max(lo, float(self.time_s[0])), min(hi, float(self.time_s[-1])))
        self.supply_voltage_v = supply_voltage_v
        self.road_xy_m = road_xy_m
        self.road_errors_m = road_errors_m
        self.derived = {v: derived_signals(c) for v, c in run.traces.items()}

    def colour(self, variant: str) -> tuple[float, float, float]:
        return variant_colour_mpl(variant, self.run.variants)

    def subset(self) -> list[str]:
        """driver_only, the chosen variant and the ideal actuator (those present), else every variant."""
        names = [v for v in (BASELINE, self.chosen, "ideal_actuator") if v in self.run.traces]
        return list(dict.fromkeys(names)) or self.run.variants


def _figure(height_in: float) -> Figure:
    """A figure laid out by :func:`_finish` (fixed margins: a layout engine doubles the drawing time)."""
    fig = Figure(figsize=(WIDTH_IN, height_in), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


#: margins [in]: title and legend above, tick labels and axis label left and below
TOP_IN, BOTTOM_IN, LEFT_IN, RIGHT_IN, PANEL_TITLE_IN = 0.62, 0.5, 0.8, 0.2, 0.25
#: legend entries per row, and the height of each further row [in]
LEGEND_COLUMNS, LEGEND_ROW_IN = 7, 0.2


def _finish(fig: Figure, title: str, legend_ax: Any, panel_titles: bool = False) -> Figure:
    """The title and the legend (of ``legend_ax``) above the panels, fixed margins around them."""
    height = fig.get_figheight()
    fig.suptitle(title, fontsize=10, y=1.0 - 0.06 / height, va="top")
    handles, labels = legend_ax.get_legend_handles_labels()
    ncol = max(1, min(len(labels), LEGEND_COLUMNS))
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 1.0 - 0.26 / height), ncol=ncol,
               fontsize=8, frameon=False, handlelength=2.2, columnspacing=1.2)
    rows = math.ceil(len(labels) / ncol)
    top = TOP_IN + LEGEND_ROW_IN * (rows - 1) + (PANEL_TITLE_IN if panel_titles else 0.0)
    fig.subplots_adjust(left=LEFT_IN / WIDTH_IN, right=1.0 - RIGHT_IN / WIDTH_IN, bottom=BOTTOM_IN / height,
                        top=1.0 - top / height, hspace=0.45 if panel_titles else 0.12, wspace=0.08)
    return fig


def _thin(n: int, lo: int = 0, hi: int | None = None) -> slice:
    hi = n if hi is None else hi
    return slice(lo, hi, max(1, math.ceil((hi - lo) / MAX_POINTS)))


def _zoom_slice(ctx: Context) -> slice:
    lo, hi = np.searchsorted(ctx.time_s, ctx.zoom_s)
    return _thin(ctx.time_s.size, int(lo), int(hi) + 1)


def _shots(ax: Any, ctx: Context, label: bool = True) -> None:
    for i, t in enumerate(ctx.shot_times_s):
        ax.axvline(t, label="shot" if label and i == 0 else None, **SHOT_STYLE)


def _axes_style(ax: Any, xlabel: str | None, ylabel: str) -> None:
    ax.grid(True, alpha=0.3)
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)


def heading_figure(ctx: Context) -> Figure:
    """Absolute heading of driver_only, the chosen variant and the ideal actuator, and the road's heading."""
    fig = _figure(3.4)
    ax = fig.add_subplot()
    for v in ctx.subset():
        cols = ctx.run.traces[v]
        k = _thin(cols["time_s"].size)
        ax.plot(cols["time_s"][k], DEG * cols["heading_rad"][k], color=ctx.colour(v), lw=1.6, label=v)
    first = next(iter(ctx.run.traces.values()))
    k = _thin(first["time_s"].size)
    if ctx.road_xy_m is not None:
        ax.plot(first["time_s"][k], DEG * _road_heading(ctx, first)[k], color="black", lw=0.9, ls="--",
                label="road heading")
    _shots(ax, ctx)
    _axes_style(ax, "time [s]", "heading [deg]")
    return _finish(fig, "Heading (absolute, world frame)", ax)


def _road_heading(ctx: Context, cols: Traces) -> np.ndarray:
    """Heading [rad] of the road at the point nearest the vehicle (the road polyline's tangent)."""
    x, y = ctx.road_xy_m
    seg = np.unwrap(np.arctan2(np.diff(y), np.diff(x)))
    idx = np.clip(np.searchsorted(x, cols["x_m"]) - 1, 0, seg.size - 1) if np.all(np.diff(x) > 0) else None
    if idx is None:  # a path that turns back: nearest vertex
        d2 = (x[None, :] - cols["x_m"][::50, None]) ** 2 + (y[None, :] - cols["y_m"][::50, None]) ** 2
        near = np.clip(np.argmin(d2, axis=1), 0, seg.size - 1)
        return np.interp(cols["time_s"], cols["time_s"][::50], seg[near])
    return seg[idx]


def deviations_figure(ctx: Context) -> Figure:
    """Heading deviation from the driver's intended heading and distance from the road, one line per variant."""
    fig = _figure(5.0)
    top, bottom = fig.subplots(2, 1, sharex=True)
    lateral_label = "distance from the road [m]" if ctx.road_errors_m else "lateral dev. from intended path [m]"
    for v, cols in ctx.run.traces.items():
        k = _thin(cols["time_s"].size)
        t = cols["time_s"][k]
        top.plot(t, DEG * ctx.derived[v]["heading_dev_rad"][k], color=ctx.colour(v), lw=1.4, label=v)
        if ctx.road_errors_m:
            bottom.plot(cols["time_s"][::ROAD_STRIDE], ctx.road_errors_m[v], color=ctx.colour(v), lw=1.4)
        else:
            bottom.plot(t, ctx.derived[v]["lateral_dev_m"][k], color=ctx.colour(v), lw=1.4)
    _shots(top, ctx)
    _shots(bottom, ctx, label=False)
    _axes_style(top, None, "heading dev. [deg]")
    _axes_style(bottom, "time [s]", lateral_label)
    return _finish(fig, "Heading deviation from the driver's intended heading, distance from the road (left +)", top)


def _label_panels(axes: np.ndarray, n_used: int, ncols: int, ylabel: str) -> None:
    """A grid of per-variant panels: the unused ones hidden, ``ylabel`` on the first column, time on the
    bottom panel of each column."""
    for ax in axes[n_used:]:
        ax.set_visible(False)
    for ax in axes[::ncols]:
        ax.set_ylabel(ylabel)
    for ax in axes[max(0, n_used - ncols): n_used]:
        ax.set_xlabel("time [s]")
        ax.xaxis.set_tick_params(labelbottom=True)


def yaw_rate_figure(ctx: Context) -> Figure:
    """One panel per variant: yaw rate against the driver's intended yaw rate."""
    names = ctx.run.variants
    ncols = 3 if len(names) > 4 else min(2, len(names))
    nrows = math.ceil(len(names) / ncols)
    fig = _figure(1.9 * nrows + 1.0)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False)).ravel()
    for ax, v in zip(axes, names, strict=False):
        cols = ctx.run.traces[v]
        k = _thin(cols["time_s"].size)
        ax.plot(cols["time_s"][k], DEG * cols["yaw_rate_rad_s"][k], color=ctx.colour(v), lw=1.5, label="actual")
        ax.plot(cols["time_s"][k], DEG * cols["yaw_rate_ref_rad_s"][k], color="black", lw=0.9, ls="--",
                label="intended")
        _shots(ax, ctx)
        ax.set_title(v, fontsize=9)
        ax.grid(True, alpha=0.3)
    _label_panels(axes, len(names), ncols, "yaw rate [deg/s]")
    return _finish(fig, "Yaw rate per variant (solid: actual, dashed: driver's intended)", axes[0], panel_titles=True)


def wheel_angle_figure(ctx: Context) -> Figure:
    """The chosen variant's road-wheel angle: command (driver + FOMA correction) against actual, around the shots."""
    fig = _figure(3.4)
    ax = fig.add_subplot()
    cols = ctx.run.traces[ctx.chosen]
    k = _zoom_slice(ctx)
    t = cols["time_s"][k]
    ax.plot(t, DEG * cols["driver_wheel_angle_rad"][k], color="0.55", lw=1.0, label="driver's angle")
    ax.plot(t, DEG * cols["wheel_angle_cmd_rad"][k], color="black", lw=1.1, ls="--", label="command")
    ax.plot(t, DEG * cols["wheel_angle_rad"][k], color=ctx.colour(ctx.chosen), lw=1.7, label="actual")
    _shots(ax, ctx)
    _axes_style(ax, "time [s]", "road-wheel angle [deg]")
    return _finish(fig, f"Road-wheel angle of {ctx.chosen}: command against actual (around the shots)", ax)


def _envelope(t: np.ndarray, v: np.ndarray, bin_n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(bin centre times, min, max, mean) over bins of ``bin_n`` samples (the last partial bin dropped)."""
    n = (v.size // bin_n) * bin_n
    if n == 0:
        return t, v, v, v
    b = v[:n].reshape(-1, bin_n)
    return t[:n].reshape(-1, bin_n).mean(axis=1), b.min(axis=1), b.max(axis=1), b.mean(axis=1)


def motor_voltage_figure(ctx: Context) -> Figure | None:
    """Per variant with a motor: the voltage's envelope and mean over short bins around the shots, with the rail."""
    names = [v for v, c in ctx.run.traces.items() if np.any(np.isfinite(c["motor_voltage_v"]))]
    if not names:
        return None
    ncols = min(2, len(names))
    nrows = math.ceil(len(names) / ncols)
    fig = _figure(1.9 * nrows + 1.0)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False)).ravel()
    lo, hi = np.searchsorted(ctx.time_s, ctx.zoom_s)
    step = float(np.median(np.diff(ctx.time_s[: min(ctx.time_s.size, 1000)])))
    bin_n = max(1, int(round(ENVELOPE_BIN_S / step)))
    peak = 0.0
    for ax, v in zip(axes, names, strict=False):
        cols = ctx.run.traces[v]
        t, vmin, vmax, vmean = _envelope(cols["time_s"][lo:hi + 1], cols["motor_voltage_v"][lo:hi + 1], bin_n)
        peak = max(peak, float(np.nanmax(np.abs(np.concatenate((vmin, vmax))))))
        ax.fill_between(t, vmin, vmax, color=ctx.colour(v), alpha=0.3, lw=0,
                        label=f"range per {bin_n * step * 1e3:g} ms")
        ax.plot(t, vmean, color=ctx.colour(v), lw=1.3, label="mean")
        _shots(ax, ctx)
        ax.set_title(v, fontsize=9)
        ax.grid(True, alpha=0.3)
    supply = ctx.supply_voltage_v
    rail_shown = supply is not None and peak > 0.5 * supply
    for ax in axes[: len(names)]:
        if rail_shown:
            for sign in (1, -1):
                ax.axhline(sign * supply, color="black", lw=1.0, ls="--", label="supply rail" if sign > 0 else None)
    _label_panels(axes, len(names), ncols, "motor voltage [V]")
    rail = "" if supply is None else (f", rail ±{supply:g} V" + ("" if rail_shown else " (off the scale)"))
    return _finish(fig, f"Steering motor voltage around the shots (band: range, line: mean{rail})", axes[0],
                   panel_titles=True)


def paths_figure(ctx: Context) -> Figure:
    """Top-down: the road and every variant's path, the shots marked; the axes not to the same scale."""
    fig = _figure(3.8)
    ax = fig.add_subplot()
    xs = np.concatenate([c["x_m"] for c in ctx.run.traces.values()])
    if ctx.road_xy_m is not None:
        rx, ry = ctx.road_xy_m
        on = (rx >= xs.min() - 5.0) & (rx <= xs.max() + 5.0)
        ax.plot(rx[on], ry[on], color="0.75", lw=7, solid_capstyle="butt", label="road (the driver's path)")
        ax.plot(rx[on], ry[on], color="0.35", lw=0.8, ls="--")
    for v, cols in ctx.run.traces.items():
        k = _thin(cols["x_m"].size)
        ax.plot(cols["x_m"][k], cols["y_m"][k], color=ctx.colour(v), lw=1.5, label=v)
    shot_k = shot_indices(next(iter(ctx.run.traces.values()))["recoil_force_n"])
    for i, (_, cols) in enumerate(ctx.run.traces.items()):
        ax.plot(cols["x_m"][shot_k], cols["y_m"][shot_k], "v", color="crimson", ms=6, ls="none",
                label="shot" if i == 0 and shot_k.size else None)
    _axes_style(ax, "x [m]", "y (left +) [m]")
    return _finish(fig, "Top-down paths (the axes are not to the same scale)", ax)


def build_figures(ctx: Context) -> dict[str, Figure]:
    """The report's figures by file stem, in page order (the motor figure only when a variant has a motor)."""
    figs = {
        "deviations": deviations_figure(ctx),
        "heading": heading_figure(ctx),
        "paths": paths_figure(ctx),
        "yaw_rate": yaw_rate_figure(ctx),
        "wheel_angle": wheel_angle_figure(ctx),
        "motor_voltage": motor_voltage_figure(ctx),
    }
    return {name: fig for name, fig in figs.items() if fig is not None}


#: the road's length beyond the farthest point driven [m]
ROAD_MARGIN_M = 20.0
#: the distance from the road is evaluated every this many samples (the metrics' stride)
ROAD_STRIDE = PATH_ERROR_STRIDE


def road_of(summary: dict[str, Any], run: RunData) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray] | None, str]:
    """The manoeuvre's road polyline (X, Y, arclength [m]) from the summary's scenario, and why there is none."""
    scenario = summary.get("scenario")
    written = scenario.get("as_written") if isinstance(scenario, dict) else None
    if not isinstance(written, dict) or not isinstance(written.get("manoeuvre"), dict):
        return None, "the summary records no manoeuvre"
    from pydantic import TypeAdapter, ValidationError

    from scenarios.runtime.manoeuvres import build_path
    from scenarios.runtime.schema import Manoeuvre

    try:
        manoeuvre = TypeAdapter(Manoeuvre).validate_python(written["manoeuvre"])
    except ValidationError:
        return None, "the summary's manoeuvre is not one this version reads"
    reach = max(float(np.hypot(c["x_m"], c["y_m"]).max()) for c in run.traces.values()) + ROAD_MARGIN_M
    path = build_path(manoeuvre, reach)
    return path, "" if path is not None else "an open-loop manoeuvre has no road"


def road_errors(path: tuple[np.ndarray, np.ndarray, np.ndarray], run: RunData) -> dict[str, np.ndarray]:
    """Per variant, the signed distance from the road [m] (left +) every :data:`ROAD_STRIDE` samples."""
    from scenarios.runtime.manoeuvres import path_errors

    return {v: path_errors(path, c["x_m"][::ROAD_STRIDE], c["y_m"][::ROAD_STRIDE]) for v, c in run.traces.items()}


def captions(ctx: Context) -> dict[str, str]:
    """One sentence per figure saying what it shows."""
    zoom = f"{ctx.zoom_s[0]:.2f} s to {ctx.zoom_s[1]:.2f} s"
    return {
        "deviations": "Every variant's heading deviation from the driver's intended heading and its distance from "
                      "the road (the driver's own intended path where the manoeuvre has no road).",
        "heading": f"Absolute heading of {', '.join(ctx.subset())} against the road's heading.",
        "paths": "Top-down paths over the road; triangles mark where each vehicle was at the shot.",
        "yaw_rate": "Yaw rate of each variant against the yaw rate the driver intends (the reference model).",
        "wheel_angle": f"{ctx.chosen}: the road-wheel angle commanded (driver plus FOMA correction) and reached, "
                       f"from {zoom}.",
        "motor_voltage": f"Steering motor voltage per variant with a motor (band: min to max per "
                         f"{ENVELOPE_BIN_S * 1e3:g} ms, line: mean), from {zoom}.",
    }  # fmt: skip
