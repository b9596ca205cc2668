"""Static report of a run folder: ``DIR/report.html`` and ``DIR/figures/*.png``.

The HTML is self-contained (the figures are embedded as base64 PNG, the style is
inline): the metrics table of every variant with the percentage improvement over
``driver_only`` (positive = smaller than driver-only; every metric is "lower is
better"), the main traces and the top-down paths. Figures are drawn with matplotlib's
Agg canvas (no display, no pyplot state). Output is staged in a temporary folder and
moved into place only when complete.
"""

from __future__ import annotations

import base64
import html
import io
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from scenarios.core.parameters import ParameterError
from scenarios.outputs.runfolder import (
    BASELINE,
    OUTPUT_MARKER,
    RunData,
    atomic_output,
    derived_signals,
    is_foma_output,
    load_run,
    shot_indices,
    variant_colour_mpl,
)
from scenarios.runtime.metrics import METRIC_NAMES

REPORT_NAME = "report.html"
FIGURES_DIR = "figures"

#: angles are shown in degrees (the files keep SI with the unit in the name)
DEG = 180.0 / math.pi

_METRIC_LABELS = {
    "peak_path_error_m": "peak road-path error [m]",
    "path_error_at_end_m": "road-path error at end [m]",
    "shot_peak_path_error_m": "shot-induced peak road-path error [m]",
    "shot_path_error_at_end_m": "shot-induced road-path error at end [m]",
    "shot_peak_heading_change_rad": "shot-induced peak heading change [deg]",
    "shot_peak_yaw_rate_change_rad_s": "shot-induced peak yaw-rate change [deg/s]",
    "peak_yaw_rate_dev_rad_s": "peak yaw-rate dev. from intended [deg/s]",
    "peak_heading_dev_rad": "peak heading dev. from intended [deg]",
    "peak_lateral_dev_m": "peak lateral dev. from intended [m]",
    "lateral_dev_at_end_m": "lateral dev. from intended at end [m]",
    "peak_sideslip_rad": "peak sideslip [deg]",
    "peak_lateral_accel_m_s2": "peak lateral accel. [m/s²]",
    "peak_correction_rad": "peak correction [deg]",
    "peak_correction_rate_rad_s": "peak correction rate [deg/s]",
    "yaw_rate_settling_time_s": "yaw-rate settling time [s]",
}


# ---------------------------------------------------------------- metrics


def metrics_from_traces(run: RunData) -> dict[str, dict[str, float]]:
    """Fallback metrics (deviations from the first shot on) for variants the summary has none for."""
    out: dict[str, dict[str, float]] = {}
    for v, cols in run.traces.items():
        d = derived_signals(cols)
        shots = shot_indices(cols["recoil_force_n"])
        k0 = int(shots[0]) if shots.size else 0
        t = cols["time_s"]
        corr = cols["foma_correction_rad"]
        out[v] = {
            "peak_yaw_rate_dev_rad_s": float(np.abs(cols["yaw_rate_rad_s"] - cols["yaw_rate_ref_rad_s"])[k0:].max()),
            "peak_heading_dev_rad": float(np.abs(d["heading_dev_rad"][k0:]).max()),
            "peak_lateral_dev_m": float(np.abs(d["lateral_dev_m"][k0:]).max()),
            "lateral_dev_at_end_m": float(abs(d["lateral_dev_m"][-1])),
            "peak_sideslip_rad": float(np.abs(cols["sideslip_rad"][k0:]).max()),
            "peak_lateral_accel_m_s2": float(np.abs(cols["lateral_accel_m_s2"][k0:]).max()),
            "peak_correction_rad": float(np.abs(corr).max()),
            "peak_correction_rate_rad_s": float(np.abs(np.diff(corr) / np.diff(t)).max()),
        }
    return out


def metrics_table(run: RunData) -> tuple[list[str], dict[str, dict[str, float]], set[str]]:
    """Metric names (table order first), per-variant values, and the variants computed from traces."""
    metrics = {v: dict(m) for v, m in run.metrics.items()}
    computed = {v for v in run.variants if v not in metrics}
    if computed:
        fallback = metrics_from_traces(run)
        for v in computed:
            metrics[v] = fallback[v]
    names = [m for m in METRIC_NAMES if any(m in metrics[v] for v in run.variants)]
    names += sorted({k for v in run.variants for k in metrics[v]} - set(names))
    return names, {v: metrics[v] for v in run.variants}, computed


def improvement_pct(value: float, baseline: float) -> float | None:
    """Percentage by which ``value`` is smaller than ``baseline`` (None when undefined)."""
    if not (math.isfinite(value) and math.isfinite(baseline)) or baseline == 0:
        return None
    return 100.0 * (abs(baseline) - abs(value)) / abs(baseline)


# ---------------------------------------------------------------- figures


def _new_figure(title: str, height: float = 3.6) -> tuple[Figure, Any]:
    fig = Figure(figsize=(9.0, height), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    return fig, ax


def _shots(ax: Any, run: RunData) -> None:
    first = next(iter(run.traces.values()))
    for k in shot_indices(first["recoil_force_n"]):
        ax.axvline(first["time_s"][k], color="crimson", lw=0.8, ls=":", alpha=0.7)


#: one line per variant: (values from a variant's columns, label suffix, line style, width)
Series = list[tuple[Callable[[dict[str, np.ndarray]], np.ndarray], str, str, float]]


def _trace_figure(run: RunData, title: str, ylabel: str, series: Series) -> Figure:
    """One panel; ``series`` = (values of a variant's columns, label suffix, line style, width)."""
    fig, ax = _new_figure(title)
    order = run.variants
    for v, cols in run.traces.items():
        full = {**cols, **derived_signals(cols)}
        colour = variant_colour_mpl(v, order)
        for get, suffix, style, width in series:
            ax.plot(full["time_s"], get(full), ls=style, lw=width, color=colour, label=f"{v} {suffix}".strip())
    _shots(ax, run)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, ncol=2 if len(ax.lines) > 5 else 1, loc="best")
    return fig


def build_figures(run: RunData) -> dict[str, Figure]:
    """The report's figures by file stem, every axis labelled with its unit."""
    figs = {
        "yaw_rate": _trace_figure(run, "Yaw rate (solid: actual, dashed: reference)", "yaw rate [deg/s]", [
            (lambda c: DEG * c["yaw_rate_rad_s"], "", "-", 1.6),
            (lambda c: DEG * c["yaw_rate_ref_rad_s"], "ref.", "--", 0.9)]),
        "heading_deviation": _trace_figure(run, "Heading deviation from the intended heading",
                                           "heading deviation [deg]",
                                           [(lambda c: DEG * c["heading_dev_rad"], "", "-", 1.6)]),
        "lateral_deviation": _trace_figure(run, "Lateral deviation from the intended path (left positive)",
                                           "lateral deviation [m]", [(lambda c: c["lateral_dev_m"], "", "-", 1.6)]),
        "wheel_angle": _trace_figure(run, "Road-wheel angle (dashed: command, solid: actual)",
                                     "road-wheel angle [deg]", [
            (lambda c: DEG * c["wheel_angle_cmd_rad"], "cmd.", "--", 0.9),
            (lambda c: DEG * c["wheel_angle_rad"], "", "-", 1.6)]),
        "motor_voltage": _trace_figure(run, "Steering motor voltage", "motor voltage [V]",
                                       [(lambda c: c["motor_voltage_v"], "", "-", 1.2)]),
    }  # fmt: skip
    fig, ax = _new_figure("Top-down paths (lateral axis exaggerated; markers: shots)", height=4.2)
    order = run.variants
    road = run.summary.get("road_path")
    if road:
        xs = [cols["x_m"] for cols in run.traces.values()]
        lo, hi = min(float(x.min()) for x in xs), max(float(x.max()) for x in xs)
        rx, ry = np.asarray(road["x_m"]), np.asarray(road["y_m"])
        keep = (rx >= lo - 1.0) & (rx <= hi + 1.0)
        ax.plot(rx[keep], ry[keep], color="grey", lw=3.0, alpha=0.5, label="road")
    for v, cols in run.traces.items():
        colour = variant_colour_mpl(v, order)
        ax.plot(cols["x_m"], cols["y_m"], color=colour, lw=1.6, label=v)
        k = shot_indices(cols["recoil_force_n"])
        ax.plot(cols["x_m"][k], cols["y_m"][k], "v", color=colour, ms=6)
    ref = derived_signals(next(iter(run.traces.values())))
    ax.plot(ref["x_ref_m"], ref["y_ref_m"], color="black", lw=0.8, ls="--", label="intended path")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y (left) [m]")
    ax.legend(fontsize=7, loc="best")
    figs["paths"] = fig
    return figs


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


# ---------------------------------------------------------------- HTML


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "–"
    if x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
        return f"{x:.3e}"
    return f"{x:.4g}"


def _display_scale(metric: str) -> float:
    """Factor from the metric's SI value to its displayed unit: degrees for angles (``_rad``, ``_rad_s``)."""
    return DEG if metric.endswith(("_rad", "_rad_s")) else 1.0


def _number(value: float | None) -> float:
    """A metric for display: None (not defined for this run, e.g. no road) as NaN."""
    return float("nan") if value is None else float(value)


def _table_html(run: RunData) -> str:
    names, metrics, computed = metrics_table(run)
    base = metrics.get(BASELINE)
    head = "".join(f"<th>{html.escape(_METRIC_LABELS.get(m, m))}</th>" for m in names)
    rows = []
    for v in run.variants:
        cells = []
        for m in names:
            value = _number(metrics[v].get(m))
            text = _fmt(value * _display_scale(m))
            if base is not None and v != BASELINE and m in base:
                pct = improvement_pct(value, _number(base[m]))
                if pct is not None:
                    cls = "better" if pct > 0 else "worse"
                    text += f' <span class="{cls}">({pct:+.0f} %)</span>'
            cells.append(f"<td>{text}</td>")
        mark = " *" if v in computed else ""
        rows.append(f'<tr><th scope="row">{html.escape(v)}{mark}</th>{"".join(cells)}</tr>')
    note = ("Percentages: reduction relative to <code>driver_only</code> (positive = better)."
            if base is not None else "No <code>driver_only</code> variant in this run: no percentages.")  # fmt: skip
    if computed:
        note += " * metrics computed from the traces (the summary has none for this variant)."
    return (f'<table id="metrics"><thead><tr><th>variant</th>{head}</tr></thead>'
            f'<tbody>{"".join(rows)}</tbody></table><p class="note">{note}</p>')  # fmt: skip


def _scenario_html(run: RunData) -> str:
    s = run.summary
    scen = s.get("scenario", s) if isinstance(s.get("scenario"), dict) else s
    items = []
    for key, label in (("source_file", "scenario file"), ("seed", "seed")):
        if key in scen:
            items.append(f"<li>{label}: <code>{html.escape(str(scen[key]))}</code></li>")
    tm = scen.get("time")
    if isinstance(tm, dict):
        for key in ("duration_s", "base_step_s"):
            if key in tm:
                items.append(f"<li>{key}: {html.escape(str(tm[key]))}</li>")
    if "shot_times_s" in scen:
        items.append(f"<li>shot times [s]: {html.escape(str(scen['shot_times_s']))}</li>")
    first = next(iter(run.traces.values()))
    items.append(f"<li>variants: {html.escape(', '.join(run.variants))}; {first['time_s'].size} samples each</li>")
    return "<ul>" + "".join(items) + "</ul>"


_CSS = """
body{font-family:sans-serif;margin:2em;max-width:1100px;color:#222}
table{border-collapse:collapse;font-size:0.85em}th,td{border:1px solid #ccc;padding:0.3em 0.5em;text-align:right}
thead th{background:#eee}tbody th{text-align:left}.better{color:#1a7f37}.worse{color:#b42318}
figure{margin:1.5em 0}img{max-width:100%}.note{font-size:0.85em;color:#555}
"""


def render_html(run: RunData, pngs: dict[str, bytes], title: str) -> str:
    figures = "".join(
        f'<figure id="fig-{name}"><img alt="{name}" src="data:image/png;base64,{base64.b64encode(data).decode()}">'
        f"<figcaption>{name}.png</figcaption></figure>"
        for name, data in pngs.items()
    )
    return (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>{_scenario_html(run)}"
            f"<h2>Metrics</h2>{_table_html(run)}<h2>Traces and paths</h2>{figures}</body></html>")  # fmt: skip


#: what ``foma report`` reads, said in one line when a folder is neither
ACCEPTS = ("a run folder (summary.json and traces/, from foma run or foma hil) or a sweep folder "
           "(results.parquet, from foma sweep)")
SWEEP_RESULTS = "results.parquet"
#: per-variant columns of the sweep report's table: (metric, header, scale, digits)
_SWEEP_COLUMNS = (("peak_path_error_m", "path m", 1.0, 3),
                  ("shot_peak_path_error_m", "shot path m", 1.0, 3),
                  ("peak_heading_dev_rad", "psi dev deg", 180 / math.pi, 3),
                  ("peak_yaw_rate_dev_rad_s", "r dev deg/s", 180 / math.pi, 3))
_SWEEP_META = ("run_id", "run_index", "error", "wall_time_s", "source_digest")


def _sweep_html(folder: Path) -> str:
    """The sweep report: one row per run (its inputs, the headline metrics of every variant) and the
    sweep's figures (``figures/*.png``, written by ``foma sweep``)."""
    import pyarrow.parquet as pq

    try:
        rows = pq.read_table(folder / SWEEP_RESULTS).to_pylist()
    except Exception as exc:  # noqa: BLE001 - a damaged or foreign table: one line
        raise ParameterError(f"{folder / SWEEP_RESULTS}: cannot read the sweep's results ({type(exc).__name__})") \
            from None
    columns = list(rows[0]) if rows else []
    metric_cols = {c for c in columns if "." in c and c.rsplit(".", 1)[1] in METRIC_NAMES}
    inputs = [c for c in columns if c not in _SWEEP_META and c not in metric_cols]
    variants = list(dict.fromkeys(c.rsplit(".", 1)[0] for c in columns if c in metric_cols))
    head = "".join(f"<th>{html.escape(c)}</th>" for c in ["run", *inputs])
    head += "".join(f"<th>{html.escape(v)}<br>{h}</th>" for v in variants for _, h, _, _ in _SWEEP_COLUMNS)
    body = []
    for r in sorted(rows, key=lambda r: r.get("run_index", 0)):
        cells = [f"<td>{r.get('run_index')}</td>", *(f"<td>{html.escape(str(r.get(c)))}</td>" for c in inputs)]
        for v in variants:
            for m, _, scale, digits in _SWEEP_COLUMNS:
                value = r.get(f"{v}.{m}")
                cells.append(f"<td>{'n/a' if value is None else f'{value * scale:.{digits}f}'}</td>")
        if r.get("error"):
            cells.append(f'<td class="worse">{html.escape(str(r["error"]))}</td>')
        body.append(f"<tr>{''.join(cells)}</tr>")
    failed = sum(1 for r in rows if r.get("error"))
    figures = "".join(
        f'<figure id="fig-{p.stem}"><img alt="{p.stem}" src="data:image/png;base64,'
        f'{base64.b64encode(p.read_bytes()).decode()}"><figcaption>{p.name}</figcaption></figure>'
        for p in sorted((folder / FIGURES_DIR).glob("*.png")))
    title = f"FOMA sweep report: {folder.resolve().name}"
    note = f"{len(rows)} run(s), {failed} failed. Metrics: peaks over the run, SI converted to degrees."
    return (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1><p class=\"note\">{note}</p>"
            f'<h2>Runs</h2><table id="runs"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>'
            f"<h2>Figures</h2>{figures or '<p>No figures (foma sweep draws them over numeric parameters).</p>'}"
            "</body></html>")  # fmt: skip


def write_sweep_report(folder: str | os.PathLike[str]) -> Path:
    """Write ``DIR/report.html`` of a sweep folder (its ``results.parquet`` and ``figures``); returns the path."""
    folder = Path(folder)
    if not is_foma_output(folder):  # a results.parquet of one's own: its folder is not foma's to write into
        raise ParameterError(f"{folder}: not a folder foma sweep wrote (no {OUTPUT_MARKER}); foma report reads "
                             f"{ACCEPTS}")
    text = _sweep_html(folder)
    with atomic_output(folder / REPORT_NAME) as tmp_html:
        tmp_html.write_text(text, encoding="utf-8")
    return folder / REPORT_NAME


def write_report(folder: str | os.PathLike[str] | RunData) -> Path:
    """Write ``DIR/report.html`` and ``DIR/figures/*.png`` of a run folder, or ``DIR/report.html`` of a sweep
    folder (:func:`write_sweep_report`); returns the HTML path."""
    if isinstance(folder, RunData):
        run = folder
    else:
        path = Path(folder)
        if (path / SWEEP_RESULTS).is_file() and not (path / "summary.json").exists():
            return write_sweep_report(path)
        try:
            run = load_run(path)
        except ParameterError as exc:
            if (path / "summary.json").is_file():
                raise  # a run folder with a problem: the problem alone
            raise ParameterError(f"{exc}; foma report reads {ACCEPTS}") from None
    if run.folder is None:
        raise ParameterError("write_report: the run has no folder to write into")
    pngs = {name: _png(fig) for name, fig in build_figures(run).items()}
    title = f"FOMA run report: {run.folder.resolve().name}"
    text = render_html(run, pngs, title)
    fig_dir = run.folder / FIGURES_DIR
    with atomic_output(fig_dir, directory=True) as tmp_dir, atomic_output(run.folder / REPORT_NAME) as tmp_html:
        for name, data in pngs.items():
            (tmp_dir / f"{name}.png").write_bytes(data)
        tmp_html.write_text(text, encoding="utf-8")
    return run.folder / REPORT_NAME
