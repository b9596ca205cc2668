"""Running a scenario: every variant through the composition root and the loop, metrics, table.

Also the ``foma run | list | check | show`` sub-commands (wired in :mod:`scenarios.apps.cli`).
"""

from __future__ import annotations

import contextlib
import json
import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from scenarios.apps.progress import Steps, note
from scenarios.outputs.files import check_output_location, write_outputs
from scenarios.runtime.columns import ALL_COLUMNS, COL
from scenarios.runtime.compose import PATH_MARGIN_M, build_closed_loop, compile_loop, shimmy_check, simulate
from scenarios.runtime.manoeuvres import build_path
from scenarios.runtime.metrics import compute_metrics
from scenarios.runtime.resolve import Resolved, VariantDef, check_run_memory, load_resolved, naming_file
from scenarios.runtime.schema import list_library
from scenarios.runtime.verdict import acceptance as acceptance_of_metrics
from scenarios.runtime.verdict import (
    capability_line,
    correction_checks,
    format_acceptance,
    rail_check,
    reduction,
)


@dataclass
class VariantResult:
    """One variant's run; ``shot_free_wall_time_s`` is the cost of its shot-free twin (0 when the twin
    was shared with an earlier variant of the same feedback and actuator)."""

    name: str
    metrics: dict[str, Any]
    design: dict[str, Any]
    traces: np.ndarray
    wall_time_s: float
    shot_free_wall_time_s: float = 0.0


@dataclass
class RunResult:
    resolved: Resolved
    variants: list[VariantResult]
    checks: dict[str, Any] = field(default_factory=dict)

    def by_name(self) -> dict[str, VariantResult]:
        return {v.name: v for v in self.variants}


def shot_free(res: Resolved) -> Resolved:
    """``res`` without the rounds: no recoil (the misfire's empty recoil model), everything else the same."""
    return replace(res, recoil=res.recoil._replace(shot_times_s=np.zeros(0)))


def shot_free_variant(variant: VariantDef) -> VariantDef:
    """The variant as it runs when no round is announced: its feedback and actuator, no fire-control plan."""
    return replace(variant, feedforward=False)


def n_shot_free_twins(res: Resolved) -> int:
    """How many shot-free twins :func:`run_resolved` runs (one per feedback design and actuator), for the memory
    check."""
    return len({_twin_key(v) for v in res.variants})


def _twin_key(variant: VariantDef) -> tuple[str, bool, bool, str]:
    """Variants with the same key share one shot-free twin: the same feedback design and actuator."""
    return variant.feedback, variant.lqr_observer, variant.lqr_step_weight, variant.actuator


def _timed_run(res: Resolved, variant: VariantDef, cache: dict, progress: Steps | None, what: str):
    note(progress, f"{variant.name}: building{what}")
    with naming_file(res.source_path):
        closed = build_closed_loop(res, variant, cache)
    note(progress, f"{variant.name}: compiling (or loading the compiled loop)")
    compile_loop(closed)  # outside the timing
    note(progress, f"{variant.name}: simulating {res.duration_s:g} s{what}")
    t0 = time.perf_counter()
    traces = simulate(closed)
    return closed, traces, time.perf_counter() - t0


def run_resolved(res: Resolved, progress: Steps | None = None) -> RunResult:
    """Build and run every variant and its shot-free twin (the actuator identification is shared).

    The twin (:func:`shot_free`, :func:`shot_free_variant`) gives the shot-induced metrics; variants
    with the same feedback design and actuator share one twin (:func:`_twin_key`). The twins are
    always run, on every manoeuvre: on a straight road they are nearly trivial, in a manoeuvre they
    carry the driver's own tracking error, and one definition of the figures holds for every scenario
    (cost: about one more run per variant, ``shot_free_wall_time_s``).
    ``progress``: a bar with one step per variant (``foma run``; a sweep's runs pass none).
    """
    cache: dict = {}
    length = res.speed_m_s * res.duration_s + PATH_MARGIN_M
    path = build_path(res.scenario.manoeuvre, length)
    quiet = shot_free(res)
    twins: dict[tuple[str, str], np.ndarray] = {}
    results = []
    for variant in res.variants:
        with progress.step(variant.name) if progress is not None else contextlib.nullcontext():
            closed, traces, wall = _timed_run(res, variant, cache, progress, "")
            key = _twin_key(variant)
            twin_wall = 0.0
            if key not in twins:
                _, twins[key], twin_wall = _timed_run(quiet, shot_free_variant(variant), cache, progress,
                                                      " (shot-free twin)")
            m = compute_metrics(traces, float(res.shot_times_s[0]), res.foma.feedforward.lead_s, res.base_step_s,
                                res.foma_ticks, res.settling_band_rad_s, path, twins[key])
        results.append(VariantResult(variant.name, m, closed.design, traces, wall, twin_wall))
    out = RunResult(res, results)
    out.checks = limit_checks(out)
    out.checks["shimmy"] = shimmy_check(res)
    return out


def limit_checks(run: RunResult) -> dict[str, Any]:
    """Corrections within the limits and at them (:func:`scenarios.runtime.verdict.correction_checks`), and the
    steering motor's voltage against its supply rail (``motor_rail``: variants with a motor)."""
    res = run.resolved
    lim = res.foma.limits
    out = correction_checks({v.name: v.metrics for v in run.variants}, lim.angle_rad, lim.rate_rad_s)
    supply = getattr(res.plant, "supply_voltage_v", None)
    rail = {}
    for v in run.variants:
        found = None if supply is None else rail_check(v.traces[:, COL["motor_voltage_v"]], supply)
        if found is not None:
            rail[v.name] = found
    out["motor_rail"] = rail
    return out


def acceptance(run: RunResult) -> dict[str, Any]:
    """The flagship's acceptance figures (:func:`scenarios.runtime.verdict.acceptance`) of a run."""
    return acceptance_of_metrics({v.name: v.metrics for v in run.variants}, run.checks["corrections_within_limits"])


#: the peak figures on which no FOMA variant may be worse than ``driver_only`` (tests/test_library_never_worse.py)
NEVER_WORSE_METRICS = (
    "peak_yaw_rate_dev_rad_s", "peak_heading_dev_rad", "peak_path_error_m",
    "shot_peak_path_error_m", "shot_peak_heading_change_rad", "shot_peak_yaw_rate_change_rad_s",
)


def reductions_against_driver(run: RunResult) -> dict[str, dict[str, float | None]]:
    """Per variant other than ``driver_only``: the reduction of each of :data:`NEVER_WORSE_METRICS` (None
    where undefined: no road)."""
    v = run.by_name()
    if "driver_only" not in v:
        return {}
    base = v["driver_only"].metrics
    return {n: {m: _reduction_or_none(base[m], r.metrics[m]) for m in NEVER_WORSE_METRICS}
            for n, r in v.items() if n != "driver_only"}


def summary_dict(run: RunResult) -> dict[str, Any]:
    res = run.resolved
    return {
        "scenario": res.as_dict(),
        "variants": {v.name: {"metrics": v.metrics, "design": v.design, "wall_time_s": v.wall_time_s,
                              "shot_free_wall_time_s": v.shot_free_wall_time_s}
                     for v in run.variants},
        "metrics_note": "peak_path_error_m / path_error_at_end_m: distance of the CG from the road path (the primary "
                        "lateral figure, the driver's own tracking error included); shot_*: the run minus its "
                        "shot-free twin (same seed and variant, no rounds, no fire-control plan), the shot's own "
                        "share; *_dev_*: deviations from the driver's intended motion (reference model)",
        "road_path": road_path_summary(run.resolved),
        "checks": run.checks,
        "acceptance": acceptance(run),
        "trace_columns_note": "traces/<variant>.csv: column_angle_rad, motor_voltage_v, motor_current_a are empty "
                              "(NaN) for the ideal actuator, which has no steering column or motor",
    }


def _fmt(value, scale: float = 1.0, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value * scale:.{digits}f}"


TABLE = (  # (metric, header, scale to human units, digits): road path first, then the shot's share
    ("peak_path_error_m", "path m", 1.0, 3),
    ("path_error_at_end_m", "path end m", 1.0, 3),
    ("shot_peak_path_error_m", "shot path m", 1.0, 3),
    ("shot_peak_heading_change_rad", "shot psi deg", 180 / math.pi, 3),
    ("shot_peak_yaw_rate_change_rad_s", "shot r deg/s", 180 / math.pi, 3),
    ("peak_yaw_rate_dev_rad_s", "r dev deg/s", 180 / math.pi, 3),
    ("peak_heading_dev_rad", "psi dev deg", 180 / math.pi, 3),
    ("peak_lateral_dev_m", "lat dev m", 1.0, 3),
    ("peak_sideslip_rad", "beta deg", 180 / math.pi, 3),
    ("peak_correction_rad", "corr deg", 180 / math.pi, 2),
    ("peak_correction_rate_rad_s", "corr deg/s", 180 / math.pi, 1),
    ("yaw_rate_settling_time_s", "settle s", 1.0, 2),
)
#: the reductions printed under the table (metric, label)
REDUCTIONS = (
    ("peak_path_error_m", "path"), ("shot_peak_path_error_m", "shot path"),
    ("shot_peak_heading_change_rad", "shot psi"), ("shot_peak_yaw_rate_change_rad_s", "shot r"),
    ("peak_heading_dev_rad", "psi dev"), ("peak_yaw_rate_dev_rad_s", "r dev"),
)


#: what a table cell says for a metric that is None (any other None or NaN: "n/a")
def _cell(metric: str, value, scale: float, digits: int) -> str:
    from scenarios.outputs.metric_legend import NONE_TEXT

    return NONE_TEXT[metric] if value is None and metric in NONE_TEXT else _fmt(value, scale, digits)


def settling_legend(res: Resolved) -> str:
    """What the table's settling column means, with the scenario's band."""
    from scenarios.runtime.metrics import SETTLING_HOLD_S

    return (f"settle s: time after the shot from which |r - r_ref| stays within "
            f"{math.degrees(res.settling_band_rad_s):g} deg/s (metrics.yaw_rate_settling_band_deg_s) to the end of "
            f"the run,\n  for at least {SETTLING_HOLD_S:g} s; not settled: outside the band at the end of the run, "
            f"or inside it for less than {SETTLING_HOLD_S:g} s")


def format_table(run: RunResult) -> str:
    """The comparison table (human units), the settling column's legend and the reduction against
    ``driver_only``."""
    names = [v.name for v in run.variants]
    width = max(14, max(len(n) for n in names) + 1)
    head = f"{'variant':<{width}}" + "".join(f"{h:>13}" for _, h, _, _ in TABLE) + f"{'wall ms':>9}{'twin ms':>9}"
    lines = [head, "-" * len(head)]
    base = run.by_name().get("driver_only")
    for v in run.variants:
        lines.append(f"{v.name:<{width}}" + "".join(f"{_cell(m, v.metrics[m], s, d):>13}" for m, _, s, d in TABLE)
                     + f"{v.wall_time_s * 1e3:>9.0f}{v.shot_free_wall_time_s * 1e3:>9.0f}")
    lines.append("path: distance from the road (driver's tracking included); shot: the run minus its shot-free twin "
                 "(twin ms: its cost, 0 when shared); dev: from the driver's intended motion")
    lines.append(settling_legend(run.resolved))
    if base is not None:
        lines.append("")
        lines.append("reduction against driver_only (" + " / ".join(label for _, label in REDUCTIONS) + "):")
        for v in run.variants:
            if v.name == "driver_only":
                continue
            r = [_reduction_or_none(base.metrics[m], v.metrics[m]) for m, _ in REDUCTIONS]
            lines.append(f"  {v.name:<{width}} " + " / ".join(
                "  n/a  " if x is None else f"{100 * x:5.1f} %" for x in r))
    return "\n".join(lines)


def _reduction_or_none(base: float | None, value: float | None) -> float | None:
    return None if base is None or value is None else reduction(base, value)


def road_path_summary(res: Resolved) -> dict[str, list[float]] | None:
    """The road path over the distance the run covers (x, y every 1 m), for the paths figure; None off-road."""
    path = build_path(res.scenario.manoeuvre, res.speed_m_s * res.duration_s + PATH_MARGIN_M)
    if path is None:
        return None
    step = max(1, int(round(1.0 / float(path[2][1] - path[2][0]))))
    return {"x_m": [float(x) for x in path[0][::step]], "y_m": [float(y) for y in path[1][::step]]}


def complete_checks(run: RunResult) -> list[str]:
    """The checks ``foma run`` adds after the variants: the SIL actuator's loaded capability into
    ``run.checks["actuator_capability"]`` (when a variant has the SIL actuator). Returns the run's warnings:
    the shimmy check's (:func:`run_resolved`), then the capability's (``foma run`` prints them)."""
    shim = run.checks["shimmy"]
    lines = [] if shim["stable"] else [shim["message"]]
    if any(v.actuator == "sil" for v in run.resolved.variants):
        from scenarios.runtime.capability import capability_summary, capability_warnings

        capability = capability_summary(run.resolved)
        run.checks["actuator_capability"] = capability
        lines += capability_warnings(capability)
    return lines


# --- sub-commands ---------------------------------------------------------------------------------

def table_legend() -> list[str]:
    """One line per column of :func:`format_table` (``foma run --explain``): header, unit, meaning
    (:mod:`scenarios.outputs.metric_legend`, the report's legend)."""
    from scenarios.outputs.metric_legend import legend

    width = max(len(h) for _, h, _, _ in TABLE)
    lines = ["columns:"]
    for metric, head, _, _ in TABLE:
        lg = legend(metric)
        lines.append(f"  {head:<{width}}  {lg.label}: {lg.description}")
    lines += [f"  {'wall ms':<{width}}  wall time of the variant's run", f"  {'twin ms':<{width}}  wall time of its "
              "shot-free twin (0: shared with another variant)"]
    return lines


def cmd_run(scenario: str, out: str | None, rrd: bool = True, view: bool = False, report: bool = False,
            explain: bool = False) -> int:
    """``foma run``: run every variant, write summary and traces, then the recording and report
    (``explain``: a legend line per table column after the table).

    The recording (``run.rrd``) and the report are written after the traces, each
    atomically, from the in-memory traces (so they hold the exact deviation columns).
    """
    res = load_resolved(scenario)
    out_dir = Path(out) if out else Path("out") / res.scenario.name
    check_output_location(out_dir)  # before the simulation: a bad --out costs nothing
    with naming_file(res.source_path):
        check_run_memory(res.n_ticks, len(res.variants) + n_shot_free_twins(res), recording=rrd or view)
    with Steps(len(res.variants), f"foma run {res.scenario.name}", unit="variant") as progress:
        run = run_resolved(res, progress)
    for line in complete_checks(run):
        print(f"foma run: warning: {line}", file=sys.stderr)
    capability = run.checks.get("actuator_capability")
    written = summary_dict(run)
    target = write_outputs(out_dir, written, {v.name: v.traces for v in run.variants})
    sc = res.scenario
    print(f"{sc.name}: {sc.vehicle.preset}, {sc.speed_km_h:g} km/h, {sc.manoeuvre.kind}, "
          f"{len(res.shot_times_s)} round(s) of {res.gun.name} from {res.shot_times_s[0]:g} s, "
          f"{res.duration_s:g} s at {res.base_step_s * 1e3:g} ms")
    print(format_table(run))
    if explain:
        print("\n".join(table_legend()))
    if capability is not None:
        print(capability_line(capability))
    for v in run.variants:
        if "preview" in v.design:
            cost_us = v.design["preview"]["tick_cost_s"] * 1e6
            print(f"{v.name}: re-planned every FOMA tick, compiled tick {cost_us:.2f} us "
                  f"(wall {v.wall_time_s * 1e3:.0f} ms for {res.duration_s:g} s simulated)")
    acc = acceptance(run)
    if acc:
        print(format_acceptance(acc))
    print(f"wrote {target}/summary.json and {len(run.variants)} trace file(s) in {target}/traces")
    traces = {v.name: dict(zip(ALL_COLUMNS, v.traces.T, strict=True)) for v in run.variants}
    if rrd or view:
        from scenarios.outputs.recording import write_recording

        write_recording(traces=traces, summary=written, out=target / "run.rrd")
        print(f"wrote {target}/run.rrd")
    if report:
        from scenarios.outputs.report import write_report
        from scenarios.outputs.runfolder import make_run

        summary = json.loads((target / "summary.json").read_text(encoding="utf-8"))  # as the file has it
        print(f"wrote {write_report(make_run(summary, traces, folder=target))}")
    if view:
        from scenarios.outputs.viewer import open_viewer

        return open_viewer(target / "run.rrd")
    return 0


def _shown_path(path: Path) -> str:
    """``path`` relative to the working directory when it lies under it, else absolute."""
    path = path.resolve()
    try:
        return str(path.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _shorten(text: str, width: int = 100) -> str:
    return text if len(text) <= width else text[:width].rsplit(" ", 1)[0] + " ..."


def _list_section(title: str, entries: list[tuple[str, Path, str]]) -> list[str]:
    if not entries:
        return [title, "  (none)"]
    width = max(len(name) for name, _, _ in entries) + 2
    lines = [title]
    for name, path, desc in entries:
        lines.append(f"  {name:<{width}}{_shown_path(path)}")
        if desc:
            lines.append(f"  {'':<{width}}{_shorten(desc)}")
    return lines


def cmd_list() -> int:
    """``foma list``: the bundled scenarios and sweeps, each with its file and first description line."""
    from scenarios.apps.sweep import list_sweeps
    from scenarios.runtime.schema import LIBRARY_DIR

    scenarios = [(name, LIBRARY_DIR / f"{name}.yaml", desc) for name, desc in list_library()]
    lines = _list_section("scenarios (foma run | check | show | actuator | hil NAME or FILE):", scenarios)
    lines += ["", *_list_section("sweeps (foma sweep | tune | check NAME or FILE):", list_sweeps())]
    print("\n".join(lines))
    return 0


def is_sweep_file(name_or_path: str) -> bool:
    """True for a sweep: a bundled sweep's name (not also a scenario's), or a YAML file with the ``base`` and
    ``parameters`` keys of a sweep."""
    from scenarios.apps.sweep import SWEEP_LIBRARY_DIR
    from scenarios.core.parameters import ParameterError, read_yaml_mapping
    from scenarios.runtime.schema import scenario_path

    path = Path(name_or_path)
    if not path.is_file():
        try:
            scenario_path(name_or_path)
            return False
        except ParameterError:
            return path.suffix == "" and path.parent == Path(".") and (SWEEP_LIBRARY_DIR / f"{path}.yaml").is_file()
    try:
        data = read_yaml_mapping(path)
    except ParameterError:
        return False  # the scenario loader says what is wrong with it
    return "base" in data and "parameters" in data


def cmd_check(scenario: str) -> int:
    """``foma check``: a scenario resolved with every variant's closed loop built, or every run of a sweep."""
    if is_sweep_file(scenario):
        from scenarios.apps.sweep import cmd_check_sweep

        return cmd_check_sweep(scenario)
    res = load_resolved(scenario)
    cache: dict = {}
    with naming_file(res.source_path), \
            Steps(len(res.variants), f"foma check {res.scenario.name}", unit="variant") as progress:
        for variant in res.variants:
            with progress.step(variant.name):
                build_closed_loop(res, variant, cache)
    shim = shimmy_check(res)
    note = "" if shim["stable"] else f"; warning: {shim['message']}"
    print(f"{res.source_path}: ok ({len(res.variants)} variant(s), {len(res.shot_times_s)} round(s), "
          f"{res.duration_s:g} s at {res.base_step_s * 1e3:g} ms){note}")
    return 0


def cmd_show(scenario: str) -> int:
    res = load_resolved(scenario)
    data = res.as_dict()
    data.pop("sources")
    print(yaml.safe_dump(_plain(data), sort_keys=False, width=110), end="")
    return 0


def _plain(obj):
    from scenarios.outputs.files import _clean

    return _clean(obj)
