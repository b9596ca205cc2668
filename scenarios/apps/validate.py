"""``foma validate [--measured LOG.csv [--plant-preset P] [--rig-preset R] [--control-preset C] [--compensate]]
[--out DIR]``: the paper's experiments, or a user's rig log against a model built from presets (default the
paper's plant with the SILS cascade and exact sensors; an identified preset of ``foma identify`` is a file).

Writes ``DIR/validation.json`` and one PNG per experiment (or ``DIR/measured_comparison.json`` and
``.png``) into a folder written atomically (:func:`scenarios.outputs.files.atomic_output`): a failed
run leaves no half-written results, and an existing DIR is replaced only when foma wrote it. The
location is checked before anything is computed.
"""

from __future__ import annotations

import json
from pathlib import Path

from scenarios.outputs.files import _clean, atomic_output, check_output_location


def _write_json(path: Path, doc: dict) -> None:
    """``doc`` as strict JSON (the outputs' one cleaner: numpy values to Python, NaN and inf to null)."""
    path.write_text(json.dumps(_clean(doc), indent=2, allow_nan=False) + "\n", encoding="utf-8")


def run_validation_command(out_dir: str, measured_csv: str | None, quiet: bool = False,
                           presets: dict | None = None) -> int:
    """Entry point of ``foma validate``; returns the exit status (1 when a tracking run is unstable).

    ``presets`` (``plant_preset``, ``rig_preset``, ``control_preset``, ``compensate``: the model of
    :func:`steering.experiments.preset_setup`) applies to ``measured_csv`` only."""
    from scenarios.core.parameters import ParameterError
    from steering import figures

    chosen = {k: v for k, v in (presets or {}).items() if v is not None and v is not False}
    if chosen and measured_csv is None:
        raise ParameterError(f"--{next(iter(chosen)).replace('_', '-')}: applies to --measured only")
    out = check_output_location(Path(out_dir))
    if measured_csv is not None:
        from steering.experiments import preset_setup
        from steering.measured import compare_with_measurement

        options = {"plant_preset": "paper", "rig_preset": None, "control_preset": None, "compensate": False,
                   **chosen}
        setup = preset_setup(**options).setup
        result, traces = compare_with_measurement(Path(measured_csv), setup)
        result["model"] = options
        with atomic_output(out, directory=True, written_by="foma validate --measured") as tmp:
            _write_json(tmp / "measured_comparison.json", result)
            figures.measured_figure(traces, tmp / "measured_comparison.png")
        print(
            f"measured {result['file']} ({result['input']}, {result['samples']} samples): max error "
            f"{result['max_error_pct']:.2f} %, RMS measured {result['rms_measured_rad']:.5f} rad, model "
            f"{result['rms_model_rad']:.5f} rad, RMS difference {result['rms_difference_pct']:.2f} %, RMS error "
            f"{result['rms_error_rad']:.5f} rad -> {out}"
        )
        return 0
    from scenarios.apps.progress import Steps
    from steering.validation import build_validation, format_report, step_count

    with atomic_output(out, directory=True, written_by="foma validate") as tmp, \
            Steps(step_count(), "foma validate", unit="experiment") as progress:
        doc = build_validation(tmp, progress.step)
        _write_json(tmp / "validation.json", doc)
    if not quiet:
        print(format_report(doc))
    n_figures = len(list(out.glob("*.png")))
    unstable = [r for r in doc["tracking"] if not r["stable"]]
    print(f"validation written to {out / 'validation.json'} with {n_figures} figures; unstable runs: {len(unstable)}")
    return 0 if not unstable else 1
