"""Run outputs: ``summary.json`` and ``traces/<variant>.csv``, written atomically.

Everything is written into a fresh temporary folder next to the target; only when every file is
complete is the folder moved into place (:func:`scenarios.outputs.runfolder.atomic_output`, which also moves
an existing folder aside first). On any error the temporary folder is removed, so no half-written
output directory is ever left behind. An existing folder is replaced only when foma wrote it: every
output folder carries the marker :data:`OUTPUT_MARKER` (:func:`check_output_location`, which the
commands also call before they simulate, so a bad ``--out`` is refused before any work).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.outputs.runfolder import OUTPUT_MARKER, atomic_output, check_output_location, is_foma_output

__all__ = ["OUTPUT_MARKER", "atomic_output", "check_output_location", "is_foma_output", "write_outputs",
           "write_trace_csv"]
from scenarios.runtime.columns import TRACE_COLUMNS


def _clean(obj: Any) -> Any:
    """JSON-safe copy: numpy scalars (booleans too) and arrays to Python, NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def write_trace_csv(path: Path, traces: np.ndarray) -> None:
    """The CSV columns of :data:`scenarios.runtime.columns.TRACE_COLUMNS` (the first columns of ``traces``)."""
    data = traces[:, : len(TRACE_COLUMNS)]
    with path.open("w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(TRACE_COLUMNS) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.9g")


def write_outputs(out_dir: Path | str, summary: dict[str, Any], traces: dict[str, np.ndarray],
                  written_by: str = "foma run") -> Path:
    """Write the summary and one CSV per variant to ``out_dir`` atomically; returns the folder."""
    target = Path(out_dir).resolve()
    with atomic_output(target, directory=True, written_by=written_by) as tmp:
        (tmp / "traces").mkdir()
        for name, arr in traces.items():
            write_trace_csv(tmp / "traces" / f"{name}.csv", arr)
        with (tmp / "summary.json").open("w", encoding="utf-8") as fh:
            json.dump(_clean(summary), fh, indent=2, allow_nan=False)
            fh.write("\n")
    return target
