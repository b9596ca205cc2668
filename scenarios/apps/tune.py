"""``foma tune SWEEP.yaml --out PRESET.yaml``: tune a FOMA controller's design knobs over a sweep's cases.

**Cases** are the runs of the sweep file (:func:`scenarios.apps.sweep.expand`: base scenario, overrides,
grid or sampled parameters). Each case runs two variants only: ``driver_only``, once, as the
baseline, and the tuned variant (``--variant`` or ``tune.variant``: a built-in variant or one the
base scenario defines) at every candidate, the candidate applied as ``controllers.overrides``.
Every case must use the same controller preset and overrides (one preset comes out).

**Parameters** (``tune.parameters``): dotted paths into the FOMA preset (the keys of
``controllers.overrides``, e.g. ``pid.heading_gain``) with ``low``/``high`` bounds, ``initial``
(default: the cases' value) and ``scale`` (default ``log`` when ``low > 0``, else ``linear``). Only
the variant's design knobs can be tuned: ``pid.*`` for PID feedback, ``lqr.*`` (the Bryson maxima)
for LQR (``lqr_feedback_only.*`` for the feedback-only LQR on the SIL actuator), ``feedforward.*`` for a
feedforward variant, ``preview.*`` for the receding-horizon FOMA
(default: its yaw-rate and heading scales and its correction-step scale); not the limits, period or actuator model (they
are requirements and plant facts), nor ``feedforward.lead_s`` (announced by fire control; it also
starts the metrics window). Without a list (:data:`DEFAULT_KNOBS`): every PID gain whose value is
> 0; the LQR maxima of yaw rate, heading and lateral offset; the feedforward scales of yaw rate,
heading and lateral offset (for a feedforward variant only these; its feedback's knobs can be
listed); each from a quarter to four times its value, log scale. The LQR correction maximum and the
feedforward correction scales stay: only the ratios of the weights change those designs. Command-line
flags replace the section's values; a ``--variant`` other than ``tune.variant`` also drops the
section's parameters (they are the knobs of its variant) for the other variant's defaults.

**Cost** (dimensionless, lower is better), the mean over the N cases c::

    J = (1/N) sum_c  w_psi psi_c/psi0_c + w_y y_c/y0_c + w_yr q_c/q0_c + w_p p_c/p0_c
                     + w_d d_c/d_lim + w_r r_c/r_lim

``psi`` peak heading deviation (rad), ``y`` peak lateral deviation (m), ``q`` peak yaw-rate deviation
(rad/s) and ``p`` peak road-path error (m) of the tuned variant over the metrics window
(:mod:`scenarios.runtime.metrics`), each divided by the same metric of ``driver_only`` in the same case
(1 = as bad as no FOMA); ``d`` peak correction (rad) and ``r`` peak correction rate (rad/s), divided by
the preset's correction limits (0..1): the penalty on correction effort. Weights ``tune.cost``:
heading 1, lateral 1, yaw_rate 1 and road_path 1 (a design that trades the first yaw-rate peak or the
distance from the road for heading is seen), correction 0.2 (a correction that uses the whole
authority costs as much as a fifth of the uncontrolled heading deviation), correction_rate 0 (after
a shot the correction usually runs into its rate limit, so the peak rate says little; the term is
there for cases where it does not). A case whose run fails (the numerics of an unstable loop) costs
:data:`FAILED_CASE_COST`.

**Optimiser** (scipy.optimize), in coordinates that map each parameter's bounds to [0, 1] on its
scale: ``nelder-mead`` (default; bounded, initial simplex 0.15 from the start along each axis),
``powell`` (bounded) or ``differential-evolution`` (seeded; population 4 per parameter, the start in
it, no polish). Budget: ``maxiter`` (scipy's iterations / generations) and ``max_evaluations`` of J;
the first evaluation is the start, candidates are rounded to :data:`SIGNIFICANT_DIGITS` significant
digits (the values written) and a repeated candidate is looked up, not re-run; the result is the
best candidate evaluated, so J(tuned) <= J(start). Every method is deterministic for a fixed
``seed`` (the simulations are: their noise is seeded by the scenario). The cases of one evaluation
run in parallel on one executor kept for the whole tuning (:class:`CaseRunner`), as in ``foma sweep``:
``--executor local`` (default; a process pool, :func:`scenarios.apps.sweep.local_pool`; ``--workers``,
default min(CPUs, cases), 1 or 0 runs in this process) or ``--executor dask`` (``--scheduler
ADDRESS`` of an existing cluster whose workers have foma installed, else a ``LocalCluster`` of
``--workers`` processes on 127.0.0.1). Every executor runs the same function on the same inputs and
the optimiser gets the costs in case order, so the preset and the history do not depend on it, as
long as every worker has the same vector-math backend (:mod:`scenarios.core.vecmath`: a worker without
libmvec or with another ``FOMA_VECMATH`` differs in round-off, chaotic cases more).

**Output**: ``PRESET.yaml``, a complete FOMA preset, every field ``{value, source}``: the tuned ones
"tuned by foma tune over SWEEP ... on DATE, cost J0 → J1", the others keep the source of the initial
preset (or name the scenario override they came from). A scenario names it by file:
``controllers: {preset: PRESET.yaml}`` (relative to the scenario file, :mod:`foma_control.params`).
``PRESET.tune.json`` (beside it): formula, weights, settings, parameters (bounds, initial, tuned),
per-case metrics and costs of the initial and tuned values, and every evaluation (the history).
Both files are written atomically once the optimisation has finished. Bad input is one line and
exit 2 before any case runs (a failing driver_only or initial run: one line after it).
"""

from __future__ import annotations

import contextlib
import copy
import datetime
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Self

import numpy as np
import yaml
from pydantic import ValidationError

from foma_control.params import PRESET_FILE_SUFFIXES, FomaParams, with_overrides
from scenarios.apps.progress import Steps
from scenarios.apps.sweep import (
    Plan,
    TuneCost,
    TuneParameter,
    TuneSection,
    _describe,
    _task,
    check_executor,
    dask_client,
    executor_label,
    expand,
    load_sweep,
    local_pool,
    run_task,
)
from scenarios.core.parameters import ParameterError
from scenarios.runtime.metrics import METRIC_NAMES

if TYPE_CHECKING:
    from scenarios.runtime.resolve import VariantDef

#: cost of one case whose run failed (a stable loop's case costs about 0.2-2)
FAILED_CASE_COST = 100.0
#: candidates are rounded to this many significant digits: what the preset holds is what was evaluated
SIGNIFICANT_DIGITS = 6
#: Nelder-Mead's initial simplex: this far from the start along each normalised axis
SIMPLEX_STEP = 0.15
#: differential evolution: population per parameter
DE_POPSIZE = 4
#: default knobs per design group, each tuned from DEFAULT_SPAN^-1 to DEFAULT_SPAN times its value
DEFAULT_KNOBS = {
    "pid": ("yaw_rate_gain_s", "heading_gain", "heading_integral_gain_per_s", "lateral_gain_rad_per_m",
            "lateral_integral_gain_rad_per_m_s"),
    "lqr": ("max_yaw_rate_rad_s", "max_heading_rad", "max_lateral_m"),
    "lqr_feedback_only": ("max_yaw_rate_rad_s", "max_heading_rad", "max_lateral_m"),
    "feedforward": ("yaw_rate_scale_rad_s", "heading_scale_rad", "lateral_scale_m"),
    "preview": ("yaw_rate_scale_rad_s", "heading_scale_rad", "correction_step_scale_rad"),
}
DEFAULT_SPAN = 4.0
#: preset fields that are not design knobs, with the reason
NOT_KNOBS = {"feedforward.lead_s": "announced by fire control, and it starts the metrics window",
             "feedforward.feedback": "a choice of design, not a number"}
BASELINE = "driver_only"
COST_FORMULA = ("J = mean over cases of  w_heading*psi/psi0 + w_lateral*y/y0 + w_yaw_rate*q/q0 + "
                "w_road_path*p/p0 + w_correction*d/d_lim + w_correction_rate*r/r_lim;  psi, y, q, p: peak "
                "heading (rad), lateral (m) and yaw-rate (rad/s) deviation and peak road-path error (m) of the "
                "tuned variant, psi0, y0, q0, p0: the same of driver_only in the case; d, r: peak correction "
                "(rad) and correction rate (rad/s), d_lim, r_lim: the preset's limits.angle_rad, "
                "limits.rate_rad_s")
#: (metric of scenarios.runtime.metrics, TuneCost weight) of the terms normalised by driver_only
RELATIVE_TERMS = (("peak_heading_dev_rad", "heading"), ("peak_lateral_dev_m", "lateral"),
                  ("peak_yaw_rate_dev_rad_s", "yaw_rate"), ("peak_path_error_m", "road_path"))


# ----------------------------------------------------------------------------------- cost

def case_cost(metrics: dict[str, Any], baseline: dict[str, Any], angle_limit_rad: float, rate_limit_rad_s: float,
              weights: TuneCost) -> tuple[float, dict[str, float]]:
    """J_c of one case (see the module docstring) and its six weighted terms.

    ``metrics``/``baseline``: metrics of the tuned variant / of driver_only (:mod:`scenarios.runtime.metrics`);
    a missing or non-finite metric of the tuned variant (of a term with a weight) gives :data:`FAILED_CASE_COST`.
    """
    used = [key for key, name in RELATIVE_TERMS if getattr(weights, name)]
    vals = [metrics.get(k) for k in used + ["peak_correction_rad", "peak_correction_rate_rad_s"]]
    if any(v is None or not math.isfinite(v) for v in vals):
        return FAILED_CASE_COST, {}
    terms = {name: (getattr(weights, name) * metrics[key] / baseline[key] if getattr(weights, name) else 0.0)
             for key, name in RELATIVE_TERMS}
    terms["correction"] = weights.correction * metrics["peak_correction_rad"] / angle_limit_rad
    terms["correction_rate"] = weights.correction_rate * metrics["peak_correction_rate_rad_s"] / rate_limit_rad_s
    return float(sum(terms.values())), terms


# --------------------------------------------------------------------------------- knobs

@dataclass(frozen=True)
class Knob:
    """A tuned parameter: path into the FOMA preset, bounds, start value, scale."""

    path: str
    low: float
    high: float
    initial: float
    log: bool

    def to_unit(self, x: float) -> float:
        if self.log:
            return (math.log(x) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (x - self.low) / (self.high - self.low)

    def from_unit(self, z: float) -> float:
        """The value at normalised ``z`` (clipped to [0, 1]), rounded to SIGNIFICANT_DIGITS, within bounds."""
        z = min(max(float(z), 0.0), 1.0)
        if self.log:
            x = math.exp(math.log(self.low) + z * (math.log(self.high) - math.log(self.low)))
        else:
            x = self.low + z * (self.high - self.low)
        x = float(f"{x:.{SIGNIFICANT_DIGITS}g}")
        return min(max(x, self.low), self.high)


def _value_at(data: dict[str, Any], path: str) -> Any:
    node: Any = data
    for part in path.split("."):
        node = node[part]
    return node


def knob_groups(variant: VariantDef) -> tuple[str, ...]:
    """Preset groups holding the design knobs of ``variant`` (its feedback, feedforward and LQR weights)."""
    if variant.feedback == "preview":  # the receding-horizon FOMA: its preview is not the feedforward plan
        return ("preview",)
    lqr = variant.lqr_weights_group
    return tuple(g for g, on in (("pid", variant.feedback == "pid"), (lqr, variant.feedback == "lqr"),
                                 ("feedforward", variant.feedforward)) if on)


def build_knobs(spec: list[TuneParameter] | None, foma: FomaParams, variant: str, groups: Sequence[str],
                where: str, variant_where: str) -> list[Knob]:
    """The tuned parameters, checked against the preset and the variant.

    Errors name the field: ``where`` (e.g. ``"FILE: tune"``) prefixes the parameters' fields,
    ``variant_where`` the variant's (``"FILE: tune.variant"`` or ``"--variant"``).
    """
    if not groups:
        raise ParameterError(f"{variant_where}: {variant} has no feedback and no feedforward: nothing to tune")
    data = foma.model_dump()
    if spec is None:
        default_groups = ("feedforward",) if "feedforward" in groups else groups
        chosen = [f"{g}.{k}" for g in default_groups for k in DEFAULT_KNOBS[g]]
        spec = [TuneParameter(path=p, low=_value_at(data, p) / DEFAULT_SPAN, high=_value_at(data, p) * DEFAULT_SPAN)
                for p in chosen if _value_at(data, p) > 0]
        where_of = [f"{where}.parameters (default for {variant})"] * len(spec)
    else:
        where_of = [f"{where}.parameters.{i}" for i in range(len(spec))]
    knobs = []
    for p, at in zip(spec, where_of, strict=False):
        try:
            value = _value_at(data, p.path)
        except (KeyError, TypeError):
            value = None
        if value is None or isinstance(value, dict):  # with_overrides names the unknown field or the group
            with_overrides(foma, {p.path: 0.0}, f"{at}.path: controllers")
        group = p.path.split(".")[0]
        if p.path in NOT_KNOBS:
            raise ParameterError(f"{at}.path: {p.path}: not a design knob ({NOT_KNOBS[p.path]})")
        if group not in groups:
            raise ParameterError(f"{at}.path: {p.path}: not a design knob of variant {variant} "
                                 f"(tunable: {', '.join(g + '.*' for g in groups)})")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{at}.path: {p.path}: not a number")
        for bound in ("low", "high"):
            with_overrides(foma, {p.path: getattr(p, bound)}, f"{at}.{bound}: controllers")
        initial = float(value if p.initial is None else p.initial)
        if not p.low <= initial <= p.high:
            raise ParameterError(f"{at}.initial: the cases' value {initial:g} of {p.path} is outside [low, high] = "
                                 f"[{p.low:g}, {p.high:g}]")
        log = p.scale == "log" or (p.scale is None and p.low > 0)
        knobs.append(Knob(p.path, float(p.low), float(p.high), initial, log))
    return knobs


# ------------------------------------------------------------------------------ optimiser

@dataclass
class Optimum:
    """Result of :func:`optimise`: best values, every evaluation in order, why it stopped."""

    values: tuple[float, ...]
    cost: float
    history: list[dict[str, Any]]
    stop: str


class _Budget(Exception):
    pass


def optimise(cost: Callable[[tuple[float, ...]], float], knobs: Sequence[Knob], method: str, maxiter: int,
             max_evaluations: int, seed: int) -> Optimum:
    """Minimise ``cost(values)`` over the knobs' box; the start is evaluated first (see the module docstring)."""
    from scipy.optimize import differential_evolution, minimize

    history: list[dict[str, Any]] = []
    seen: dict[tuple[float, ...], float] = {}

    def run(values: tuple[float, ...]) -> float:
        if values in seen:
            return seen[values]
        if len(history) >= max_evaluations:
            raise _Budget
        j = float(cost(values))
        seen[values] = j
        history.append({"evaluation": len(history), "values": dict(zip((k.path for k in knobs), values, strict=False)),
                        "cost": j})
        return j

    def f(z: np.ndarray) -> float:
        return run(tuple(k.from_unit(zi) for k, zi in zip(knobs, z, strict=False)))

    start = tuple(k.initial for k in knobs)
    run(start)
    z0 = np.array([k.to_unit(x) for k, x in zip(knobs, start, strict=False)])
    n = len(knobs)
    bounds = [(0.0, 1.0)] * n
    stop = ""
    try:
        if method == "nelder-mead":
            simplex = np.vstack([z0] + [z0 + np.eye(n)[i] * (SIMPLEX_STEP if z0[i] + SIMPLEX_STEP <= 1
                                                             else -SIMPLEX_STEP)
                                        for i in range(n)])
            res = minimize(f, z0, method="Nelder-Mead", bounds=bounds,
                           options={"maxiter": maxiter, "initial_simplex": simplex, "xatol": 1e-3, "fatol": 1e-4})
        elif method == "powell":
            res = minimize(f, z0, method="Powell", bounds=bounds,
                           options={"maxiter": maxiter, "xtol": 1e-3, "ftol": 1e-4})
        elif method == "differential-evolution":
            res = differential_evolution(f, bounds, maxiter=maxiter, popsize=DE_POPSIZE, seed=seed, x0=z0, polish=False,
                                         tol=1e-3, init="latinhypercube", updating="immediate")
        else:
            raise ParameterError(f"method: {method!r} is not one of nelder-mead, powell, differential-evolution")
        stop = f"scipy: {' '.join(str(res.message).split())}"
    except _Budget:
        stop = f"evaluation budget: {max_evaluations} evaluation(s)"
    best = min(history, key=lambda h: h["cost"])
    return Optimum(tuple(best["values"].values()), best["cost"], history, stop)


# ---------------------------------------------------------------------------------- cases

@dataclass(frozen=True)
class TuneProblem:
    """Everything a tuning run needs, checked: cases, variant, knobs, weights, settings."""

    plan: Plan
    section: TuneSection
    variant: str
    variant_item: str | dict[str, Any]
    knobs: tuple[Knob, ...]
    foma: FomaParams
    sources: dict[str, str]
    preset: str
    overrides: dict[str, Any]


def _variant_item(name: str, scenario: dict[str, Any], where: str) -> str | dict[str, Any]:
    import difflib

    from scenarios.runtime.schema import BUILTIN_VARIANTS

    custom = {v["name"]: v for v in scenario["variants"] if isinstance(v, dict)}
    if name in custom:
        return custom[name]
    if name in BUILTIN_VARIANTS:
        return name
    known = list(BUILTIN_VARIANTS) + list(custom)
    close = difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ParameterError(f"{where}: unknown variant {name!r}{hint}; built-in: {', '.join(BUILTIN_VARIANTS)}"
                         + (f"; in the scenario: {', '.join(custom)}" if custom else ""))


def case_scenario(scenario: dict[str, Any], variant_item: str | dict[str, Any],
                  values: dict[str, float] | None) -> dict[str, Any]:
    """The case with one variant and, when ``values`` is given, the candidate as controller overrides."""
    out = copy.deepcopy(scenario)
    out["variants"] = [copy.deepcopy(variant_item)]
    if values is not None:
        out["controllers"] = {**out["controllers"], "overrides": {**out["controllers"]["overrides"], **values}}
    return out


def load_problem(sweep_file: str, variant: str | None = None, method: str | None = None, maxiter: int | None = None,
                 max_evaluations: int | None = None, seed: int | None = None) -> TuneProblem:
    """Read and check the sweep and its tune section (arguments not None replace the section's values)."""
    from scenarios.runtime.resolve import resolve
    from scenarios.runtime.schema import parse_scenario

    sweep, path = load_sweep(sweep_file)
    in_file = sweep.tune or TuneSection()
    written = in_file.model_dump(exclude_none=True)
    if variant is not None and in_file.variant not in (None, variant):
        written.pop("parameters", None)  # the knobs of the file's variant: the other variant takes its defaults
    flags = {"variant": variant, "method": method, "maxiter": maxiter, "max_evaluations": max_evaluations, "seed": seed}
    given = {k: v for k, v in flags.items() if v is not None}
    try:
        section = TuneSection.model_validate({**written, **given})
    except ValidationError as err:  # only the flags can fail here: the file's section is valid
        first = err.errors()[0]
        raise ParameterError(f"--{str(first['loc'][0]).replace('_', '-')}: {first['msg']} "
                             f"(got {first.get('input')!r})") from None
    name = section.variant
    v_where = "--variant" if variant is not None else f"{path}: tune.variant"
    if name is None:
        raise ParameterError(f"{path}: tune.variant: required (in the sweep file's tune section or --variant)")
    plan = expand(sweep, path)
    if not plan.runs:
        raise ParameterError(f"{path}: the sweep has no runs")
    controllers = plan.runs[0].scenario["controllers"]
    for r in plan.runs[1:]:
        if r.scenario["controllers"] != controllers:
            raise ParameterError(f"{path}: run {r.index} has controllers {r.scenario['controllers']}, run 0 "
                                 f"{controllers}: every case must use the same controller preset and overrides")
    item = _variant_item(name, plan.runs[0].scenario, v_where)
    first = case_scenario(plan.runs[0].scenario, item, None)
    try:
        res = resolve(parse_scenario(first, str(plan.base_path)), plan.base_path)
    except ParameterError as exc:
        raise ParameterError(f"{path}: run 0: {exc}") from None
    vdef = res.variants[0]
    knobs = build_knobs(section.parameters, res.foma, name, knob_groups(vdef),
                        f"{path}: tune", v_where)
    return TuneProblem(plan, section, name, item, tuple(knobs), res.foma, res.sources["foma"],
                       controllers["preset"], dict(controllers["overrides"]))


class CaseRunner:
    """Runs one batch of case scenarios (results in order) on an executor kept for the whole tuning.

    ``executor="local"``: in this process (``workers`` 0 or 1) or on a persistent local process
    pool (:func:`scenarios.apps.sweep.local_pool`); ``"dask"``: on a ``distributed`` client
    (:func:`scenarios.apps.sweep.dask_client`: the cluster at ``scheduler``, else a LocalCluster of
    ``workers`` processes). Every executor runs :func:`scenarios.apps.sweep.run_task` on the same inputs.
    """

    def __init__(self, plan: Plan, workers: int, executor: str = "local", scheduler: str | None = None) -> None:
        check_executor(executor, scheduler)
        self.plan, self.workers, self.executor, self.scheduler = plan, workers, executor, scheduler
        self._pool = None
        self._client = None
        self._stack = contextlib.ExitStack()

    def __enter__(self) -> Self:
        warm = _task(self.plan, self.plan.runs[0])  # each worker loads the compiled loop on it once
        if self.executor == "dask":
            self._client = self._stack.enter_context(dask_client(self.workers, self.scheduler, warm))
        elif self.workers > 1:
            self._pool = self._stack.enter_context(local_pool(self.workers, warm))
        return self

    def __exit__(self, *exc) -> None:
        self._stack.__exit__(*exc)

    def run(self, scenarios: list[dict[str, Any]], variant: str) -> list[dict[str, Any]]:
        """Metrics (unprefixed keys) of ``variant`` per scenario, or ``{"error": ...}``."""
        tasks = [{"run_id": f"case{i}", "index": i, "scenario": s, "source": str(self.plan.base_path)}
                 for i, s in enumerate(scenarios)]
        if self._client is not None:
            results = self._client.gather(self._client.map(run_task, tasks, pure=False))
        elif self._pool is not None:
            results = list(self._pool.map(run_task, tasks))
        else:
            results = [run_task(t) for t in tasks]
        out = []
        for r in results:
            if r["error"] is not None:
                out.append({"error": r["error"]})
            else:
                out.append({k: r["metrics"][f"{variant}.{k}"] for k in METRIC_NAMES})
        return out


def _variant_name(item: str | dict[str, Any]) -> str:
    return item if isinstance(item, str) else item["name"]


def baseline_metrics(problem: TuneProblem, runner: CaseRunner) -> list[dict[str, Any]]:
    """driver_only metrics of every case; a failed run or a zero deviation is a :class:`ParameterError`."""
    w = problem.section.cost
    base = runner.run([case_scenario(r.scenario, BASELINE, None) for r in problem.plan.runs], BASELINE)
    for r, m in zip(problem.plan.runs, base, strict=False):
        where = f"{problem.plan.sweep_path}: run {r.index} ({_inputs(r.inputs)})"
        if "error" in m:
            raise ParameterError(f"{where}: driver_only: {m['error']}")
        for key, name in RELATIVE_TERMS:
            if getattr(w, name) and not (m.get(key) is not None and m[key] > 0):
                raise ParameterError(f"{where}: driver_only {key} is {m.get(key)}: nothing to normalise by "
                                     f"(no shot inside the metrics window, or no road path?); set tune.cost.{name}: 0")
    return base


def _inputs(inputs: dict[str, Any]) -> str:
    return _describe(inputs.keys(), inputs.values()) or "base"


# ---------------------------------------------------------------------------------- output

def preset_document(problem: TuneProblem, tuned: dict[str, float], tuned_source: str, description: str) -> dict:
    """The tuned preset as a sourced YAML mapping: every field of :class:`FomaParams` ``{value, source}``."""
    params = with_overrides(problem.foma, tuned, "tuned") if tuned else problem.foma
    starts = {k.path: k.initial for k in problem.knobs}

    def walk(node: dict[str, Any], prefix: str) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in node.items():
            path = f"{prefix}{key}"
            if isinstance(value, dict):
                out[key] = walk(value, f"{path}.")
            elif path in tuned:
                out[key] = {"value": value, "source": f"{tuned_source}; started from {starts[path]!r}"}
            elif path in problem.overrides:
                out[key] = {"value": value, "source": f"controllers.overrides of the tuned cases' scenario "
                                                      f"({problem.plan.base_path.name}); preset {problem.preset!r} "
                                                      f"has: {problem.sources.get(path, 'no source')}"}
            else:
                out[key] = {"value": value, "source": problem.sources[path]}
        return out

    return {"description": description, **walk(params.model_dump(mode="json"), "")}


def dump_preset(doc: dict[str, Any]) -> str:
    """YAML text of a sourced preset, one ``name: {value, source}`` line per field."""
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, allow_unicode=True, width=10_000)


#: the tune report's ``written_by``: a preset (and report) is replaced only when its report carries it
WRITTEN_BY = "foma tune"


def report_path(out: Path) -> Path:
    return out.with_name(out.stem + ".tune.json")


def format_table(problem: TuneProblem, before: list[dict], after: list[dict]) -> str:
    """Per case: cost and the deviations of the initial and the tuned values (human units)."""
    labels = [_inputs(r.inputs) for r in problem.plan.runs]
    width = max(12, max(len(s) for s in labels) + 2)
    head = (f"{'case':>4}  {'inputs':<{width}}{'J initial':>10}{'J tuned':>10}{'change':>9}"
            f"{'psi dev deg':>20}{'lat dev m':>18}")
    lines = [head, "-" * len(head)]

    def arrow(a: dict, b: dict, key: str, scale: float) -> str:
        fa, fb = (f"{m[key] * scale:.3f}" if m.get(key) is not None else "n/a" for m in (a["metrics"], b["metrics"]))
        return f"{fa} -> {fb}"

    for i, (lab, a, b) in enumerate(zip(labels, before, after, strict=False)):
        change = 100 * (b["cost"] / a["cost"] - 1) if a["cost"] > 0 else float("nan")
        lines.append(f"{i:>4}  {lab:<{width}}{a['cost']:>10.4f}{b['cost']:>10.4f}{change:>8.1f}%"
                     f"{arrow(a, b, 'peak_heading_dev_rad', 180 / math.pi):>20}"
                     f"{arrow(a, b, 'peak_lateral_dev_m', 1):>18}")
    ja, jb = (float(np.mean([c["cost"] for c in x])) for x in (before, after))
    lines.append(f"{'mean':>4}  {'':<{width}}{ja:>10.4f}{jb:>10.4f}{100 * (jb / ja - 1):>8.1f}%")
    return "\n".join(lines)


# --------------------------------------------------------------------------------- command

def tune(problem: TuneProblem, runner: CaseRunner, progress=None) -> dict[str, Any]:
    """Run the tuning; returns the report (JSON-able) with ``tuned`` values and per-case results.

    ``runner`` (entered) runs the cases; the report is the same for every executor but for ``wall_time_s``.
    ``progress``: the stream of the progress bar, one line per evaluation (default stderr; drawn only on a
    terminal).
    """
    s = problem.section
    bar = Steps(s.max_evaluations, f"foma tune {problem.variant}", unit="evaluation",
                stream=progress if progress is not None else None)
    paths = [k.path for k in problem.knobs]
    per_eval: dict[tuple[float, ...], list[dict[str, Any]]] = {}
    limits = problem.foma.limits
    t0 = time.perf_counter()
    with bar:
        bar.note("baseline: the cases with driver_only")
        base = baseline_metrics(problem, runner)
        bar.note("")

        def cost(values: tuple[float, ...]) -> float:
            cand = dict(zip(paths, values, strict=False))
            scen = [case_scenario(r.scenario, problem.variant_item, cand) for r in problem.plan.runs]
            cases = []
            for m, b in zip(runner.run(scen, _variant_name(problem.variant_item)), base, strict=False):
                j, terms = case_cost(m, b, limits.angle_rad, limits.rate_rad_s, s.cost)
                cases.append({"cost": j, "terms": terms, "metrics": {k: v for k, v in m.items() if k != "error"},
                              **({"error": m["error"]} if "error" in m else {})})
            errors = [c["error"] for c in cases if "error" in c]
            if not per_eval and errors:  # the start: its cases must run, or the sweep is broken
                raise ParameterError(f"{problem.plan.sweep_path}: the initial values fail: {errors[0]}")
            per_eval[values] = cases
            j = float(np.mean([c["cost"] for c in cases]))
            bar.advance(f"  evaluation {len(per_eval):>3}: J = {j:.5f}  "
                        + ", ".join(f"{p}={v:.6g}" for p, v in cand.items()))
            return j

        opt = optimise(cost, problem.knobs, s.method, s.maxiter, s.max_evaluations, s.seed)
    start = tuple(k.initial for k in problem.knobs)
    return {
        "sweep_file": str(problem.plan.sweep_path), "sweep": problem.plan.sweep.name,
        "base_scenario": str(problem.plan.base_path), "variant": problem.variant,
        "initial_preset": problem.preset, "initial_overrides": problem.overrides,
        "method": s.method, "maxiter": s.maxiter, "max_evaluations": s.max_evaluations, "seed": s.seed,
        "cost_formula": COST_FORMULA, "weights": s.cost.model_dump(),
        "limits": {"angle_rad": limits.angle_rad, "rate_rad_s": limits.rate_rad_s},
        "failed_case_cost": FAILED_CASE_COST,
        "parameters": [{"path": k.path, "low": k.low, "high": k.high, "scale": "log" if k.log else "linear",
                        "initial": k.initial, "tuned": v} for k, v in zip(problem.knobs, opt.values, strict=False)],
        "cost_initial": opt.history[0]["cost"], "cost_tuned": opt.cost,
        "evaluations": len(opt.history), "stop": opt.stop, "wall_time_s": time.perf_counter() - t0,
        "cases": [{"index": r.index, "inputs": r.inputs, "driver_only": b, "initial": per_eval[start][i],
                   "tuned": per_eval[opt.values][i]}
                  for i, (r, b) in enumerate(zip(problem.plan.runs, base, strict=False))],
        "history": opt.history,
        "tuned": dict(zip(paths, opt.values, strict=False)),
    }


def _written_by_tune(path: Path) -> bool:
    """True when ``path`` (a preset or its report) is one ``foma tune`` wrote: its report beside it says so."""
    preset = path.with_name(path.name.removesuffix(".tune.json") + ".yaml") if path.name.endswith(".tune.json") \
        else path
    from scenarios.outputs.runfolder import json_written_by

    return json_written_by(report_path(preset), WRITTEN_BY)


def _check_writable(out_path: Path) -> None:
    """Refuse, before any work, an ``--out`` that could not be written after the optimisation, or that
    would replace a file ``foma tune`` did not write."""
    from scenarios.outputs.files import check_output_location

    for target in (out_path, report_path(out_path)):
        check_output_location(target, directory=False, owned=_written_by_tune)


def _check_tune_args(out: str, workers: int | None, executor: str, scheduler: str | None) -> Path:
    """The ``--out`` path, after the checks that need no sweep (ParameterError on bad input)."""
    out_path = Path(out)
    if not out.endswith(PRESET_FILE_SUFFIXES):
        raise ParameterError(f"--out: {out}: must end in .yaml or .yml (a scenario names a preset file by it)")
    if workers is not None and workers < 0:
        raise ParameterError("--workers: must be 0 (in this process) or more")
    check_executor(executor, scheduler)
    _check_writable(out_path)
    return out_path


def _run_tune(problem: TuneProblem, workers: int | None, executor: str, scheduler: str | None) -> dict[str, Any]:
    """:func:`tune` on a :class:`CaseRunner`, the start-up line on stderr once the runner is up."""
    n_cases = len(problem.plan.runs)
    n_workers = min(os.cpu_count() or 1, n_cases) if workers is None else workers
    s = problem.section
    where = executor_label(executor, scheduler) + ("" if scheduler else f", {n_workers} worker(s)")
    # started before the first line is printed, so an unreachable scheduler is a one-line error
    with CaseRunner(problem.plan, 0 if n_workers <= 1 else n_workers, executor, scheduler) as runner:
        print(f"{problem.plan.sweep.name}: tuning {problem.variant} ({', '.join(k.path for k in problem.knobs)}) "
              f"over {n_cases} case(s) of {problem.plan.base_path.name}, {s.method}, at most {s.max_evaluations} "
              f"evaluation(s), executor {where}", file=sys.stderr)
        return tune(problem, runner)


def tuned_preset_text(problem: TuneProblem, report: dict[str, Any], out_path: Path, today: str) -> str:
    """The tuned preset's YAML; its source and description name the sweep, the date ``today``, the cost and
    the report file beside ``out_path``."""
    j0, j1 = report["cost_initial"], report["cost_tuned"]
    s = problem.section
    source = (f"tuned by foma tune over {problem.plan.sweep.name} ({problem.plan.sweep_path.name}, "
              f"{len(problem.plan.runs)} case(s)) on {today}, variant {problem.variant}, {s.method}, cost {j0:.4g} → "
              f"{j1:.4g} (see {report_path(out_path).name})")
    tuned = dict(report["tuned"])
    description = (f"FOMA preset tuned by foma tune on {today} from preset {problem.preset!r} over sweep "
                   f"{problem.plan.sweep.name} for variant {problem.variant}: {COST_FORMULA}; weights "
                   f"{report['weights']}; cost {j0:.6g} → {j1:.6g}.")
    return dump_preset(preset_document(problem, tuned, source, description))


def _print_tuned(problem: TuneProblem, report: dict[str, Any], out_path: Path) -> None:
    print(format_table(problem, [c["initial"] for c in report["cases"]], [c["tuned"] for c in report["cases"]]))
    print("parameters: " + "; ".join(f"{p['path']} {p['initial']:.6g} -> {p['tuned']:.6g} [{p['low']:.4g}, "
                                     f"{p['high']:.4g}]" for p in report["parameters"]))
    print(f"{report['evaluations']} evaluation(s) in {report['wall_time_s']:.1f} s ({report['stop']})")
    print(f"wrote {out_path} and {report_path(out_path)}")


def default_out(problem: TuneProblem) -> Path:
    """``foma tune``'s preset without ``--out``: ``out/<sweep name>_<variant>.yaml``."""
    return Path("out") / f"{problem.plan.sweep.name}_{problem.variant}.yaml"


def cmd_tune(sweep_file: str, out: str | None, *, variant: str | None = None, method: str | None = None,
             maxiter: int | None = None, max_evaluations: int | None = None, seed: int | None = None,
             workers: int | None = None, executor: str = "local", scheduler: str | None = None) -> int:
    """``foma tune``: tune, print the per-case table, write PRESET.yaml and PRESET.tune.json.

    ``executor`` ``local`` or ``dask``, ``scheduler`` a Dask address (only with ``dask``; default: a
    LocalCluster of ``workers`` processes on 127.0.0.1). The other options default to the sweep's tune
    section (:func:`load_problem`).
    """
    from scenarios.outputs.runfolder import atomic_output

    if out is None:  # the default names the sweep and the variant, so it needs the sweep first
        problem = load_problem(sweep_file, variant, method, maxiter, max_evaluations, seed)
        out_path = _check_tune_args(str(default_out(problem)), workers, executor, scheduler)
    else:
        out_path = _check_tune_args(out, workers, executor, scheduler)
        problem = load_problem(sweep_file, variant, method, maxiter, max_evaluations, seed)
    report = _run_tune(problem, workers, executor, scheduler)
    today = datetime.date.today().isoformat()
    text = tuned_preset_text(problem, report, out_path, today)
    report["date"] = today
    report["preset_file"] = str(out_path)
    report["written_by"] = WRITTEN_BY
    with atomic_output(out_path, owned=_written_by_tune) as tmp_preset, \
            atomic_output(report_path(out_path), owned=_written_by_tune) as tmp_report:
        tmp_preset.write_text(text, encoding="utf-8")
        tmp_report.write_text(json.dumps(report, indent=1), encoding="utf-8")
    _print_tuned(problem, report, out_path)
    return 0
