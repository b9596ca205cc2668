"""Static report of a run folder: ``DIR/report.html`` and ``DIR/figures/*.png``, a one-page verdict.

The HTML is self-contained (figures embedded as base64 PNG, the style inline, no script) and
responsive (one column; wide tables scroll inside their own box). In page order: the scenario (its
description and facts), the verdict (the acceptance lines ``foma run`` prints, each passed or
failed, and the actuator's capability line), the checks (correction limits and saturation, the
motor's supply rail, shimmy), the metrics of every variant against ``driver_only`` with a legend
line per metric, the figures (:mod:`scenarios.outputs.report_figures`) and the run's files with
the commands that open them. The verdict and the checks come from the summary where it holds them
and are otherwise computed by the same functions (:mod:`scenarios.runtime.verdict`); the report
computes no metric. Output is staged in a temporary folder and moved into place only when complete.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import math
import os
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from scenarios.core.parameters import ParameterError
from scenarios.outputs import report_figures as RF
from scenarios.outputs.metric_legend import BASELINE_FLOOR, NONE_TEXT, change_vs_baseline, legend
from scenarios.outputs.runfolder import (
    BASELINE,
    OUTPUT_MARKER,
    RunData,
    atomic_output,
    is_foma_output,
    load_run,
    trace_metrics,
)
from scenarios.outputs.viewer import RRD_NAME
from scenarios.runtime import verdict
from scenarios.runtime.metrics import METRIC_NAMES

REPORT_NAME = "report.html"
FIGURES_DIR = "figures"
DEG = 180.0 / math.pi


# ---------------------------------------------------------------- what the summary holds


def _scenario(run: RunData) -> dict[str, Any]:
    s = run.summary.get("scenario")
    return s if isinstance(s, dict) else {}


def _written(run: RunData) -> dict[str, Any]:
    w = _scenario(run).get("as_written")
    return w if isinstance(w, dict) else {}


def _dig(value: Any, *keys: str) -> Any:
    for key in keys:
        if not isinstance(value, dict):
            return None
        value = value.get(key)
    return value


def _number(value: Any) -> float | None:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def metrics_table(run: RunData) -> tuple[list[str], dict[str, dict[str, float]], set[str]]:
    """Metric names (:data:`METRIC_NAMES` order, then any others), per-variant values, and the variants whose
    metrics were read off the traces (:func:`scenarios.outputs.runfolder.trace_metrics`: the summary has none)."""
    metrics = {v: dict(m) for v, m in run.metrics.items()}
    computed = {v for v in run.variants if v not in metrics}
    if computed:
        fallback = trace_metrics(run)
        for v in computed:
            metrics[v] = fallback[v]
    names = [m for m in METRIC_NAMES if any(m in metrics[v] for v in run.variants)]
    names += sorted({k for v in run.variants for k in metrics[v]} - set(names))
    return names, {v: metrics[v] for v in run.variants}, computed


def _checks(run: RunData, metrics: dict[str, dict[str, float]]) -> dict[str, Any]:
    """The summary's checks, with the correction and rail checks computed (same functions) where it lacks them."""
    checks = dict(run.summary.get("checks") or {})
    limits = _dig(_scenario(run), "foma", "limits") or {}
    angle, rate = _number(limits.get("angle_rad")), _number(limits.get("rate_rad_s"))
    have = {v: m for v, m in metrics.items() if "peak_correction_rad" in m and "peak_correction_rate_rad_s" in m}
    if "corrections_at_limit" not in checks and angle is not None and rate is not None:
        found = verdict.correction_checks(have, angle, rate)
        checks.setdefault("corrections_within_limits", found["corrections_within_limits"])
        checks["corrections_at_limit"] = found["corrections_at_limit"]
    supply = _number(_dig(_scenario(run), "actuator", "plant", "supply_voltage_v"))
    if "motor_rail" not in checks and supply is not None:
        rail = {v: verdict.rail_check(c["motor_voltage_v"], supply) for v, c in run.traces.items()}
        checks["motor_rail"] = {v: r for v, r in rail.items() if r is not None}
    return checks


def _acceptance(run: RunData, metrics: dict[str, dict[str, float]], computed: set[str], checks: dict[str, Any]
                ) -> dict[str, Any]:
    """The summary's acceptance figures, else :func:`scenarios.runtime.verdict.acceptance` of its metrics."""
    acc = run.summary.get("acceptance")
    if isinstance(acc, dict):
        return acc
    within = checks.get("corrections_within_limits")
    if not isinstance(within, dict) or computed:
        return {}
    try:
        return verdict.acceptance(metrics, within)
    except KeyError:
        return {}


@dataclass(frozen=True)
class ReportFacts:
    """What the report derives from a run, once (:func:`report_facts`): the metric table
    (:func:`metrics_table`), the checks and the acceptance figures."""

    names: list[str]
    metrics: dict[str, dict[str, float]]
    computed: set[str]
    checks: dict[str, Any]
    acceptance: dict[str, Any]


def report_facts(run: RunData) -> ReportFacts:
    names, metrics, computed = metrics_table(run)
    checks = _checks(run, metrics)
    return ReportFacts(names, metrics, computed, checks, _acceptance(run, metrics, computed, checks))


def run_acceptance(run: RunData) -> dict[str, Any]:
    """The summary's acceptance figures, else :func:`scenarios.runtime.verdict.acceptance` of its metrics."""
    return report_facts(run).acceptance


def chosen_variant(run: RunData, acceptance: dict[str, Any]) -> str:
    """The variant the single-variant figures show: the best real actuator, else the first FOMA variant."""
    best = acceptance.get("best_real_variant")
    if best in run.traces:
        return best
    others = [v for v in run.variants if v not in (BASELINE, "ideal_actuator")]
    return (others or run.variants)[0]


def figure_context(run: RunData, facts: ReportFacts | None = None) -> RF.Context:
    """The figures' context of ``run`` (``facts``: its :func:`report_facts`, derived when not given)."""
    facts = report_facts(run) if facts is None else facts
    lead = _number(_dig(_scenario(run), "foma", "feedforward", "lead_s")) or 0.0
    supply = _number(_dig(_scenario(run), "actuator", "plant", "supply_voltage_v"))
    path, _ = RF.road_of(run.summary, run)
    road_xy = None if path is None else (path[0], path[1])
    errors = None if path is None else RF.road_errors(path, run)
    return RF.Context(run, chosen_variant(run, facts.acceptance), lead, supply, road_xy, errors)


def build_figures(run: RunData) -> dict[str, Figure]:
    """The report's figures by file stem (:func:`scenarios.outputs.report_figures.build_figures`)."""
    return RF.build_figures(figure_context(run))


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


# ---------------------------------------------------------------- HTML


def _e(text: Any) -> str:
    return html.escape(str(text))


def _fmt(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "–"
    if x != 0 and (abs(x) < 1e-4 or abs(x) >= 1e5):
        return f"{x:.3e}"
    return f"{x:.4g}"


def _breakable(name: str) -> str:
    """A variant or metric name that may wrap after its underscores."""
    return _e(name).replace("_", "_<wbr>")


def _badge(state: str, text: str | None = None) -> str:
    return f'<span class="badge {state}">{_e(text or state.upper())}</span>'


def _scenario_html(run: RunData) -> str:
    w, s = _written(run), _scenario(run)
    parts = []
    if w.get("description"):
        parts.append(f'<p class="description">{_e(str(w["description"]).strip())}</p>')
    facts = []
    vehicle = _dig(w, "vehicle", "preset")
    if vehicle:
        facts.append(f"vehicle {_e(vehicle)}")
    if _number(w.get("speed_km_h")) is not None:
        facts.append(f"{w['speed_km_h']:g} km/h")
    if _dig(w, "manoeuvre", "kind"):
        facts.append(f"manoeuvre {_e(w['manoeuvre']['kind'])}")
    shots = s.get("shot_times_s")
    if isinstance(shots, list) and shots:
        gun = _dig(s, "gun", "name")
        facts.append(f"{len(shots)} round(s){f' of {_e(gun)}' if gun else ''} at "
                     f"{', '.join(f'{t:g}' for t in shots[:6])}{' …' if len(shots) > 6 else ''} s")
    duration, step = _number(_dig(s, "time", "duration_s")), _number(_dig(s, "time", "base_step_s"))
    if duration is not None and step is not None:
        facts.append(f"{duration:g} s at {step * 1e3:g} ms")
    if "seed" in s:
        facts.append(f"seed {_e(s['seed'])}")
    facts.append(f"variants {', '.join(_e(v) for v in run.variants)}")
    parts.append(f'<p class="facts">{" · ".join(facts)}</p>')
    if s.get("source_file"):
        parts.append(f'<p class="note">scenario file <code>{_e(s["source_file"])}</code></p>')
    return "".join(parts)


def _verdict_html(facts: ReportFacts) -> str:
    lines = verdict.acceptance_lines(facts.acceptance)
    out = []
    if lines:
        failed = sum(1 for _, ok in lines if not ok)
        state = "pass" if failed == 0 else "fail"
        summary = (f"all {len(lines)} acceptance criteria met" if failed == 0
                   else f"{failed} of {len(lines)} acceptance criteria not met")
        out.append(f'<p class="overall {state}">{_badge(state)} {_e(summary)}</p>')
        items = "".join(f"<li>{_badge('pass' if ok else 'fail')} {_e(text)}</li>" for text, ok in lines)
        out.append(f'<ul class="verdicts">{items}</ul>')
    else:
        out.append(f'<p class="overall none">No acceptance criteria: the run does not have every one of the variants '
                   f'{", ".join(verdict.ACCEPTANCE_VARIANTS)}.</p>')
    cap = facts.checks.get("actuator_capability")
    if isinstance(cap, dict):
        with contextlib.suppress(KeyError, TypeError):  # a capability block of another version: no line
            out.append(f'<p class="capability">{_e(verdict.capability_line(cap))}</p>')
    return "".join(out)


def _checks_html(run: RunData, facts: ReportFacts) -> str:
    checks, metrics = facts.checks, facts.metrics
    limits = _dig(_scenario(run), "foma", "limits") or {}
    angle, rate = _number(limits.get("angle_rad")), _number(limits.get("rate_rad_s"))
    within = checks.get("corrections_within_limits") or {}
    at = checks.get("corrections_at_limit") or {}
    rail = checks.get("motor_rail") or {}
    supply = next((r["supply_voltage_v"] for r in rail.values()), None)
    rows = []
    for v in run.variants:
        m = metrics.get(v, {})
        flags = []
        if v in within and not within[v]:
            flags.append(_badge("fail", "beyond a limit"))
        if at.get(v, {}).get("rate"):
            flags.append(_badge("warn", "at the rate limit"))
        if at.get(v, {}).get("angle"):
            flags.append(_badge("warn", "at the angle limit"))
        r = rail.get(v)
        if r is not None and r["rail_share"] > 0:
            flags.append(_badge("warn", "at the supply rail"))
        if not flags:
            flags.append(_badge("pass", "ok"))
        corr = m.get("peak_correction_rad")
        corr_rate = m.get("peak_correction_rate_rad_s")
        rows.append(
            f'<tr><th scope="row">{_breakable(v)}</th>'
            f"<td>{_fmt(None if corr is None else DEG * corr)}</td>"
            f"<td>{_fmt(None if corr_rate is None else DEG * corr_rate)}</td>"
            f"<td>{'no motor' if r is None else _fmt(r['peak_voltage_v'])}</td>"
            f"<td>{'–' if r is None else format(100 * r['rail_share'], '.1f')}</td>"
            f'<td class="flags">{" ".join(flags)}</td></tr>')
    lim = (f"limits: correction {_fmt(None if angle is None else DEG * angle)} deg, rate "
           f"{_fmt(None if rate is None else DEG * rate)} deg/s")
    head = ("<tr><th>variant</th><th>peak correction [deg]</th><th>peak correction rate [deg/s]</th>"
            f"<th>peak motor |V| [V]{'' if supply is None else f' (supply {supply:g} V)'}</th>"
            "<th>at the rail [% of samples]</th><th>flags</th></tr>")
    out = [f'<p class="note">{_e(lim)}; a peak within {verdict.AT_LIMIT_RTOL:g} (relative) of a limit is at it '
           f"(the correction saturates there); the rail is the motor's supply voltage.</p>",
           f'<div class="scroll"><table id="checks-table"><thead>{head}</thead><tbody>{"".join(rows)}</tbody>'
           f"</table></div>"]
    shim = checks.get("shimmy")
    if isinstance(shim, dict) and "stable" in shim:
        freq, growth = _number(shim.get("frequency_hz")), _number(shim.get("growth_rate_per_s"))
        detail = (f"road-wheel mode {_fmt(freq)} Hz, growth rate {_fmt(growth)} 1/s"
                  if freq is not None and growth is not None else "")
        if shim["stable"]:
            out.append(f'<p class="shimmy">{_badge("pass", "no shimmy")} {_e(detail)}: the linear road-wheel mode '
                       f"decays.</p>")
        else:
            out.append(f'<p class="shimmy">{_badge("fail", "shimmy")} {_e(shim.get("message", detail))}</p>')
    else:
        out.append('<p class="shimmy note">No shimmy check in the summary.</p>')
    return "".join(out)


def _change_html(change: float | str | None) -> str:
    if change is None:
        return ""
    if isinstance(change, str):
        return f'<span class="pct na">n/a ({_e(change).replace(" ", "&nbsp;")})</span>'  # breaks after n/a only
    if round(100 * change) == 0:
        return '<span class="pct same">±0 %</span>'
    cls = "better" if change < 0 else "worse"
    text = f"×{change + 1:.1f}" if change > 9.99 else f"{100 * change:+.0f} %".replace("-", "−")
    return f'<span class="pct {cls}">{text}</span>'


def _table_html(run: RunData, facts: ReportFacts) -> str:
    names, metrics, computed = facts.names, facts.metrics, facts.computed
    base = metrics.get(BASELINE)
    head = "".join(f'<th scope="col">{_breakable(v)}{" *" if v in computed else ""}</th>' for v in run.variants)
    rows = []
    for m in names:
        lg = legend(m)
        cells = []
        for v in run.variants:
            value = metrics[v].get(m)
            shown = NONE_TEXT.get(m) if value is None else None
            value = float("nan") if value is None else float(value)
            text = f'<span class="val">{_e(shown) if shown else _fmt(value * lg.scale)}</span>'
            if base is not None and v != BASELINE and base.get(m) is not None:
                text += _change_html(change_vs_baseline(lg, value, float(base[m])))
            cells.append(f"<td>{text}</td>")
        rows.append(f'<tr><th scope="row">{_e(lg.header)}</th>{"".join(cells)}</tr>')
    floors = ", ".join(f"{v:g} {u}" for u, v in BASELINE_FLOOR.items() if any(legend(m).unit == u for m in names))
    if base is not None:
        note = (f"Percentages: change against <code>{BASELINE}</code> (−: smaller, green, better; every compared "
                f"metric is lower-is-better). <i>n/a (baseline ≈ 0)</i>: the {BASELINE} value is below the floor "
                f"({_e(floors)}). Efforts (the corrections) are not compared.")
    else:
        note = f"No <code>{BASELINE}</code> variant in this run: no percentages."
    if computed:
        note += " * metrics computed from the traces (the summary has none for this variant)."
    legend_items = "".join(f"<li><b>{_e(legend(m).header)}</b>: {_e(legend(m).description)}</li>" for m in names)
    return (f'<div class="scroll"><table id="metrics"><thead><tr><th scope="col">metric</th>{head}</tr></thead>'
            f'<tbody>{"".join(rows)}</tbody></table></div><p class="note">{note}</p>'
            f'<ul class="legend" id="metric-legend">{legend_items}</ul>')


def _figures_html(pngs: dict[str, bytes], texts: dict[str, str]) -> str:
    return "".join(
        f'<figure id="fig-{name}"><img alt="{_e(texts.get(name, name))}" data-name="{name}" '
        f'src="data:image/png;base64,{base64.b64encode(data).decode()}">'
        f'<figcaption>{_e(texts.get(name, ""))} <a href="{FIGURES_DIR}/{name}.png">{FIGURES_DIR}/{name}.png</a>'
        f"</figcaption></figure>"
        for name, data in pngs.items())  # fmt: skip


def _files_html(run: RunData) -> str:
    folder = run.folder.resolve() if run.folder is not None else Path(".")
    quoted = shlex.quote(str(folder))
    items = ['<li><a href="summary.json">summary.json</a>: the resolved scenario, every metric, the checks and '
             "the acceptance figures</li>"]
    if (folder / RRD_NAME).is_file():
        items.append(f'<li><a href="{RRD_NAME}">{RRD_NAME}</a>: every variant\'s traces, the paths and the hull in '
                     f"the Rerun viewer: <code>foma view {_e(quoted)}</code></li>")
    else:
        items.append(f"<li>no {RRD_NAME} in this folder (<code>foma run</code> writes it unless given "
                     "<code>--no-rrd</code>)</li>")
    traces = " ".join(f'<a href="traces/{_e(v)}.csv">{_e(v)}.csv</a>' for v in run.variants)
    items.append(f"<li>traces (CSV, SI units in the column names): {traces}; the same traces open in the viewer "
                 f"with <code>foma view {_e(quoted)}</code></li>")
    items.append(f"<li>this page again from the files: <code>foma report {_e(quoted)}</code></li>")
    return f'<ul class="files">{"".join(items)}</ul>'


_CSS = """
*{box-sizing:border-box}
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0 auto;padding:1rem 1.25rem 3rem;
max-width:1100px;color:#222;line-height:1.45}
h1{font-size:1.5rem;margin:0.4rem 0}h2{font-size:1.2rem;margin:1.6rem 0 0.5rem;border-bottom:1px solid #ddd}
code{font-size:0.9em;background:#f4f4f4;padding:0 0.2em;overflow-wrap:anywhere}
p,li{overflow-wrap:anywhere}
.description{font-size:1.05rem}.facts{color:#444}
.scroll{overflow-x:auto;max-width:100%;margin:0.3rem 0}
table{border-collapse:collapse;font-size:0.85rem}
th,td{border:1px solid #d0d0d0;padding:0.25rem 0.45rem;text-align:right;vertical-align:top}
thead th{background:#eee;text-align:center}tbody th{text-align:left;font-weight:600;background:#fafafa}
#metrics tbody th{min-width:9rem}#checks-table tbody th{min-width:8rem}
.val{display:block}.pct{display:block;font-size:0.8rem}
.better{color:#1a7f37}.worse{color:#b42318}.same,.na{color:#666}
.flags{text-align:left}
.badge{display:inline-block;border-radius:0.25rem;padding:0 0.4em;font-size:0.78rem;font-weight:700;color:#fff;
white-space:nowrap}
.badge.pass{background:#1a7f37}.badge.fail{background:#b42318}.badge.warn{background:#b54708}
.overall{font-size:1.1rem;font-weight:600}.overall.none{font-size:1rem;font-weight:400}
ul.verdicts{list-style:none;padding-left:0}ul.verdicts li{margin:0.25rem 0}
.capability{background:#f6f8fa;border-left:3px solid #888;padding:0.3rem 0.6rem}
figure{margin:1.2rem 0}img{max-width:100%;height:auto;display:block;margin:0 auto}
figcaption{font-size:0.85rem;color:#444}
.note{font-size:0.85rem;color:#555}
ul.legend{font-size:0.85rem;color:#333;padding-left:1.2rem}ul.legend li{margin:0.1rem 0}
@media (max-width:640px){body{padding:0.6rem}table{font-size:0.78rem}}
"""


def render_html(run: RunData, facts: ReportFacts, pngs: dict[str, bytes], captions: dict[str, str], title: str
                ) -> str:
    """The page (sections ``scenario``, ``verdict``, ``checks``, ``metrics-section``, ``figures``, ``files``)."""
    sections = (("scenario", "Scenario", _scenario_html(run)), ("verdict", "Verdict", _verdict_html(facts)),
                ("checks", "Checks", _checks_html(run, facts)), ("metrics-section", "Metrics", _table_html(run, facts)),
                ("figures", "Figures", _figures_html(pngs, captions)), ("files", "Files", _files_html(run)))
    body = "".join(f'<section id="{sid}"><h2>{name}</h2>{content}</section>' for sid, name, content in sections)
    return (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1"><title>{_e(title)}</title>'
            f"<style>{_CSS}</style></head><body><h1>{_e(title)}</h1>{body}</body></html>")  # fmt: skip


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
    facts = report_facts(run)
    ctx = figure_context(run, facts)
    pngs = {name: _png(fig) for name, fig in RF.build_figures(ctx).items()}
    title = f"FOMA run report: {run.folder.resolve().name}"
    text = render_html(run, facts, pngs, RF.captions(ctx), title)
    fig_dir = run.folder / FIGURES_DIR
    with atomic_output(fig_dir, directory=True) as tmp_dir, atomic_output(run.folder / REPORT_NAME) as tmp_html:
        for name, data in pngs.items():
            (tmp_dir / f"{name}.png").write_bytes(data)
        tmp_html.write_text(text, encoding="utf-8")
    return run.folder / REPORT_NAME
