"""``foma identify LOG.csv ... --out PRESET.yaml``: plant (and rig) parameters fitted to rig logs.

Reads each log as ``foma validate --measured`` does (the same one-line errors), builds the model of
``--plant-preset`` (with ``--rig-preset``'s overrides, encoders and dead time, and ``--control-preset``'s
cascade for a closed-loop log: :func:`steering.experiments.preset_setup`) and fits ``--free``
(:mod:`steering.identification`). Writes, once the fit
has finished and atomically:

- ``PRESET.yaml``: a complete plant preset, every field ``{value, source}``; an identified value's
  source is ``identified from LOG.csv (date, N samples, fit RMS ...)``, the others keep their preset's;
- ``PRESET.rig.yaml`` (with ``--rig-preset``): the rig preset with its identified overrides and dead time;
- ``PRESET.identify.json``: the paper's Table 2 metrics of each log before and after, the estimates with
  95 % intervals, correlations, singular values, and the parameters the logs cannot tell apart.

``foma identify --design-input --out CMD.csv``: the designed command (:mod:`steering.excitation`) as a
log-format CSV (``time_s``, ``wheel_angle_cmd_rad``) and ``CMD.json`` with its predicted intervals.
A preset name ending in .yaml is a file (so an identified preset can be refined or compared).
"""

from __future__ import annotations

import datetime
import json
import math
from pathlib import Path

import yaml

from scenarios.core.parameters import ParameterError
from scenarios.outputs.files import _clean

WRITTEN_BY = "foma identify"
#: duration of the designed command [s]: two periods of the slowest candidate sine and the chirp's sweep
DESIGN_DURATION_S = 10.0


def _owned(path: Path) -> bool:
    """True when ``path`` is a file foma identify wrote: the report beside it names it."""
    stem = path.name
    for suffix in (".identify.json", ".rig.yaml", ".yaml", ".json", ".csv"):
        if stem.endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    from scenarios.outputs.runfolder import json_written_by

    return any(json_written_by(path.with_name(stem + suffix), WRITTEN_BY) for suffix in (".identify.json", ".json"))


def _sourced(value, source: str) -> dict:
    return {"value": value.item() if hasattr(value, "item") else value, "source": source}


def preset_documents(plant, result: dict, plant_sources: dict, rig_sources: dict | None, rig_preset: str | None,
                     identified_source: str, report_name: str) -> tuple[dict, dict | None]:
    """(plant preset, rig preset or None) as sourced mappings: identified values with ``identified_source``,
    parameters the logs cannot pin down kept with a note, every other value and source from the presets."""
    from steering.identification import DEAD_TIME

    estimates = result["estimates"]
    identified = {n for n, e in estimates.items() if e["value"] is not None}
    rig_keys = [k.removeprefix("plant_overrides.") for k in (rig_sources or {}) if k.startswith("plant_overrides.")]
    final = result["setup"]

    def source_of(name: str, kept: str) -> str:
        if name in identified:
            return identified_source
        if name in estimates:
            return f"{kept}; kept: not identifiable from the log(s) ({'; '.join(estimates[name]['reasons'])})"
        return kept

    description = f"written by foma identify, {identified_source}; estimates and intervals in {report_name}"
    plant_doc: dict = {"description": f"Plant preset {description}."}
    for name in type(plant).model_fields:
        if name in rig_keys:  # the rig preset carries it
            plant_doc[name] = _sourced(getattr(plant, name), plant_sources[name])
        else:
            plant_doc[name] = _sourced(getattr(final.plant, name), source_of(name, plant_sources[name]))
    if rig_preset is None:
        return plant_doc, None
    rig_doc: dict = {"description": f"Rig preset ({rig_preset}) {description}."}
    rig_doc["plant_overrides"] = {name: _sourced(getattr(final.plant, name),
                                                 source_of(name, rig_sources[f"plant_overrides.{name}"]))
                                  for name in rig_keys}
    s = final.sensors
    dead_time_s = round(s.dead_ticks * final.control.sample_time_s, 12)
    rig_doc["imperfections"] = {
        "column_encoder_counts_per_rev": _sourced(int(s.column_counts_per_rev),
                                                  rig_sources["imperfections.column_encoder_counts_per_rev"]),
        "wheel_encoder_counts_per_rev": _sourced(int(s.wheel_counts_per_rev),
                                                 rig_sources["imperfections.wheel_encoder_counts_per_rev"]),
        DEAD_TIME: _sourced(dead_time_s, source_of(DEAD_TIME, rig_sources[f"imperfections.{DEAD_TIME}"])),
    }
    return plant_doc, rig_doc


def _dump(doc: dict) -> str:
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, allow_unicode=True, width=10_000)


def _paths(out: str) -> tuple[Path, Path, Path]:
    path = Path(out)
    if not out.endswith((".yaml", ".yml")):
        raise ParameterError(f"--out: {out}: must end in .yaml or .yml (a preset file)")
    stem = path.name.rsplit(".", 1)[0]
    return path, path.with_name(stem + ".rig.yaml"), path.with_name(stem + ".identify.json")


def report_document(result: dict, logs: list[str], options: dict, today: str) -> dict:
    """``PRESET.identify.json``: options, metrics before/after, estimates, correlations, identifiability."""
    estimates = result["estimates"]
    return _clean({
        "written_by": WRITTEN_BY, "date": today, "logs": logs, "options": options,
        "free": result["free"],
        "not_identifiable": {n: e["reasons"] for n, e in estimates.items() if e["value"] is None},
        "hardly_told_apart": {n: e["hardly_told_apart_from"] for n, e in estimates.items()
                              if e.get("hardly_told_apart_from")},
        "estimates": estimates,
        "correlation": result["correlation"],
        "singular_value_ratios": result["singular_value_ratios"],
        "response_surface": result["response_surface"],
        "residual_variance_inflation": result["variance_inflation"],
        "dead_time": result.get("dead_time"),
        "fit_rms": result["fit_rms"],
        "table2_metrics": [{"log": name, **m} for name, m in zip(logs, result["metrics"], strict=True)],
        "evaluations": result["evaluations"], "wall_time_s": result["wall_time_s"],
        "method": "scipy.optimize.least_squares on the simulated response (output error), multi-start; dead time "
                  "read from the logged voltage with the cascade replayed (else scanned over whole ticks); "
                  "estimates and 95 % intervals from a quadratic response surface of the "
                  "cost (roughness) plus the noise's s^2 kappa (J^T J)^-1 (steering/identification.py)",
    })


def _print_summary(result: dict, paths: list[Path]) -> None:
    for name, e in result["estimates"].items():
        if e["value"] is None:
            print(f"{name}: not identifiable ({'; '.join(e['reasons'])}); 95 % interval [{e['ci_low']:.3g}, "
                  f"{e['ci_high']:.3g}], preset value kept")
        else:
            print(f"{name}: {e['value']:.5g} (95 % [{e['ci_low']:.4g}, {e['ci_high']:.4g}], start {e['start']:.5g})")
    dead_time = result.get("dead_time")
    if dead_time is not None:
        print("dead time: read from the logged voltage (the cascade replayed)" if dead_time["method"] == "voltage"
              else f"dead time: scanned with the fit, as {dead_time['why_scanned']}")
    for i, m in enumerate(result["metrics"]):
        b, a = m["before"], m["after"]
        print(f"log {i + 1}: Table 2 max error {b['max_error_pct']:.2f} % -> {a['max_error_pct']:.2f} %, RMS "
              f"difference {b['rms_difference_pct']:.2f} % -> {a['rms_difference_pct']:.2f} %, RMS error "
              f"{b['rms_error_rad']:.5f} -> {a['rms_error_rad']:.5f} rad")
    print(f"{result['evaluations']} simulations in {result['wall_time_s']:.1f} s; wrote " + ", ".join(map(str, paths)))


def cmd_identify(logs: list[str], out: str | None, plant_preset: str = "paper", rig_preset: str | None = None,
                 control_preset: str | None = None, compensate: bool = False, free: list[str] | None = None,
                 starts: int = 3, seed: int = 0, design_input: bool = False) -> int:
    """``foma identify``: fit, print the estimates and metrics, write the presets and the report."""
    from scenarios.apps.progress import Steps
    from scenarios.outputs.runfolder import atomic_output, check_output_location
    from steering.experiments import preset_setup
    from steering.identification import check_free, identify
    from steering.measured import read_measured_csv

    if design_input:
        return cmd_design_input(out or "out/identify_input.csv", plant_preset, rig_preset, control_preset,
                                compensate, free or [])
    if not logs:
        raise ParameterError("LOG.csv: give at least one rig log (or --design-input)")
    if starts < 1:
        raise ParameterError("--starts: must be 1 or more")
    preset_path, rig_path, report_path = _paths(out or "out/identified.yaml")
    targets = [preset_path, report_path] + ([rig_path] if rig_preset else [])
    for target in targets:
        check_output_location(target, directory=False, owned=_owned)
    setup, plant, plant_sources, rig_sources = preset_setup(plant_preset, rig_preset, control_preset, compensate)
    names = check_free(free or [], rig_preset is not None)
    data = [read_measured_csv(Path(p)) for p in logs]
    # no total: the dead-time rescans and refits run only when they move
    with Steps(None, "foma identify", unit="stage") as progress:
        result = identify(data, setup, names, n_starts=starts, seed=seed, step=progress.step)
    today = datetime.date.today().isoformat()
    samples = sum(int(d["time_s"].size) for d in data)
    rms = result["fit_rms"][0]["wheel_angle_rad"]
    source = (f"identified from {', '.join(Path(p).name for p in logs)} ({today}, {samples} samples, fit RMS "
              f"{rms:.3g} rad wheel angle)")
    plant_doc, rig_doc = preset_documents(plant, result, plant_sources, rig_sources, rig_preset, source,
                                          report_path.name)
    options = {"plant_preset": plant_preset, "rig_preset": rig_preset, "control_preset": control_preset,
               "compensate": compensate, "starts": starts, "seed": seed}
    report = report_document(result, [str(p) for p in logs], options, today)
    with atomic_output(preset_path, owned=_owned) as tmp_preset, \
            atomic_output(report_path, owned=_owned) as tmp_report:
        tmp_preset.write_text(_dump(plant_doc), encoding="utf-8")
        tmp_report.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
        if rig_doc is not None:
            with atomic_output(rig_path, owned=_owned) as tmp_rig:
                tmp_rig.write_text(_dump(rig_doc), encoding="utf-8")
    _print_summary(result, targets)
    return 0


def cmd_design_input(out: str, plant_preset: str, rig_preset: str | None, control_preset: str | None,
                     compensate: bool, free: list[str]) -> int:
    """``foma identify --design-input``: write the designed command and its predicted intervals."""
    from scenarios.apps.progress import Steps
    from scenarios.outputs.runfolder import atomic_output, check_output_location
    from steering.design import design_input
    from steering.experiments import preset_setup
    from steering.identification import check_free

    csv_path = Path(out)
    if not out.endswith(".csv"):
        raise ParameterError(f"--out: {out}: with --design-input, a .csv file (the command in the log format)")
    json_path = csv_path.with_suffix(".json")
    for target in (csv_path, json_path):
        check_output_location(target, directory=False, owned=_owned)
    setup, _, _, _ = preset_setup(plant_preset, rig_preset, control_preset, compensate)
    names = check_free(free, rig_preset is not None)
    with Steps(None, "foma identify --design-input", unit="design") as progress:
        design, command, prediction = design_input(setup, names, DESIGN_DURATION_S, progress.step)
    doc = _clean({"written_by": WRITTEN_BY, "date": datetime.date.today().isoformat(),
                       "design": design.as_dict(), "predicted": prediction,
                       "options": {"plant_preset": plant_preset, "rig_preset": rig_preset,
                                   "control_preset": control_preset, "compensate": compensate, "free": list(names)}})
    dt = setup.control.sample_time_s
    with atomic_output(csv_path, owned=_owned) as tmp_csv, atomic_output(json_path, owned=_owned) as tmp_json:
        lines = ["time_s,wheel_angle_cmd_rad"] + [f"{k * dt:.6f},{v:.9g}" for k, v in enumerate(command)]
        tmp_csv.write_text("\n".join(lines) + "\n", encoding="utf-8")
        tmp_json.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    for name, p in prediction["parameters"].items():
        print(f"{name}: predicted 95 % interval +-{100 * p['relative_half_width']:.1f} % "
              f"({'identifiable' if p['identifiable'] else 'NOT identifiable'})")
    print(f"designed input: sine {math.degrees(design.sine_amplitude_rad):.2f} deg at {design.sine_freq_hz:.3f} Hz "
          f"plus a {math.degrees(design.chirp_amplitude_rad):.3f} deg chirp; wrote {csv_path} and {json_path}")
    return 0
