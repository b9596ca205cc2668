"""Scenario sweeps: a base scenario plus parameters varied by dotted path, run in parallel, resumable.

A sweep file (YAML, validated like the scenarios: unknown keys rejected, the field path in every
error) names a base scenario, fixed ``overrides`` applied to every run, and ``parameters``, each a
dotted path into the scenario as written (``turret.azimuth_deg``, ``road.friction_scale``,
``actuator.plant_overrides.wheel_damping_nm_s_per_rad``, ``firing.events.0.time_s``: an integer
segment indexes a list). The runs are

- ``grid``: the Cartesian product of every parameter's ``values`` (or ``linspace``), the first
  parameter varying slowest;
- ``lhs``: a seeded Latin hypercube (:class:`scipy.stats.qmc.LatinHypercube`) of ``samples`` points;
- ``random``: ``samples`` independent uniform points from ``numpy.random.default_rng(seed)``.

For sampling, ``low``/``high`` give a continuous uniform range (``integer: true`` rounds it) and
``values``/``linspace`` a discrete set drawn with equal probability. The same seed gives the same
runs. An optional ``tune`` section (:class:`TuneSection`) is read only by ``foma tune``
(:mod:`scenarios.apps.tune`), which tunes a controller over the sweep's runs; ``foma sweep`` ignores it.

Every run executes every variant of its scenario through :func:`scenarios.apps.run.run_resolved` (the
same code and metrics as ``foma run``). Its **run id** is a SHA-256 over the validated scenario
(every default filled in), the bytes of the recoil table and of the preset files (``*.yaml`` driver
or controller presets) it names, and the bytes of every preset data file of the project: the same
inputs give the same id, a changed preset gives a new one.

Output ``DIR/results.parquet``: one row per completed run (sorted by ``run_index``): ``run_id``,
``run_index``, one column per parameter (named by its path), ``error`` (null, or the one-line reason
a run could not be built), ``wall_time_s``, ``source_digest`` (code version), and
``<variant>.<metric>`` for every variant and metric (SI units, as in ``summary.json``). Completed
rows are written in chunks; each chunk rewrites the table to a temporary file that is then renamed
over ``results.parquet``, so the file is always a complete, consistent table of finished runs, also
after an interruption (Ctrl-C, a killed process: at most the rows of the last unfinished chunk are
lost). Running the same sweep into the same folder again skips every run whose id is in the table.
With ``driver_only`` among the variants, ``DIR/reductions.json`` and ``figures/reductions.png`` give every
other variant's worst-case and median reduction of the headline metrics over the runs
(:mod:`scenarios.outputs.reductions`), which ``foma sweep`` also prints.

Executors: ``local`` (:class:`concurrent.futures.ProcessPoolExecutor`, ``spawn`` start method,
one BLAS thread per worker; each worker loads the compiled loop once in its initializer and keeps
it; ``--workers 0`` runs in this process) and ``dask`` (``distributed``; ``--scheduler ADDRESS`` for
an existing cluster, whose workers must have foma installed, else a ``LocalCluster`` on 127.0.0.1).
Both run the same function on the same inputs, so the results are identical.
"""

from __future__ import annotations

import contextlib
import difflib
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from scenarios.apps.progress import Steps
from scenarios.core.parameters import ParameterError, read_yaml_mapping
from scenarios.outputs.reductions import column_values, format_reduction_table, reduction_figure, reduction_table
from scenarios.outputs.runfolder import is_foma_output, write_marker
from scenarios.runtime.metrics import METRIC_NAMES
from scenarios.runtime.schema import field_vocabulary

SWEEP_SCHEMA_VERSION = 1
SWEEP_LIBRARY_DIR = Path(__file__).resolve().parents[1] / "library" / "sweeps"
RESULTS_FILE = "results.parquet"
REDUCTIONS_FILE = "reductions.json"
#: where runs execute (``--executor``)
EXECUTORS = ("local", "dask")
#: project data files hashed into every run id (presets and tables a scenario can name)
_DATA_PACKAGES = ("steering", "vehicle", "firing", "foma_control")
_DATA_SUFFIXES = (".yaml", ".yml", ".csv")
_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")

Scalar = bool | int | float | str


# --------------------------------------------------------------------------------- schema

class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class Linspace(_Strict):
    """Evenly spaced values, both ends included (``numpy.linspace``)."""

    start: float = Field(description="first value")
    stop: float = Field(description="last value")
    num: int = Field(ge=1, le=1_000_000, description="number of values")

    def values(self) -> list[float]:
        return [float(v) for v in np.linspace(self.start, self.stop, self.num)]


class SweepParameter(_Strict):
    """One varied parameter: a dotted path into the scenario and exactly one of values, linspace or low/high."""

    path: str = Field(pattern=r"^[A-Za-z0-9_\-]+(\.[A-Za-z0-9_\-]+)*$",
                      description="dotted path into the scenario as written, e.g. turret.azimuth_deg, "
                                  "firing.events.0.time_s (an integer segment indexes a list)")
    values: list[Scalar] | None = Field(default=None, min_length=1, description="the values (grid or sampled)")
    linspace: Linspace | None = Field(default=None, description="evenly spaced values")
    low: float | None = Field(default=None, description="lower end of a continuous range (lhs, random)")
    high: float | None = Field(default=None, description="upper end of a continuous range (lhs, random)")
    integer: bool = Field(default=False, description="round a continuous range to whole numbers")

    @model_validator(mode="after")
    def _one_kind(self) -> SweepParameter:
        kinds = [self.values is not None, self.linspace is not None, self.low is not None or self.high is not None]
        if sum(kinds) != 1:
            raise ValueError("give exactly one of values, linspace or low/high")
        if kinds[2]:
            if self.low is None or self.high is None:
                raise ValueError("low and high go together")
            if not self.high > self.low:
                raise ValueError("high must be greater than low")
        elif self.integer:
            raise ValueError("integer: only with low/high")
        return self

    @property
    def continuous(self) -> bool:
        return self.low is not None

    def choices(self) -> list[Any]:
        return list(self.values) if self.values is not None else self.linspace.values()


class Sampling(_Strict):
    """How the runs are drawn from the parameters."""

    method: Literal["grid", "lhs", "random"] = Field(
        default="grid", description="grid: every combination; lhs: Latin hypercube; random: uniform points")
    samples: int | None = Field(default=None, ge=1, le=1_000_000, description="runs of lhs and random sampling")
    seed: int | None = Field(default=None, ge=0, le=2**63 - 1, description="seed of lhs and random sampling")

    @model_validator(mode="after")
    def _needs(self) -> Sampling:
        if self.method == "grid" and (self.samples is not None or self.seed is not None):
            raise ValueError("samples and seed are for lhs and random sampling, not grid")
        if self.method != "grid" and (self.samples is None or self.seed is None):
            raise ValueError(f"{self.method} sampling needs samples and seed")
        return self


class TuneParameter(_Strict):
    """One controller parameter tuned by ``foma tune``: a dotted path into the FOMA preset and its bounds."""

    path: str = Field(pattern=r"^[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*$", description="e.g. pid.heading_gain")
    low: float = Field(description="lower bound")
    high: float = Field(description="upper bound")
    initial: float | None = Field(default=None, description="default: the value of the cases' controller preset")
    scale: Literal["log", "linear"] | None = Field(default=None, description="default: log when low > 0")

    @model_validator(mode="after")
    def _bounds(self) -> TuneParameter:
        if not self.high > self.low:
            raise ValueError(f"high must be greater than low (got low {self.low:g}, high {self.high:g})")
        if self.scale == "log" and not self.low > 0:
            raise ValueError("log scale needs low > 0")
        if self.initial is not None and not self.low <= self.initial <= self.high:
            raise ValueError(f"initial {self.initial:g} is outside [low, high] = [{self.low:g}, {self.high:g}]")
        return self


class TuneCost(_Strict):
    """Weights of the ``foma tune`` cost (see :mod:`scenarios.apps.tune`); dimensionless, >= 0."""

    heading: float = Field(default=1.0, ge=0, le=1000, description="w_psi, on peak heading deviation / driver_only's")
    lateral: float = Field(default=1.0, ge=0, le=1000, description="w_y, on lateral deviation / driver_only's")
    yaw_rate: float = Field(default=1.0, ge=0, le=1000,
                            description="w_yr, on peak yaw-rate deviation / driver_only's")
    road_path: float = Field(default=1.0, ge=0, le=1000, description="w_p, on peak road-path error / driver_only's")
    correction: float = Field(default=0.2, ge=0, le=1000, description="w_d, on peak correction / angle limit")
    correction_rate: float = Field(default=0.0, ge=0, le=1000,
                                   description="w_r, on peak correction rate / rate limit")

    @model_validator(mode="after")
    def _weights(self) -> TuneCost:
        if self.heading == 0 and self.lateral == 0 and self.yaw_rate == 0 and self.road_path == 0:
            raise ValueError("heading, lateral, yaw_rate and road_path weights are all 0: nothing to reject")
        return self


class TuneSection(_Strict):
    """What ``foma tune`` tunes over the sweep's runs (its cases); command-line flags override it."""

    variant: str | None = Field(default=None, description="the variant whose controller is tuned, e.g. foma_pid")
    parameters: list[TuneParameter] | None = Field(default=None, min_length=1,
                                                   description="default: the variant design's knobs, x/4 to 4x")
    cost: TuneCost = Field(default_factory=TuneCost, description="weights of the cost")
    method: Literal["nelder-mead", "powell", "differential-evolution"] = Field(
        default="nelder-mead", description="scipy.optimize method")
    maxiter: int = Field(default=30, ge=1, le=100_000, description="optimiser iterations")
    max_evaluations: int = Field(default=40, ge=1, le=1_000_000, description="cost evaluations (each: every case)")
    seed: int = Field(default=0, ge=0, le=2**32 - 1, description="seed of differential-evolution")

    @field_validator("parameters")
    @classmethod
    def _unique(cls, v: list[TuneParameter] | None) -> list[TuneParameter] | None:
        paths = [p.path for p in v or []]
        dup = sorted({p for p in paths if paths.count(p) > 1})
        if dup:
            raise ValueError(f"duplicate path(s) {dup}")
        return v


class Sweep(_Strict):
    """A sweep file, as written in YAML."""

    schema_version: int = Field(description=f"sweep file format; this foma reads {SWEEP_SCHEMA_VERSION}",
                                json_schema_extra={"const": SWEEP_SCHEMA_VERSION})
    name: str = Field(pattern=r"^[A-Za-z0-9_\-]+$", description="sweep name (default output folder out/NAME)")
    description: str = Field(default="", description="free text; foma list shows its first line")
    base: str = Field(description="scenario file, relative to the sweep file, or a bundled scenario's name")
    overrides: dict[str, Any] = Field(default_factory=dict, description="dotted path -> value, every run")
    parameters: list[SweepParameter] = Field(min_length=1, description="the varied parameters")
    sampling: Sampling = Field(default_factory=Sampling, description="how the runs are drawn")
    max_runs: int = Field(default=100_000, ge=1, le=10_000_000, description="refuse plans larger than this")
    tune: TuneSection | None = Field(default=None, description="read by foma tune only")

    @field_validator("schema_version")
    @classmethod
    def _version(cls, v: int) -> int:
        if v != SWEEP_SCHEMA_VERSION:
            raise ValueError(f"unsupported sweep schema version {v} (this foma reads {SWEEP_SCHEMA_VERSION})")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Sweep:
        paths = [p.path for p in self.parameters]
        dup = sorted({p for p in paths if paths.count(p) > 1})
        if dup:
            raise ValueError(f"parameters: duplicate path(s) {dup}")
        if self.sampling.method == "grid":
            for i, p in enumerate(self.parameters):
                if p.continuous:
                    raise ValueError(f"parameters.{i}: grid sampling needs values or linspace (low/high are "
                                     f"for lhs and random)")
        for p in paths:
            if p == "variants" or p.startswith("variants."):
                raise ValueError("parameters: the variants cannot vary within a sweep (one table layout)")
        return self


def _sweep_vocabulary() -> list[str]:
    return sorted(field_vocabulary(Sweep, set()))


def format_sweep_error(err: ValidationError) -> str:
    first = err.errors()[0]
    loc = [str(p) for p in first["loc"]]
    path = ".".join(loc) or "(top level)"
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        close = difflib.get_close_matches(loc[-1], _sweep_vocabulary(), n=1) if loc else []
        msg = "unknown key" + (f" (did you mean {close[0]!r}?)" if close else "")
    elif first["type"] == "missing":
        msg = "required field missing"
    text = f"{path}: {msg}"
    if first["type"] not in ("missing", "extra_forbidden") and "input" in first:
        shown = repr(first["input"])
        if len(shown) <= 40 and not isinstance(first["input"], dict):
            text += f" (got {shown})"
    return " ".join(text.split())


# ------------------------------------------------------------------------- dotted paths

def set_path(data: dict, path: str, value: Any, where: str) -> None:
    """Set ``data[a][b]...= value`` for ``path = "a.b..."`` (integer segments index lists). Below an
    ``overrides`` mapping the rest of the path is one dotted key: ``vehicle.overrides.tyre.cornering_stiffness_scale``
    sets the key ``tyre.cornering_stiffness_scale`` of ``vehicle.overrides``."""
    parts = path.split(".")
    node: Any = data
    for i, key in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, dict) and key.endswith("overrides") and not last:
            if not isinstance(node.get(key), dict):
                node[key] = {}
            node[key][".".join(parts[i + 1:])] = value
            return
        here = ".".join(parts[: i + 1])
        if isinstance(node, list):
            if not key.isdigit():
                raise ParameterError(f"{where}: {path}: {here[: -len(key) - 1] or key} is a list, "
                                     f"{key!r} is not an index")
            idx = int(key)
            if idx >= len(node):
                raise ParameterError(f"{where}: {path}: index {idx} out of range (the list has {len(node)} item(s))")
            if last:
                node[idx] = value
            else:
                node = node[idx]
        elif isinstance(node, dict):
            if last:
                node[key] = value
            else:
                if key not in node or node[key] is None:
                    node[key] = {}
                node = node[key]
        else:
            raise ParameterError(f"{where}: {path}: {'.'.join(parts[:i])} is a value, not a section")


# --------------------------------------------------------------------------------- plan

@dataclass(frozen=True)
class RunSpec:
    index: int
    run_id: str
    inputs: dict[str, Any]
    scenario: dict[str, Any]  # validated scenario, JSON-able (model_dump)


@dataclass(frozen=True)
class Plan:
    sweep: Sweep
    sweep_path: Path
    base_path: Path
    runs: tuple[RunSpec, ...]
    variants: tuple[str, ...]

    @property
    def parameter_paths(self) -> tuple[str, ...]:
        return tuple(p.path for p in self.sweep.parameters)


def load_sweep(path: str | Path) -> tuple[Sweep, Path]:
    p = Path(path)
    if not p.is_file() and p.suffix == "" and p.parent == Path(".") and (SWEEP_LIBRARY_DIR / f"{p}.yaml").is_file():
        p = SWEEP_LIBRARY_DIR / f"{p}.yaml"
    if not p.is_file():
        raise ParameterError(f"{path}: no such file")
    data = read_yaml_mapping(p)
    try:
        return Sweep.model_validate(data), p.resolve()
    except ValidationError as err:
        raise ParameterError(f"{p}: {format_sweep_error(err)}") from None


def _base_path(sweep: Sweep, sweep_path: Path) -> Path:
    from scenarios.runtime.schema import scenario_path

    rel = sweep_path.parent / sweep.base
    if rel.is_file():
        return rel.resolve()
    try:
        return scenario_path(sweep.base).resolve()
    except ParameterError:
        raise ParameterError(f"{sweep_path}: base: no scenario file {sweep.base!r} (relative to the sweep file) "
                             f"and no bundled scenario of that name") from None


def sample_points(sweep: Sweep) -> list[tuple[Any, ...]]:
    """The parameter values of every run, in run order (reproducible from the seed)."""
    params = sweep.parameters
    s = sweep.sampling
    if s.method == "grid":
        sizes = [len(p.choices()) for p in params]
        if math.prod(sizes) > sweep.max_runs:
            raise ParameterError(f"the grid has {math.prod(sizes)} runs, more than max_runs {sweep.max_runs}")
        return list(itertools.product(*(p.choices() for p in params)))
    if s.samples > sweep.max_runs:
        raise ParameterError(f"sampling.samples {s.samples} is more than max_runs {sweep.max_runs}")
    if s.method == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(params), seed=np.random.default_rng(s.seed)).random(s.samples)
    else:
        u = np.random.default_rng(s.seed).random((s.samples, len(params)))
    points = []
    for row in u:
        point = []
        for p, x in zip(params, row, strict=False):
            if p.continuous:
                v = p.low + float(x) * (p.high - p.low)
                point.append(int(min(round(v), math.floor(p.high))) if p.integer else float(v))
            else:
                ch = p.choices()
                point.append(ch[min(int(x * len(ch)), len(ch) - 1)])
        points.append(tuple(point))
    return points


_DATA_DIGEST: str | None = None


def data_digest() -> str:
    """SHA-256 over every preset/table file of the packages a scenario names presets from."""
    global _DATA_DIGEST
    if _DATA_DIGEST is None:
        root = Path(__file__).resolve().parents[2]
        h = hashlib.sha256()
        for pkg in _DATA_PACKAGES:
            for f in sorted((root / pkg).rglob("*")):
                if f.suffix in _DATA_SUFFIXES and f.is_file() and "__pycache__" not in f.parts:
                    h.update(str(f.relative_to(root)).encode())
                    h.update(f.read_bytes())
        _DATA_DIGEST = h.hexdigest()
    return _DATA_DIGEST


def _named_files(scenario: dict[str, Any], base_path: Path) -> list[Path]:
    """Files outside the project's data that the scenario names: recoil table, driver/FOMA preset files."""
    from foma_control.params import preset_file

    out = []
    table = (scenario.get("firing") or {}).get("table_file")
    if table:
        out.append(Path(table) if Path(table).is_absolute() else base_path.parent / table)
    for section in ("driver", "controllers"):
        file = preset_file(str((scenario.get(section) or {}).get("preset", "")), base_path.parent)
        if file is not None:
            out.append(file)
    return out


def run_id_of(scenario: dict[str, Any], base_path: Path) -> str:
    h = hashlib.sha256()
    h.update(json.dumps(scenario, sort_keys=True, separators=(",", ":")).encode())
    for path in _named_files(scenario, base_path):
        if path.is_file():
            h.update(path.read_bytes())
    h.update(data_digest().encode())
    return h.hexdigest()[:20]


def _describe(paths: Iterable[str], values: Iterable[Any]) -> str:
    return ", ".join(f"{p}={v!r}" for p, v in zip(paths, values, strict=False))


def expand(sweep: Sweep, sweep_path: Path) -> Plan:
    """Every run of the sweep, each validated as a scenario (the first failure is a one-line error)."""
    from scenarios.runtime.schema import DEFAULT_VARIANTS, parse_scenario

    base_path = _base_path(sweep, sweep_path)
    base = read_yaml_mapping(base_path)
    for key, value in sweep.overrides.items():
        set_path(base, key, value, f"{sweep_path}: overrides")
    paths = [p.path for p in sweep.parameters]
    runs = []
    seen: dict[str, int] = {}
    variants: tuple[str, ...] | None = None
    for index, point in enumerate(sample_points(sweep)):
        data = json.loads(json.dumps(base))
        for i, (path, value) in enumerate(zip(paths, point, strict=False)):
            set_path(data, path, value, f"{sweep_path}: parameters.{i}.path")
        try:
            sc = parse_scenario(data, base_path.name)
        except ParameterError as exc:
            raise ParameterError(f"{sweep_path}: run {index} ({_describe(paths, point)}): {exc}") from None
        dumped = sc.model_dump(mode="json")
        rid = run_id_of(dumped, base_path)
        if rid in seen:
            continue  # a repeated point (e.g. integer rounding): one run
        seen[rid] = index
        names = tuple(v if isinstance(v, str) else v["name"] for v in dumped["variants"]) or DEFAULT_VARIANTS
        variants = names if variants is None else variants
        runs.append(RunSpec(index=len(runs), run_id=rid, inputs=dict(zip(paths, point, strict=False)), scenario=dumped))
    return Plan(sweep=sweep, sweep_path=sweep_path, base_path=base_path, runs=tuple(runs), variants=variants or ())


def load_plan(path: str | Path) -> Plan:
    sweep, p = load_sweep(path)
    return expand(sweep, p)


# ------------------------------------------------------------------------------ one run

def _task(plan: Plan, spec: RunSpec) -> dict[str, Any]:
    return {"run_id": spec.run_id, "index": spec.index, "scenario": spec.scenario, "source": str(plan.base_path)}


def run_task(task: dict[str, Any]) -> dict[str, Any]:
    """Run every variant of one sweep run (picklable; the same function for every executor)."""
    from scenarios.apps.run import run_resolved
    from scenarios.runtime.resolve import resolve
    from scenarios.runtime.schema import parse_scenario

    t0 = time.perf_counter()
    out: dict[str, Any] = {"run_id": task["run_id"], "index": task["index"], "error": None, "metrics": {}}
    try:
        sc = parse_scenario(task["scenario"], task["source"])
        res = resolve(sc, Path(task["source"]))
        run = run_resolved(res)
    except ParameterError as exc:  # a run that cannot be built: recorded, not fatal for the sweep
        out["error"] = str(exc)
    except Exception as exc:  # noqa: BLE001 - one failing case (numerics) must not end a long sweep
        out["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    else:
        within = run.checks.get("corrections_within_limits", {})
        for v in run.variants:
            for key in METRIC_NAMES:
                out["metrics"][f"{v.name}.{key}"] = v.metrics.get(key)
            out["metrics"][f"{v.name}.wall_time_s"] = v.wall_time_s
            out["metrics"][f"{v.name}.corrections_within_limits"] = bool(within.get(v.name, False))
    out["wall_time_s"] = time.perf_counter() - t0
    return out


def _single_thread_env() -> dict[str, str]:
    return {k: "1" for k in _THREAD_VARIABLES}


def _worker_init(warm_task: dict[str, Any] | None) -> None:
    """Worker start: one BLAS thread, then load the compiled loop once (kept for every later run)."""
    for k, v in _single_thread_env().items():
        os.environ.setdefault(k, v)
    if warm_task is None:
        return
    from scenarios.runtime.compose import build_closed_loop, compile_loop
    from scenarios.runtime.resolve import resolve
    from scenarios.runtime.schema import parse_scenario

    try:
        res = resolve(parse_scenario(warm_task["scenario"], warm_task["source"]), Path(warm_task["source"]))
        closed = build_closed_loop(res, res.variants[0], {})
        compile_loop(closed)
    except ParameterError:
        pass  # the run itself reports it


# ----------------------------------------------------------------------------- executors

@contextlib.contextmanager
def _env(values: dict[str, str]):
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _iter_inline(tasks: list[dict[str, Any]]) -> Iterator[dict[str, Any]]:
    for t in tasks:
        yield run_task(t)


@contextlib.contextmanager
def local_pool(workers: int, warm_task: dict[str, Any] | None):
    """A ``spawn`` process pool of ``workers`` whose workers run one BLAS thread and load the compiled
    loop once (:func:`_worker_init`). The thread variables stay set in this process while the pool
    lives, because the pool starts its workers when tasks are submitted."""
    from concurrent.futures import ProcessPoolExecutor

    with _env(_single_thread_env()):
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_worker_init, initargs=(warm_task,))
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _iter_local(tasks: list[dict[str, Any]], workers: int) -> Iterator[dict[str, Any]]:
    from concurrent.futures import as_completed

    with local_pool(workers, tasks[0]) as pool:
        futures = [pool.submit(run_task, t) for t in tasks]
        for f in as_completed(futures):
            yield f.result()


def check_executor(executor: str, scheduler: str | None) -> None:
    """Refuse an unknown ``--executor`` or a ``--scheduler`` without Dask (one line naming the flag)."""
    if executor not in EXECUTORS:
        raise ParameterError(f"--executor: {executor!r} is not one of {', '.join(EXECUTORS)}")
    if scheduler and executor != "dask":
        raise ParameterError("--scheduler: only with --executor dask")


def executor_label(executor: str, scheduler: str | None) -> str:
    """Where the runs go, for the start-up line: ``local`` or ``dask (ADDRESS | LocalCluster ...)``."""
    return f"dask ({scheduler or 'LocalCluster on 127.0.0.1'})" if executor == "dask" else "local"


@contextlib.contextmanager
def dask_client(workers: int, scheduler: str | None, warm_task: dict[str, Any] | None):
    """A ``distributed.Client`` on the cluster at ``scheduler``, else on a ``LocalCluster`` of
    ``max(workers, 1)`` one-thread worker processes on 127.0.0.1; every worker runs
    :func:`_worker_init` before it gets a task. Closed (with its LocalCluster) on exit. A missing
    package or an unreachable or malformed scheduler address is a :class:`ParameterError`."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("--executor dask: the 'distributed' package is not installed "
                             "(pip install dask distributed)") from None
    cluster = None
    with _env(_single_thread_env()):
        if scheduler:
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise ParameterError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        else:
            cluster = LocalCluster(n_workers=max(workers, 1), threads_per_worker=1, host="127.0.0.1",
                                   dashboard_address=None, processes=True)
            client = Client(cluster)
    try:
        client.run(_worker_init, warm_task)
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _iter_dask(client, tasks: list[dict[str, Any]]) -> Iterator[dict[str, Any]]:
    from distributed import as_completed

    futures = client.map(run_task, tasks, pure=False)
    try:
        for f in as_completed(futures):
            yield f.result()
    finally:
        client.cancel(futures)


# ------------------------------------------------------------------------------- table

def _source_digest() -> str:
    from scenarios.core.jit import source_digest

    return source_digest()


def _column_type(values: list[Any]):
    import pyarrow as pa

    if all(isinstance(v, bool) for v in values):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pa.int64()
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return pa.float64()
    return pa.string()


def table_schema(plan: Plan):
    import pyarrow as pa

    fields = [pa.field("run_id", pa.string(), nullable=False), pa.field("run_index", pa.int64(), nullable=False)]
    for path in plan.parameter_paths:
        fields.append(pa.field(path, _column_type([r.inputs[path] for r in plan.runs])))
    fields += [pa.field("error", pa.string()), pa.field("wall_time_s", pa.float64()),
               pa.field("source_digest", pa.string())]
    for v in plan.variants:
        for key in METRIC_NAMES + ("wall_time_s",):
            fields.append(pa.field(f"{v}.{key}", pa.float64()))
        fields.append(pa.field(f"{v}.corrections_within_limits", pa.bool_()))
    meta = {"foma_sweep": json.dumps({"name": plan.sweep.name, "sweep_file": str(plan.sweep_path),
                                      "base": str(plan.base_path), "runs": len(plan.runs),
                                      "variants": list(plan.variants),
                                      "parameters": list(plan.parameter_paths),
                                      "sweep": plan.sweep.model_dump(mode="json")})}
    return pa.schema(fields, metadata=meta)


def _row(plan_runs: dict[str, RunSpec], result: dict[str, Any], digest: str) -> dict[str, Any]:
    spec = plan_runs[result["run_id"]]
    row = {"run_id": spec.run_id, "run_index": spec.index, **spec.inputs, "error": result["error"],
           "wall_time_s": result["wall_time_s"], "source_digest": digest}
    row.update(result["metrics"])
    return row


def _coerce(value: Any, typ) -> Any:
    import pyarrow as pa

    if value is None:
        return None
    if typ == pa.string() and not isinstance(value, str):
        return json.dumps(value)
    if typ == pa.float64():
        return float(value)
    return value


def write_table(path: Path, rows: list[dict[str, Any]], schema) -> None:
    """All ``rows`` (sorted by run index) to ``path`` atomically (temporary file, fsync, rename)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = sorted(rows, key=lambda r: r["run_index"])
    cols = {f.name: pa.array([_coerce(r.get(f.name), f.type) for r in rows], type=f.type) for f in schema}
    table = pa.Table.from_pydict(cols, schema=schema)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def read_rows(path: Path) -> list[dict[str, Any]]:
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


# ------------------------------------------------------------------------------ progress

class Progress(Steps):
    """The sweep's bar on stderr (:class:`scenarios.apps.progress.Steps`): runs done of the total, those of
    an earlier, resumed sweep counted from the start, failures in the bar's note."""

    def __init__(self, total: int, done: int, stream=None) -> None:
        super().__init__(total, "foma sweep", unit="run", initial=done, stream=stream)
        self.failed = 0

    def update(self, failed: bool = False) -> None:
        self.failed += int(failed)
        if failed:
            self.note(f"{self.failed} failed")
        self.advance()


# ----------------------------------------------------------------------------- the sweep

@dataclass
class SweepOutcome:
    out_dir: Path
    total: int
    computed: int
    skipped: int
    failed: int
    wall_time_s: float
    figures: list[Path]
    reductions: dict[str, Any]  # scenarios.outputs.reductions.reduction_table of the finished runs

    @property
    def runs_per_s(self) -> float:
        return self.computed / self.wall_time_s if self.wall_time_s > 0 else float("nan")


def _check_sweep_folder(out: Path) -> None:
    """The sweep's folder: new, empty, or one foma wrote (a sweep resumes there); checked before any run."""
    from scenarios.outputs.files import check_output_location

    check_output_location(out)


def _existing(path: Path, plan: Plan) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    try:
        rows = read_rows(path)
    except Exception as exc:  # noqa: BLE001 - a foreign or damaged file: refuse loudly
        raise ParameterError(f"{path}: cannot read the existing results ({type(exc).__name__}); "
                             f"use another --out") from None
    ids = {r.run_id for r in plan.runs}
    foreign = [r for r in rows if r.get("run_id") not in ids]
    if foreign:
        raise ParameterError(f"{path}: holds {len(foreign)} run(s) that are not in this sweep (another sweep, or "
                             f"changed inputs or presets); use another --out")
    return rows


@dataclass(eq=False)
class _Table:
    """The results table being filled: ``rows`` so far, rewritten at ``path`` every ``chunk`` new rows or
    ``seconds`` [s] (:meth:`maybe_flush`) and once more at the end (:meth:`flush_pending`)."""

    path: Path
    schema: Any
    rows: list[dict[str, Any]]
    chunk: int
    seconds: float
    pending: int = 0
    last_flush: float = field(default_factory=time.perf_counter)

    def add(self, row: dict[str, Any]) -> None:
        self.rows.append(row)
        self.pending += 1

    def maybe_flush(self) -> None:
        if self.pending >= self.chunk or time.perf_counter() - self.last_flush >= self.seconds:
            write_table(self.path, self.rows, self.schema)
            self.pending, self.last_flush = 0, time.perf_counter()

    def flush_pending(self) -> None:
        if self.pending:
            write_table(self.path, self.rows, self.schema)


def _results(client, todo: list[dict[str, Any]], workers: int) -> Iterator[dict[str, Any]]:
    """The runs' results as they finish: on the Dask client, in this process (``workers`` 0) or a local pool."""
    if client is not None:
        return _iter_dask(client, todo)
    if workers == 0:
        return _iter_inline(todo)
    return _iter_local(todo, workers)


def _consume(results: Iterator[dict[str, Any]], table: _Table, by_id: dict[str, RunSpec], digest: str,
             progress: Progress, on_result: Callable[[dict[str, Any]], None] | None) -> tuple[int, int]:
    """Each result into the table and the progress bar, then ``on_result``; returns (computed, failed).

    ``results`` is closed afterwards, errors included (a pool's workers stop).
    """
    computed = failed = 0
    try:
        for result in results:
            table.add(_row(by_id, result, digest))
            computed += 1
            failed += result["error"] is not None
            progress.update(result["error"] is not None)
            table.maybe_flush()
            if on_result is not None:
                on_result(result)
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            close()
    return computed, failed


def run_sweep(plan: Plan, out_dir: str | Path, *, workers: int | None = None, executor: str = "local",
              scheduler: str | None = None, chunk_rows: int | None = None, chunk_seconds: float = 10.0,
              figures: bool = True, progress_stream=None,
              on_result: Callable[[dict[str, Any]], None] | None = None,
              on_start: Callable[[], None] | None = None) -> SweepOutcome:
    """Run the plan's missing runs into ``out_dir/results.parquet`` (see the module docstring).

    ``on_start`` is called once the executor is connected, before anything is written (``foma sweep``
    prints its start-up line there, so a bad scheduler is a one-line error); ``on_result`` with each
    finished run's result after it is buffered (tests use it to interrupt a sweep at a chosen point).
    """
    check_executor(executor, scheduler)
    if workers is None:
        workers = os.cpu_count() or 1
    if workers < 0:
        raise ParameterError("--workers: must be 0 (in this process) or more")
    out = Path(out_dir)
    _check_sweep_folder(out)
    table_path = out / RESULTS_FILE
    schema = table_schema(plan)
    rows = _existing(table_path, plan)
    done = {r["run_id"] for r in rows}
    todo = [_task(plan, r) for r in plan.runs if r.run_id not in done]
    # connect before anything is written: an unreachable scheduler leaves no output behind
    dask = todo and executor == "dask"
    with dask_client(workers, scheduler, todo[0]) if dask else contextlib.nullcontext() as client:
        if on_start is not None:
            on_start()
        out.mkdir(parents=True, exist_ok=True)
        if not is_foma_output(out):
            write_marker(out, "foma sweep")
        by_id = {r.run_id: r for r in plan.runs}
        digest = _source_digest()
        chunk = chunk_rows or max(8, 4 * max(workers, 1))
        progress = Progress(len(plan.runs), len(done), progress_stream)
        t0 = time.perf_counter()
        computed = failed = 0
        table = _Table(table_path, schema, rows, chunk, chunk_seconds)
        if not table_path.exists():
            write_table(table_path, rows, schema)  # an empty, valid table from the start
        try:
            if todo:
                results = _results(client, todo, workers)
                computed, failed = _consume(results, table, by_id, digest, progress, on_result)
        finally:
            table.flush_pending()
            progress.close()
    wall = time.perf_counter() - t0
    reductions = reduction_table(rows, list(plan.variants))
    figs = write_figures(plan, rows, out / "figures", reductions) if figures and rows else []
    return SweepOutcome(out, len(plan.runs), computed, len(done), failed, wall, figs, reductions)


# ------------------------------------------------------------------------------- figures

_AZIMUTH_SUFFIXES = ("azimuth_deg", "bearing_deg")


def _heading_polar(plt, ok: list[dict[str, Any]], p: str, variants: list[str], others: bool):
    """Polar figure: peak heading deviation [deg] over azimuth parameter ``p`` per variant, the worst over the
    other parameters (``others``: there are some, said in the title)."""
    from scenarios.outputs.runfolder import variant_colour_mpl

    az = column_values(ok, p)
    order = np.unique(az)
    fig = plt.figure(figsize=(6.4, 6.4))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    for v in variants:
        val = np.degrees(column_values(ok, f"{v}.peak_heading_dev_rad"))
        worst = np.array([np.nanmax(val[az == a]) for a in order])
        th = np.radians(np.append(order, order[0]))
        ax.plot(th, np.append(worst, worst[0]), marker="o", ms=3, label=v,
                color=variant_colour_mpl(v, variants))
    ax.set_title(f"peak heading deviation (deg) over {p}" + ("\n(worst over the other parameters)"
                                                           if others else ""), fontsize=10)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.12, -0.12), fontsize=8)
    fig.tight_layout()
    return fig


#: the lateral panel of ``metrics_over_*``: the shot-induced peak road-path error (the primary lateral
#: metric), or where no run has a road path (open-loop manoeuvres) the deviation from the intended motion
_LATERAL_PANELS = (("shot_peak_path_error_m", "shot-induced peak road-path error (m)"),
                   ("lateral_dev_at_end_m", "lateral deviation from the intended motion at the end (m)"))


def _metrics_over(plt, ok: list[dict[str, Any]], p: str, variants: list[str]):
    """Peak heading deviation [deg] and the lateral metric of :data:`_LATERAL_PANELS` [m] over parameter
    ``p``, per variant."""
    from scenarios.outputs.runfolder import variant_colour_mpl

    x = column_values(ok, p)
    lateral = next((panel for panel in _LATERAL_PANELS
                    if any(np.isfinite(column_values(ok, f"{v}.{panel[0]}")).any() for v in variants)),
                   _LATERAL_PANELS[-1])
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (key, scale, label) in zip(axes, (
            ("peak_heading_dev_rad", 180 / math.pi, "peak heading deviation (deg)"),
            (lateral[0], 1.0, lateral[1])), strict=True):
        for v in variants:
            ax.plot(x, column_values(ok, f"{v}.{key}") * scale, "o", ms=4, alpha=0.7, label=v,
                    color=variant_colour_mpl(v, variants))
        ax.set_xlabel(p)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"metrics over {p}", fontsize=10)
    fig.tight_layout()
    return fig


def write_figures(plan: Plan, rows: list[dict[str, Any]], fig_dir: Path, reductions: dict[str, Any]) -> list[Path]:
    """Summary figures (matplotlib Agg), rewritten as one folder atomically.

    - ``heading_dev_polar.png``: peak heading deviation (deg) over turret azimuth, one curve per
      variant (driver_only = FOMA off), the worst case over the other parameters;
    - ``metrics_over_<path>.png``: peak heading deviation and the shot-induced peak road-path error (the
      lateral deviation at the end where no run has a road path) over every other numeric parameter, one
      marker set per variant.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from scenarios.outputs.runfolder import atomic_output

    ok = [r for r in rows if r.get("error") is None]
    if not ok:
        return []
    variants = list(plan.variants)
    numeric = [p for p in plan.parameter_paths
               if all(isinstance(r.inputs[p], (int, float)) and not isinstance(r.inputs[p], bool) for r in plan.runs)]
    names: list[str] = []
    with atomic_output(fig_dir, directory=True) as tmp:
        for p in numeric:
            if p.endswith(_AZIMUTH_SUFFIXES):
                fig = _heading_polar(plt, ok, p, variants, len(plan.parameter_paths) > 1)
                name = "heading_dev_polar.png" if "heading_dev_polar.png" not in names else f"heading_dev_polar_{p}.png"
            else:
                fig = _metrics_over(plt, ok, p, variants)
                name = f"metrics_over_{p}.png"
            fig.savefig(tmp / name, dpi=110)
            plt.close(fig)
            names.append(name)
        fig = reduction_figure(plt, ok, variants, reductions)
        if fig is not None:
            fig.savefig(tmp / "reductions.png", dpi=110)
            plt.close(fig)
            names.append("reductions.png")
    return [fig_dir / n for n in names]


def write_reductions(table: dict[str, Any], out_dir: Path) -> list[str]:
    """``out_dir/reductions.json`` (``table``: :attr:`SweepOutcome.reductions`) and its console lines."""
    from scenarios.outputs.runfolder import atomic_output

    if not table["metrics"]:
        return []
    with atomic_output(out_dir / REDUCTIONS_FILE) as tmp:
        tmp.write_text(json.dumps(table, indent=2) + "\n")
    return format_reduction_table(table)


# ------------------------------------------------------------------------------ command

def check_every_run(plan: Plan, build: bool = False, progress: Steps | None = None) -> None:
    """Resolve every run of the plan (presets, overrides, timing, memory) before any starts: the first bad
    one is a one-line :class:`ParameterError` naming the sweep file, the run and its inputs.

    ``build``: also build every variant's closed loop of every run (``foma check``); ``progress``: a bar
    over the runs, the current one named (no line per run: a sweep may have thousands).
    """
    from scenarios.runtime.compose import build_closed_loop
    from scenarios.runtime.resolve import naming_file, resolve
    from scenarios.runtime.schema import parse_scenario

    for spec in plan.runs:
        inputs = _describe(spec.inputs, spec.inputs.values())
        if progress is not None:
            progress.note(f"run {spec.index} ({inputs})")
        try:
            res = resolve(parse_scenario(spec.scenario, str(plan.base_path)), plan.base_path)
            if build:
                cache: dict = {}
                with naming_file(plan.base_path):
                    for variant in res.variants:
                        build_closed_loop(res, variant, cache)
        except ParameterError as exc:
            raise ParameterError(f"{plan.sweep_path}: run {spec.index} ({inputs}): {exc}") from None
        if progress is not None:
            progress.advance()
    if progress is not None:
        progress.note("")


def cmd_check_sweep(sweep_file: str) -> int:
    """``foma check SWEEP``: every run of the sweep validated, resolved and its closed loops built."""
    plan = load_plan(sweep_file)
    if not plan.runs:
        raise ParameterError(f"{sweep_file}: the sweep has no runs")
    with Steps(len(plan.runs), f"foma check {plan.sweep.name}", unit="run") as progress:
        check_every_run(plan, build=True, progress=progress)
    tune = "" if plan.sweep.tune is None else ", a tune section"
    print(f"{plan.sweep_path}: ok ({len(plan.runs)} run(s) of {plan.base_path.name} x {len(plan.variants)} "
          f"variant(s), {plan.sweep.sampling.method} sampling{tune})")
    return 0


def list_sweeps() -> list[tuple[str, Path, str]]:
    """(name, file, first line of the description) of every bundled sweep."""
    out = []
    for p in sorted(SWEEP_LIBRARY_DIR.glob("*.yaml")):
        try:
            sweep, _ = load_sweep(p)
            desc = sweep.description.strip().splitlines()[0] if sweep.description.strip() else ""
        except ParameterError as exc:
            desc = f"INVALID: {exc}"
        out.append((p.stem, p, desc))
    return out


def default_out(plan: Plan) -> Path:
    """``foma sweep``'s folder without ``--out``: ``out/<sweep name>``."""
    return Path("out") / plan.sweep.name


def cmd_sweep(sweep_file: str, out: str | None, workers: int | None, executor: str, scheduler: str | None) -> int:
    plan = load_plan(sweep_file)
    if not plan.runs:
        raise ParameterError(f"{sweep_file}: the sweep has no runs")
    out = str(default_out(plan)) if out is None else out
    _check_sweep_folder(Path(out))
    # every run resolved here, so preset, timing and memory errors are one line before anything is written
    with Steps(len(plan.runs), "foma sweep: resolving", unit="run") as progress:
        check_every_run(plan, progress=progress)
    where = executor_label(executor, scheduler)
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    line = (f"{plan.sweep.name}: {len(plan.runs)} run(s) of {plan.base_path.name} x {len(plan.variants)} variant(s), "
            f"{plan.sweep.sampling.method} sampling, executor {where}, {n_workers} worker(s)")
    outcome = run_sweep(plan, out, workers=workers, executor=executor, scheduler=scheduler,
                        on_start=lambda: print(line, file=sys.stderr))
    print(f"{outcome.computed} run(s) computed, {outcome.skipped} already in the table, {outcome.failed} failed; "
          f"{outcome.wall_time_s:.1f} s ({outcome.runs_per_s:.2f} runs/s)")
    for line in write_reductions(outcome.reductions, outcome.out_dir):
        print(line)
    print(f"wrote {outcome.out_dir / RESULTS_FILE}" + (f" and {len(outcome.figures)} figure(s) in "
                                                        f"{outcome.out_dir / 'figures'}" if outcome.figures else ""))
    if outcome.failed:
        rows = read_rows(outcome.out_dir / RESULTS_FILE)
        first_err = next(r for r in rows if r["error"] is not None)
        print(f"foma sweep: {outcome.failed} run(s) failed; first (run {first_err['run_index']}): "
              f"{first_err['error']}", file=sys.stderr)
        return 1
    return 0
