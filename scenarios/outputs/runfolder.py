"""Reading a ``foma run`` output folder, and what the viewer and the report share.

A run folder holds ``summary.json`` (the resolved scenario and the metrics
of every variant) and ``traces/<variant>.csv`` with the columns of
:data:`TRACE_COLUMNS` (SI, unit in the name). :func:`load_run` reads and checks both;
every problem is a :class:`~scenarios.core.parameters.ParameterError` naming the file.

:func:`derived_signals` adds what the plots need and the CSV does not carry
(heading and lateral deviation from the driver's intended motion, when the
in-memory ``heading_dev_rad``/``lateral_dev_m`` columns are absent), and
:func:`variant_colour` gives every variant the same colour in the viewer and in
the report. :func:`atomic_output` writes a file or folder next to its final place
and moves it there only when complete; an existing one is replaced only when foma wrote
it (:func:`check_output_location`, the :data:`OUTPUT_MARKER` in every output folder).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.core.parameters import ParameterError, read_csv_rows
from scenarios.runtime.columns import TRACE_COLUMNS
from scenarios.runtime.metrics import METRIC_NAMES

BASELINE = "driver_only"

_KNOWN_COLOURS: dict[str, tuple[int, int, int]] = {
    "driver_only": (110, 110, 110),
    "foma_pid": (31, 119, 180),
    "foma_lqr": (255, 127, 14),
    "foma_ff": (44, 160, 44),
    "foma_mpc": (214, 39, 40),
    "ideal_actuator": (148, 103, 189),
}
_EXTRA_COLOURS: tuple[tuple[int, int, int], ...] = (
    (214, 39, 40),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (23, 190, 207),
)

Traces = dict[str, np.ndarray]


@dataclass
class RunData:
    """A run: its summary dict and, per variant (in run order), the trace columns."""

    summary: dict[str, Any]
    traces: dict[str, Traces]
    folder: Path | None = None
    metrics: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def variants(self) -> list[str]:
        return list(self.traces)


def variant_colour(name: str, order: list[str] | None = None) -> tuple[int, int, int]:
    """RGB colour of a variant: fixed for the built-in ones, then by position in the run."""
    if name in _KNOWN_COLOURS:
        return _KNOWN_COLOURS[name]
    others = [v for v in (order or [name]) if v not in _KNOWN_COLOURS]
    index = others.index(name) if name in others else sum(map(ord, name))
    return _EXTRA_COLOURS[index % len(_EXTRA_COLOURS)]


def variant_colour_mpl(name: str, order: list[str] | None = None) -> tuple[float, float, float]:
    r, g, b = variant_colour(name, order)
    return (r / 255.0, g / 255.0, b / 255.0)


# ---------------------------------------------------------------- validation


def check_traces(variant: str, cols: Mapping[str, Any], where: str = "") -> Traces:
    """Float arrays of equal length, every required column present, time increasing."""
    where = where or f"traces of {variant!r}"
    missing = [c for c in TRACE_COLUMNS if c not in cols]
    if missing:
        raise ParameterError(f"{where}: missing column {missing[0]!r}")
    out: Traces = {}
    n = None
    for name, values in cols.items():
        try:
            arr = np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ParameterError(f"{where}: column {name!r} is not numeric") from None
        if n is None:
            n = arr.size
        elif arr.size != n:
            raise ParameterError(f"{where}: column {name!r} has {arr.size} rows, expected {n}")
        out[name] = arr
    t = out["time_s"]
    if t.size < 2:
        raise ParameterError(f"{where}: needs at least two rows")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ParameterError(f"{where}: time_s must be finite and strictly increasing")
    return out


def read_trace_csv(path: Path, variant: str) -> Traces:
    all_rows = read_csv_rows(path)
    if not all_rows or not all_rows[0]:
        raise ParameterError(f"{path}: empty file")
    header = [h.strip() for h in all_rows[0]]
    rows = [row for row in all_rows[1:] if row]
    if len(set(header)) != len(header):
        raise ParameterError(f"{path}: duplicate column names")
    try:
        data = np.array(rows, dtype=np.float64)
    except ValueError:
        raise ParameterError(f"{path}: non-numeric value or ragged rows") from None
    if data.ndim != 2 or data.shape[1] != len(header):
        raise ParameterError(f"{path}: every row must have {len(header)} values")
    return check_traces(variant, {h: data[:, i] for i, h in enumerate(header)}, where=str(path))


def _variant_names(summary: dict[str, Any]) -> list[str] | None:
    """The variant order the summary records, if it records one."""
    for key in ("variants", "metrics", "results"):
        value = summary.get(key)
        if isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
            return list(value)
        if isinstance(value, list) and value and all(isinstance(v, dict) and "name" in v for v in value):
            return [str(v["name"]) for v in value]
    scenario = summary.get("scenario")
    if isinstance(scenario, dict):
        return _variant_names({k: scenario.get(k) for k in ("variants",) if k in scenario})
    return None


def _find_metric_dict(value: Any) -> dict[str, float] | None:
    if isinstance(value, dict):
        if any(m in value for m in METRIC_NAMES):
            return {k: float(v) for k, v in value.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        for key in ("metrics", "results"):
            if key in value:
                found = _find_metric_dict(value[key])
                if found is not None:
                    return found
    return None


def extract_metrics(summary: dict[str, Any], variants: list[str]) -> dict[str, dict[str, float]]:
    """Per variant, its metrics dict; tolerant of ``{variants|metrics|results: {name: {...}}}`` or lists."""
    out: dict[str, dict[str, float]] = {}
    for key in ("variants", "metrics", "results"):
        value = summary.get(key)
        items: list[tuple[str, Any]] = []
        if isinstance(value, dict):
            items = list(value.items())
        elif isinstance(value, list):
            items = [(str(v.get("name")), v) for v in value if isinstance(v, dict)]
        for name, entry in items:
            if name in variants and name not in out:
                found = _find_metric_dict(entry)
                if found is not None:
                    out[name] = found
    return out


def load_run(folder: str | os.PathLike[str]) -> RunData:
    """Read ``summary.json`` and ``traces/*.csv``; problems are :class:`ParameterError`."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ParameterError(f"{folder}: no such run folder")
    summary_path = folder / "summary.json"
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"{summary_path}: missing (not a foma run folder?)") from None
    except OSError as exc:
        raise ParameterError(f"{summary_path}: cannot read file ({exc.strerror})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        line = getattr(exc, "lineno", None)
        raise ParameterError(f"{summary_path}:{f' line {line}' if line else ''} malformed JSON") from None
    if not isinstance(summary, dict):
        raise ParameterError(f"{summary_path}: expected an object at the top level")
    trace_dir = folder / "traces"
    if not trace_dir.is_dir():
        raise ParameterError(f"{trace_dir}: missing traces folder")
    files = {p.stem: p for p in sorted(trace_dir.glob("*.csv"))}
    if not files:
        raise ParameterError(f"{trace_dir}: no traces/<variant>.csv files")
    order = _variant_names(summary)
    if order:
        absent = [v for v in order if v not in files]
        if absent:
            raise ParameterError(f"{trace_dir / (absent[0] + '.csv')}: missing trace of variant {absent[0]!r}")
        names = order + [v for v in files if v not in order]
    else:
        names = list(files)
    traces = {name: read_trace_csv(files[name], name) for name in names}
    return make_run(summary, traces, folder=folder)


def make_run(summary: dict[str, Any], traces: Mapping[str, Mapping[str, Any]], folder: Path | None = None) -> RunData:
    """A :class:`RunData` from in-memory traces (checked as the CSV files are)."""
    if not isinstance(summary, dict):
        raise ParameterError("summary: expected a mapping")
    if not traces:
        raise ParameterError("traces: no variants")
    checked = {str(v): check_traces(str(v), cols) for v, cols in traces.items()}
    return RunData(summary=summary, traces=checked, folder=folder, metrics=extract_metrics(summary, list(checked)))


# ---------------------------------------------------------------- derived signals


class ReferenceTracker:
    """Heading and lateral deviation from the intended motion, block by block.

    Uses the in-memory columns ``heading_ref_rad``, ``heading_dev_rad``, ``lateral_dev_m``,
    ``x_ref_m``, ``y_ref_m`` when a block carries them. Otherwise the intended heading is
    the initial heading plus the (trapezoidal) integral of ``yaw_rate_ref_rad_s``, the
    intended path is the actual along-track distance driven along that heading, and the
    lateral deviation is the signed distance (positive to the left) from that path at the
    same time. State carries over between blocks, so a live sink and a whole run give the
    same numbers.
    """

    def __init__(self) -> None:
        self._last: tuple[float, float, float, float, float, float, float] | None = None

    def update(self, cols: Mapping[str, np.ndarray]) -> Traces:
        t, r = cols["time_s"], cols["yaw_rate_ref_rad_s"]
        x, y = cols["x_m"], cols["y_m"]
        n = t.size
        if self._last is None:
            t_prev, r_prev, x_prev, y_prev = t[0], r[0], x[0], y[0]
            psi0, xr0, yr0 = float(cols["heading_rad"][0]), float(x[0]), float(y[0])
            first = True
        else:
            t_prev, r_prev, x_prev, y_prev, psi0, xr0, yr0 = self._last
            first = False
        tt = np.concatenate(([t_prev], t))
        dt = np.diff(tt)
        step = np.hypot(np.diff(np.concatenate(([x_prev], x))), np.diff(np.concatenate(([y_prev], y))))
        if first and n > 1:
            step[0] = 0.0
        if "heading_ref_rad" in cols:
            heading_ref = np.asarray(cols["heading_ref_rad"], dtype=np.float64)
        else:
            rr_ = np.concatenate(([r_prev], r))
            heading_ref = psi0 + np.cumsum(0.5 * (rr_[1:] + rr_[:-1]) * dt)
        if "x_ref_m" in cols and "y_ref_m" in cols:
            x_ref, y_ref = np.asarray(cols["x_ref_m"]), np.asarray(cols["y_ref_m"])
        else:
            x_ref = xr0 + np.cumsum(step * np.cos(heading_ref))
            y_ref = yr0 + np.cumsum(step * np.sin(heading_ref))
        if "heading_dev_rad" in cols:
            heading_dev = np.asarray(cols["heading_dev_rad"], dtype=np.float64)
        else:
            heading_dev = np.angle(np.exp(1j * (cols["heading_rad"] - heading_ref)))
        if "lateral_dev_m" in cols:
            lateral_dev = np.asarray(cols["lateral_dev_m"], dtype=np.float64)
        else:
            lateral_dev = -(x - x_ref) * np.sin(heading_ref) + (y - y_ref) * np.cos(heading_ref)
        self._last = (float(t[-1]), float(r[-1]), float(x[-1]), float(y[-1]), float(heading_ref[-1]),
                      float(x_ref[-1]), float(y_ref[-1]))  # fmt: skip
        return {"heading_ref_rad": heading_ref, "heading_dev_rad": heading_dev, "lateral_dev_m": lateral_dev,
                "x_ref_m": x_ref, "y_ref_m": y_ref}  # fmt: skip


def derived_signals(cols: Mapping[str, np.ndarray]) -> Traces:
    """:class:`ReferenceTracker` over a whole run."""
    return ReferenceTracker().update(cols)


def shot_indices(recoil_force_n: np.ndarray) -> np.ndarray:
    """Index of the peak force of every recoil pulse (rising edge above 5 % of the largest)."""
    f = np.abs(recoil_force_n)
    peak = float(f.max()) if f.size else 0.0
    if peak <= 0.0 or not math.isfinite(peak):
        return np.zeros(0, dtype=np.int64)
    on = f > 0.05 * peak
    starts = np.flatnonzero(on & ~np.concatenate(([False], on[:-1])))
    ends = np.flatnonzero(on & ~np.concatenate((on[1:], [False])))
    return np.array([s + int(np.argmax(f[s : e + 1])) for s, e in zip(starts, ends, strict=True)], dtype=np.int64)


def _find_key(value: Any, key: str, depth: int = 0) -> Any:
    if depth > 4:
        return None
    if isinstance(value, dict):
        if key in value:
            return value[key]
        for v in value.values():
            found = _find_key(v, key, depth + 1)
            if found is not None:
                return found
    return None


def hull_outline_m(summary: dict[str, Any]) -> tuple[float, float, float]:
    """Hull front and rear (from the CG, rear negative) and half width for the top-down view.

    From the vehicle's axles in the summary (``x_m``, ``track_m``) with 1.2 m overhangs and
    0.25 m beyond the track; without them an 8x8-like 7.9 m x 3.0 m hull centred on the CG.
    """
    axles = _find_key(summary, "axles")
    try:
        xs = [float(a["x_m"]) for a in axles]
        tracks = [float(a["track_m"]) for a in axles]
    except (TypeError, KeyError, ValueError):
        return 3.95, -3.95, 1.5
    if not xs or not all(map(math.isfinite, xs + tracks)):
        return 3.95, -3.95, 1.5
    return max(xs) + 1.2, min(xs) - 1.2, max(tracks) / 2.0 + 0.25


def hull_body_m(summary: dict[str, Any]) -> np.ndarray:
    """Closed hull outline in hull axes [m] (x forward from the CG, y left; bow marked), shape ``(6, 2)``."""
    front, rear, half = hull_outline_m(summary)
    return np.array([[rear, -half], [front - 0.8, -half], [front, 0.0], [front - 0.8, half], [rear, half],
                     [rear, -half]])  # fmt: skip


def gun_world_angle(summary: dict[str, Any], cols: Traces) -> np.ndarray:
    """World angle of the gun at every sample.

    From the turret the summary records (``fixed`` azimuth on the hull, ``stabilised``
    world bearing, ``scheduled`` azimuth steps); without one, from the direction of
    the first recoil force (the gun points against it); else straight ahead.
    """
    heading = cols["heading_rad"]
    t = cols["time_s"]
    turret = _find_key(summary, "turret")
    if isinstance(turret, dict):
        mode = turret.get("mode")
        if mode == "fixed" and isinstance(turret.get("azimuth_rad"), (int, float)):
            return heading + float(turret["azimuth_rad"])
        if mode == "stabilised" and isinstance(turret.get("bearing_rad"), (int, float)):
            return np.full_like(heading, float(turret["bearing_rad"]))
        sched = turret.get("schedule")
        if mode == "scheduled" and isinstance(sched, list) and sched:
            try:
                times = np.array([float(s["time_s"]) for s in sched])
                az = np.array([float(s["azimuth_rad"]) for s in sched])
            except (KeyError, TypeError, ValueError):
                times = az = None
            if times is not None:
                idx = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(az) - 1)
                return heading + az[idx]
    shots = shot_indices(cols["recoil_force_n"])
    if shots.size:
        k = shots[0]
        fx, fy = cols["dist_fx_n"][k], cols["dist_fy_n"][k]
        if fx or fy:
            return heading + math.atan2(-fy, -fx)
    return heading.copy()


# ---------------------------------------------------------------- atomic output and ownership

#: the marker file foma writes into every output folder it creates; only a folder that carries it (or an
#: empty one) is ever replaced, so a user's folder or file is never deleted (DESIGN.md section 9)
OUTPUT_MARKER = ".foma-output.json"


def write_marker(folder: Path, written_by: str) -> None:
    """Mark ``folder`` as written by ``written_by`` (e.g. ``"foma run"``)."""
    text = json.dumps({"written_by": written_by, "note": "written by foma, which may replace this folder"})
    (Path(folder) / OUTPUT_MARKER).write_text(text + "\n", encoding="utf-8")


def is_foma_output(folder: Path) -> bool:
    """True when ``folder`` is a folder that carries :data:`OUTPUT_MARKER` (foma wrote it)."""
    return Path(folder).is_dir() and (Path(folder) / OUTPUT_MARKER).is_file()


def json_written_by(path: Path, who: str) -> bool:
    """True when ``path`` is a JSON object whose ``written_by`` is ``who`` (a report a command wrote)."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("written_by") == who


def _replaceable_folder(folder: Path) -> bool:
    """An existing folder foma may replace: marked, inside a marked folder (a run's ``figures``), or empty."""
    return is_foma_output(folder) or is_foma_output(folder.parent) or not any(folder.iterdir())


def check_output_location(final: Path, *, directory: bool = True, option: str = "--out",
                          owned: Callable[[Path], bool] | None = None) -> Path:
    """Refuse, before any work, an output location that could not be written or must not be replaced.

    ``final`` must not sit under a file, its nearest existing folder must be writable (tried with a
    probe folder, removed at once), and an existing ``final`` must be a folder foma wrote (or an empty
    one) for a folder output, a file in a folder foma wrote (or one ``owned`` accepts) for a file
    output. Returns ``final`` resolved; every refusal is one :class:`ParameterError` naming ``option``.
    """
    final = Path(final).absolute()
    where = f"{option} {final}"
    parent = final.parent
    while not parent.exists() and not parent.is_symlink():
        parent = parent.parent
    if not parent.is_dir():
        raise ParameterError(f"{where}: {parent} is a file, not a folder; expected a location in a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".foma-probe.", dir=parent))
    except OSError as exc:
        raise ParameterError(f"{where}: cannot write in {parent} ({exc.strerror}); expected a writable "
                             f"location") from None
    if final.is_dir():
        if not directory:
            raise ParameterError(f"{where}: is a folder; expected a file name")
        if not _replaceable_folder(final):
            raise ParameterError(f"{where}: exists and was not written by foma (no {OUTPUT_MARKER} in it); expected "
                                 f"a new or empty folder (foma never replaces a folder it did not write)")
    elif final.exists() or final.is_symlink():
        if directory:
            raise ParameterError(f"{where}: is a file; expected a new folder, or one foma wrote "
                                 f"(a file is never replaced)")
        if not (is_foma_output(final.parent) or (owned is not None and owned(final))):
            raise ParameterError(f"{where}: exists and was not written by foma; expected a new file name "
                                 f"(foma never replaces a file it did not write)")
    return final


@contextlib.contextmanager
def atomic_output(final: Path, *, directory: bool = False, written_by: str | None = None,
                  option: str = "--out", owned: Callable[[Path], bool] | None = None) -> Iterator[Path]:
    """Yield a temporary path next to ``final``; on success move it into place, else remove it.

    The location is checked first (:func:`check_output_location`: an existing ``final`` is replaced
    only when foma wrote it). A folder with ``written_by`` gets the :data:`OUTPUT_MARKER` naming it.
    """
    final = check_output_location(final, directory=directory, option=option, owned=owned)
    final.parent.mkdir(parents=True, exist_ok=True)
    if directory:
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent))
    else:
        fd, name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
        os.close(fd)
        tmp = Path(name)
    try:
        if directory and written_by is not None:
            write_marker(tmp, written_by)
        yield tmp
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            tmp.unlink(missing_ok=True)
        raise
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod((0o777 if directory else 0o666) & ~umask)
    if directory:
        if final.exists():
            old = final.with_name(f".{final.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            final.rename(old)
            tmp.rename(final)
            shutil.rmtree(old, ignore_errors=True)
        else:
            tmp.rename(final)
    else:
        os.replace(tmp, final)


def save_run(run: RunData, folder: str | os.PathLike[str]) -> Path:
    """Write ``summary.json`` and ``traces/<variant>.csv`` (the run-folder layout; used by tests)."""
    folder = Path(folder)
    (folder / "traces").mkdir(parents=True, exist_ok=True)
    write_marker(folder, "save_run")
    (folder / "summary.json").write_text(json.dumps(run.summary, indent=1), encoding="utf-8")
    for variant, cols in run.traces.items():
        names = list(TRACE_COLUMNS)
        data = np.column_stack([cols[c] for c in names])
        np.savetxt(folder / "traces" / f"{variant}.csv", data, delimiter=",", header=",".join(names),
                   comments="", fmt="%.17g")  # fmt: skip
    run.folder = folder
    return folder


def trace_metrics(run: RunData) -> dict[str, dict[str, float]]:
    """Metrics read off the traces (deviations from the first shot on), for variants whose summary has none.

    A subset of :data:`scenarios.runtime.metrics.METRIC_NAMES` (the run's own figures start the window at the
    feedforward's lead and hold the settling time and path errors, which need the scenario).
    """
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
