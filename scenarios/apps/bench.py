"""``foma bench``: speed of the flagship per variant, a Radau accuracy reference, sweep throughput.

What it measures (printed, and written as JSON with ``--json FILE``):

- **per variant**: wall time and this thread's CPU time of the compiled loop for the whole run (each
  the best of ``REPEATS`` runs after compilation, taken round-robin over the variants; on a shared VM
  the CPU time leaves out the time other processes hold the core), real-time factor = simulated time /
  wall time, and the closed-loop build time (composition root: designs, feedforward plan) separately;
- **compilation**: the first call of the loop in this process (a numba cache load when the cache
  is warm) and, except in ``--smoke``, a cold compilation in a subprocess with an empty cache;
- **Radau reference** (:func:`scenarios.runtime.radau.radau_reference`): the coupled continuous
  equations of :mod:`scenarios.runtime.coupling` (recoil loads at the exact time, the aligning
  moment fed back continuously) advanced by ``scipy.integrate.solve_ivp`` (Radau, rtol 1e-10) tick
  by tick with the discrete inputs held as the fast loop computed them. Reported: its wall time, the
  speed ratio (Radau wall / loop wall) and the largest difference in yaw rate and road-wheel angle
  over every tick. Holding the loop's own discrete inputs isolates the integration and coupling error
  (the loop's RK4 sub-steps and its extrapolated aligning-moment hold) from branch flips of the
  controllers' limiters;
- **python-control**: ``control.input_output_response`` on :func:`scenarios.runtime.nlsys.as_nlsys` of the
  flagship's ``foma_ff`` (SIL; the coupled plant of vehicle and steering) over a window from time zero
  to half a second after the shot (``--smoke``: 0.1 s), with the loop's held armature voltage and the
  recoil loads on a 0.1 ms grid as inputs (as ``tests/test_nlsys.py``; LSODA, rtol 1e-9, max step
  h/4). Reported: its wall time (the call only; building the inputs separately), the speed ratio
  (its wall / the loop's wall over the same simulated time) and the largest yaw-rate and road-wheel
  angle differences against the loop at the ticks of the window;
- **HIL per-tick compute**: ``hil_broadside_demo`` ``foma_ff`` through :func:`scenarios.apps.hil.run_variant`
  with the emulated rig on the in-process ``virtual`` bus, unpaced (cycles back to back on tick time),
  gc frozen as in the real-time run, a few thousand cycles (``--smoke``: a few hundred). Per cycle:
  host (poll, receivers and decode, safety, ``loop_tick``, command encode, send), rig (poll, decode,
  rig step, encode, send) and the whole cycle; p50/p99/max on the wall clock and in thread CPU time
  (``time.thread_time_ns``: without the time other processes hold the core on a shared machine);
- **sweep throughput**: an azimuth sweep of ``THROUGHPUT_RUNS`` ten-second ``foma_ff`` runs of the
  flagship (1 000; ``--smoke``: 4 one-second runs) through :func:`scenarios.apps.sweep.run_sweep`
  with the local executor, runs per second including the workers' start-up and per-run builds.

The paced 1 kHz figures (lateness, overruns) are those of ``foma hil`` itself (``hil/NOTES.md``). The
benchmark is not a timed test: CI runs ``--smoke`` (a 1 s case) only to check that it works.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.core.parameters import ParameterError
from scenarios.runtime.columns import COL
from scenarios.runtime.radau import RADAU_RTOL, radau_reference

FLAGSHIP = "broadside_105mm_8x8"
SMOKE_OVERRIDES = {"duration_s": 1.0, "firing.events.0.time_s": 0.5}
#: Radau window in --smoke (s): the SIL reference costs about 30 s of wall per simulated second
SMOKE_RADAU_WINDOW_S = 0.1
#: rounds of the per-variant timing (about 0.3 s each on the flagship)
REPEATS = 15
#: runs of the full-mode throughput sweep: the acceptance figure (1 000 ten-second runs in 60 s)
THROUGHPUT_RUNS = 1000
#: python-control window after the shot (s); --smoke: SMOKE_NLSYS_WINDOW_S from time zero
NLSYS_AFTER_SHOT_S = 0.5
SMOKE_NLSYS_WINDOW_S = 0.1
NLSYS_VARIANT = "foma_ff"
HIL_SCENARIO = "hil_broadside_demo"
HIL_VARIANT = "foma_ff"
HIL_CYCLES = 3000
SMOKE_HIL_CYCLES = 300


def nlsys_response(res, closed, traces: np.ndarray, n_ticks: int) -> dict[str, Any]:
    """``control.input_output_response`` on ``as_nlsys(closed)`` over ticks ``0..n_ticks`` (SIL variant).

    Inputs: the loop's held armature voltage (two time points per tick, zero-order hold) and the recoil
    loads on a grid of h/10 with the loop's heading. Returns the yaw rate and road-wheel angle at the
    ticks, the call's wall time and the input building time.
    """
    import control

    from scenarios.runtime import loop as L
    from scenarios.runtime.nlsys import as_nlsys, initial_state, loop_inputs

    if closed.loop.actuator_kind != L.ACTUATOR_SIL:
        raise ValueError("nlsys_response: a SIL variant (armature voltage input)")
    t0 = time.perf_counter()
    sys_ = as_nlsys(closed)
    h = res.base_step_s
    ticks = np.arange(int(n_ticks) + 1) * h
    fine, inputs = loop_inputs(closed, traces, n_ticks)
    x0 = initial_state(closed)
    t1 = time.perf_counter()
    resp = control.input_output_response(sys_, fine, inputs, x0, solve_ivp_method="LSODA",
                                         solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-10, "max_step": h / 4})
    wall = time.perf_counter() - t1
    at = np.searchsorted(fine, ticks - 1e-12)
    out = np.asarray(resp.outputs)
    labels = list(sys_.output_labels)
    return {"yaw_rate_rad_s": out[labels.index("yaw_rate_rad_s")][at],
            "road_wheel_angle_rad": out[labels.index("road_wheel_angle_rad")][at],
            "wall_time_s": wall, "inputs_build_s": t1 - t0, "time_points": int(fine.size)}


def _stats_us(ns: np.ndarray) -> dict[str, float]:
    return {"p50_us": float(np.percentile(ns, 50)) * 1e-3, "p99_us": float(np.percentile(ns, 99)) * 1e-3,
            "max_us": float(ns.max()) * 1e-3}


def _fixed_work_reference(n: int) -> dict[str, Any]:
    """The machine's share of the tail: one fixed pure-Python workload (about 25 us) timed ``n`` times as the cycles.

    Identical work every time, so its p99/p50 ratio is the preemption, cache and hypervisor noise of the
    moment (a quiet core gives about 1), against which the host's tail can be read.
    """
    def work():
        s = 0
        for i in range(500):
            s += i * i
        return s

    from hil.realtime import gc_paused

    cpu = np.zeros(n, dtype=np.int64)
    clock = time.thread_time_ns
    with gc_paused():
        for k in range(n):
            c0 = clock()
            work()
            cpu[k] = clock() - c0
    st = _stats_us(cpu)
    return {"what": "fixed pure-Python loop, thread CPU time, gc frozen", **st,
            "p99_over_p50": st["p99_us"] / st["p50_us"]}


def hil_bench_case(n_cycles: int):
    """(resolved scenario, closed loop, link configuration, variant options) of the HIL per-tick measurement.

    :data:`HIL_VARIANT` of :data:`HIL_SCENARIO` built for the rig, with the emulated rig on an in-process
    ``virtual`` bus, ``n_cycles`` cycles unpaced (:class:`scenarios.apps.hil.VariantOptions`).
    """
    from hil.config import load_link_preset
    from scenarios.apps.hil import VariantOptions
    from scenarios.runtime.compose import build_closed_loop
    from scenarios.runtime.resolve import load_resolved

    res = load_resolved(HIL_SCENARIO)
    cfg, _ = load_link_preset()
    v = next(x for x in res.variants if x.name == HIL_VARIANT)
    closed = build_closed_loop(res, v, {}, actuator="rig")
    opts = VariantOptions(f"virtual:foma-bench-{os.getpid()}", "emulated", duration_ticks=n_cycles - 1, unpaced=True)
    return res, closed, cfg, opts


def hil_per_tick(n_cycles: int) -> dict[str, Any]:
    """Unpaced per-cycle compute of ``foma hil`` (host, emulated rig, whole cycle) on the virtual bus."""
    from scenarios.apps.hil import run_variant

    res, closed, cfg, opts = hil_bench_case(n_cycles)
    host, block = run_variant(res, closed, cfg, opts, stop={})
    u = block["unpaced"]
    out: dict[str, Any] = {"scenario": HIL_SCENARIO, "variant": HIL_VARIANT, "bus": "virtual (in-process)",
                           "rig": "emulated", "cycles": u["cycles"], "armed": host.armed,
                           "aborted": host.abort_reason, "gc": "frozen and disabled",
                           "host": "poll + HilHost.cycle (receivers, decode, safety, loop_tick, encode) + send",
                           "rig_tick": "poll + LoadedRig.tick (decode, receiver, rig step, encode) + send"}
    for clock in ("wall", "cpu"):
        ns = u[f"{clock}_ns"]
        out[clock] = {"host_cycle": _stats_us(ns[:, 0]), "rig_tick": _stats_us(ns[:, 1]),
                      "whole_cycle": _stats_us(ns.sum(axis=1))}
    out["machine_noise_reference"] = _fixed_work_reference(n_cycles)
    return out


def _scenario(smoke: bool):
    from scenarios.apps.sweep import set_path
    from scenarios.core.parameters import read_yaml_mapping
    from scenarios.runtime.resolve import resolve
    from scenarios.runtime.schema import parse_scenario, scenario_path

    path = scenario_path(FLAGSHIP).resolve()
    data = read_yaml_mapping(path)
    if smoke:
        for key, value in SMOKE_OVERRIDES.items():
            set_path(data, key, value, "bench smoke overrides")
    return resolve(parse_scenario(data, str(path)), path), path, data


def _cold_compile_s() -> float | None:
    """Wall time of a first call of the loop in a fresh process with an empty numba cache."""
    code = ("import time; t0 = time.perf_counter()\n"
            "from scenarios.runtime.resolve import load_resolved\n"
            "from scenarios.runtime.compose import build_closed_loop, compile_loop\n"
            f"res = load_resolved({FLAGSHIP!r}); cl = build_closed_loop(res, res.variants[0], {{}})\n"
            "t1 = time.perf_counter(); compile_loop(cl)\n"
            "print(time.perf_counter() - t1)\n")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": tmp}
        try:
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600,
                                 cwd=str(Path(__file__).resolve().parents[2]), check=True)
        except (subprocess.SubprocessError, OSError):
            return None
    return float(out.stdout.strip().splitlines()[-1])


def _throughput(data: dict, base_path: Path, smoke: bool, workers: int) -> dict[str, Any]:
    from scenarios.apps.sweep import Sweep, expand, run_sweep

    runs = 4 if smoke else THROUGHPUT_RUNS
    variant = "driver_only" if smoke else "foma_ff"
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base.yaml"
        base.write_text(json.dumps(data), encoding="utf-8")  # JSON is YAML
        sweep = Sweep.model_validate({
            "schema_version": 1, "name": "bench_throughput", "base": str(base),
            "overrides": {"variants": [variant]},
            "parameters": [{"path": "turret.azimuth_deg", "linspace": {"start": 0.0, "stop": 360.0 * (runs - 1) / runs,
                                                                        "num": runs}}]})
        plan = expand(sweep, Path(tmp) / "bench.yaml")
        with open(os.devnull, "w") as quiet:
            outcome = run_sweep(plan, Path(tmp) / "out", workers=workers, figures=False, progress_stream=quiet)
    return {"runs": outcome.computed, "workers": workers, "variant": variant,
            "duration_s": float(data["duration_s"]), "wall_time_s": outcome.wall_time_s,
            "runs_per_s": outcome.runs_per_s, "failed": outcome.failed,
            "includes": "worker start-up (spawn, imports, compiled-loop load), per-run resolve, closed-loop build "
                        "(designs, feedforward plan), the loop and the metrics"}


@dataclass
class VariantTimings:
    """Per-variant figures of :func:`time_variants` (``variants``: the JSON block), closed loops, traces of the last
    run and the wall time [s] of the first call of the loop in this process."""

    variants: dict[str, Any]
    closed: dict[str, Any]
    traces: dict[str, np.ndarray]
    first_call_s: float | None


def time_variants(res, smoke: bool) -> VariantTimings:
    """Build each variant (build time [s]) and call its loop once, then the best of the repeats of each run."""
    from scenarios.runtime.compose import build_closed_loop, compile_loop, simulate

    duration = res.duration_s
    cache: dict = {}
    variants: dict[str, Any] = {}
    closed_by: dict[str, Any] = {}
    traces_by: dict[str, np.ndarray] = {}
    first_call = None
    for v in res.variants:
        t0 = time.perf_counter()
        closed = build_closed_loop(res, v, cache)
        build = time.perf_counter() - t0
        t0 = time.perf_counter()
        compile_loop(closed)
        call0 = time.perf_counter() - t0
        first_call = call0 if first_call is None else first_call
        closed_by[v.name] = closed
        variants[v.name] = {"actuator": v.actuator, "build_s": build, "wall_times_s": [], "cpu_times_s": []}
    # repeats round-robin over the variants: each variant sees the same fast and slow minutes of a
    # shared machine, so the best-of figures compare like with like
    for _ in range(1 if smoke else REPEATS):
        for v in res.variants:
            t0, c0 = time.perf_counter(), time.thread_time()
            traces_by[v.name] = simulate(closed_by[v.name])
            variants[v.name]["cpu_times_s"].append(time.thread_time() - c0)
            variants[v.name]["wall_times_s"].append(time.perf_counter() - t0)
    for v in res.variants:
        entry = variants[v.name]
        wall = min(entry["wall_times_s"])
        entry.update({"wall_time_s": wall, "cpu_time_s": min(entry["cpu_times_s"]),
                      "real_time_factor": duration / wall, "ticks": res.n_ticks,
                      "us_per_tick": wall / res.n_ticks * 1e6})
    return VariantTimings(variants, closed_by, traces_by, first_call)


def _compile_info(first_call_s: float | None, cold_compile: bool) -> dict[str, Any]:
    """The first call's time [s] and the numba cache counts; with ``cold_compile``, a cold compilation's time."""
    from scenarios.runtime import loop as L

    stats = getattr(L.run_loop, "stats", None)
    compile_info = {
        "first_call_in_process_s": first_call_s,
        "numba_cache_hits": int(sum(stats.cache_hits.values())) if stats is not None else None,
        "numba_cache_misses": int(sum(stats.cache_misses.values())) if stats is not None else None,
        "cold_compile_s": None,
        "note": "first call in this process is a cache load when numba_cache_hits > 0; cold_compile_s is a first "
                "call in a fresh process with an empty NUMBA_CACHE_DIR",
    }
    if cold_compile:
        compile_info["cold_compile_s"] = _cold_compile_s()
    return compile_info


def _radau_variants(res, timed: VariantTimings, smoke: bool) -> dict[str, Any]:
    """Radau reference of ``foma_ff`` and ``ideal_actuator`` (else the first variant) against the loop."""
    variants, closed_by, traces_by = timed.variants, timed.closed, timed.traces
    radau: dict[str, Any] = {}
    ref_variants = [n for n in ("foma_ff", "ideal_actuator") if n in variants] or [next(iter(variants))]
    window = min(SMOKE_RADAU_WINDOW_S, res.duration_s) if smoke else res.duration_s
    n_ref = int(round(window / res.base_step_s))
    for name in ref_variants:
        ref = radau_reference(closed_by[name], traces_by[name], n_ticks=n_ref)
        tr = traces_by[name][: n_ref + 1]
        dr = np.abs(tr[:, COL["yaw_rate_rad_s"]] - ref["yaw_rate_rad_s"])
        dd = np.abs(tr[:, COL["wheel_angle_rad"]] - ref["road_wheel_angle_rad"])
        loop_wall = variants[name]["wall_time_s"] * n_ref / res.n_ticks
        radau[name] = {"window_s": window, "wall_time_s": ref["wall_time_s"],
                       "speed_ratio": ref["wall_time_s"] / loop_wall,
                       "max_abs_diff_yaw_rate_rad_s": float(dr.max()),
                       "max_abs_diff_road_wheel_angle_rad": float(dd.max()),
                       "time_of_max_yaw_rate_diff_s": float(np.argmax(dr) * res.base_step_s),
                       "within_1e-4": bool(dr.max() <= 1e-4 and dd.max() <= 1e-4)}
    return radau


def _python_control(res, timed: VariantTimings, smoke: bool) -> dict[str, Any]:
    """python-control's response of :data:`NLSYS_VARIANT` (else the first SIL variant) against the loop."""

    variants = timed.variants
    nl_variant = NLSYS_VARIANT if NLSYS_VARIANT in variants else next(
        (n for n, x in variants.items() if x["actuator"] == "sil"), None)
    nlsys: dict[str, Any] = {"variant": nl_variant}
    if nl_variant is None:
        return nlsys
    shot = float(res.shot_times_s[0]) if len(res.shot_times_s) else math.inf
    window = min(SMOKE_NLSYS_WINDOW_S if smoke else shot + NLSYS_AFTER_SHOT_S, res.duration_s)
    n_nl = round(window / res.base_step_s)
    nl = nlsys_response(res, timed.closed[nl_variant], timed.traces[nl_variant], n_nl)
    tr = timed.traces[nl_variant][: n_nl + 1]
    dr = np.abs(tr[:, COL["yaw_rate_rad_s"]] - nl["yaw_rate_rad_s"])
    dd = np.abs(tr[:, COL["wheel_angle_rad"]] - nl["road_wheel_angle_rad"])
    loop_wall = variants[nl_variant]["wall_time_s"] * n_nl / res.n_ticks
    nlsys.update({"window_s": window, "includes_shot": window > shot,
                  "wall_time_s": nl["wall_time_s"], "inputs_build_s": nl["inputs_build_s"],
                  "time_points": nl["time_points"], "loop_wall_time_s": loop_wall,
                  "speed_ratio": nl["wall_time_s"] / loop_wall,
                  "max_abs_diff_yaw_rate_rad_s": float(dr.max()),
                  "max_abs_diff_road_wheel_angle_rad": float(dd.max()),
                  "method": "control.input_output_response, solve_ivp LSODA rtol 1e-9 atol 1e-10 max_step h/4, "
                            "the loop's held armature voltage (ZOH) and recoil loads on an h/10 grid as inputs"})
    return nlsys


def _machine() -> dict[str, Any]:
    import numba
    import scipy

    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "scipy": scipy.__version__}


def run_bench(smoke: bool = False, workers: int = 2, cold_compile: bool | None = None) -> dict[str, Any]:
    """Every measurement of the module docstring, in that order; returns the JSON document of ``foma bench``.

    ``cold_compile`` (default: not ``smoke``) adds the cold compilation in a subprocess.
    """
    from scenarios.apps.progress import Steps

    res, path, data = _scenario(smoke)
    with Steps(6, "foma bench", unit="stage") as progress:
        with progress.step(f"variants ({len(res.variants)}, build, compile, best of the repeats)"):
            timed = time_variants(res, smoke)
        with progress.step("compile cost"):
            compile_info = _compile_info(timed.first_call_s, cold_compile if cold_compile is not None else not smoke)
        with progress.step("Radau reference"):
            radau = _radau_variants(res, timed, smoke)
        with progress.step("python-control input_output_response"):
            nlsys = _python_control(res, timed, smoke)
        with progress.step("HIL per-tick compute"):
            hil = hil_per_tick(SMOKE_HIL_CYCLES if smoke else HIL_CYCLES)
        with progress.step("sweep throughput"):
            throughput = _throughput(data, path, smoke, workers)
    return {
        "foma_bench_version": 1,
        "smoke": smoke,
        "machine": _machine(),
        "scenario": {"name": res.scenario.name, "file": str(path), "duration_s": res.duration_s,
                     "base_step_s": res.base_step_s, "plant_substeps": res.scenario.actuator.substeps,
                     "overrides": SMOKE_OVERRIDES if smoke else {}},
        "variants": timed.variants,
        "compile": compile_info,
        "radau_reference": {"method": "scipy solve_ivp Radau, per-tick restart with the loop's held discrete "
                                      "inputs (SIL: armature voltage; ideal: road-wheel command), aligning moment "
                                      "coupled continuously",
                            "rtol": RADAU_RTOL, "variants": radau},
        "python_control": nlsys,
        "hil_per_tick": hil,
        "sweep_throughput": throughput,
        "not_measured": ["paced 1 kHz lateness and overruns (foma hil --duration 4; hil/NOTES.md)"],
    }


def format_bench(b: dict[str, Any]) -> str:
    sc = b["scenario"]
    lines = [f"foma bench{' (smoke)' if b['smoke'] else ''}: {sc['name']}, {sc['duration_s']:g} s at "
             f"{sc['base_step_s'] * 1e3:g} ms, {b['machine']['cpu_count']} CPU(s), {b['machine']['processor']}",
             f"{'variant':<16}{'wall ms':>10}{'cpu ms':>9}{'RTF':>9}{'us/tick':>9}{'build s':>9}"]
    for name, v in b["variants"].items():
        lines.append(f"{name:<16}{v['wall_time_s'] * 1e3:>10.1f}{v['cpu_time_s'] * 1e3:>9.1f}"
                     f"{v['real_time_factor']:>9.1f}{v['us_per_tick']:>9.2f}{v['build_s']:>9.2f}")
    lines.append("(best of the repeats; wall = perf_counter, cpu = this thread's CPU time, which leaves out "
                 "time other processes hold the core)")
    c = b["compile"]
    cold = "n/a" if c["cold_compile_s"] is None else f"{c['cold_compile_s']:.1f} s"
    lines.append(f"compile: first call {c['first_call_in_process_s']:.2f} s (numba cache hits "
                 f"{c['numba_cache_hits']}), cold {cold}")
    for name, r in b["radau_reference"]["variants"].items():
        lines.append(f"Radau reference {name} over {r['window_s']:g} s: {r['wall_time_s']:.1f} s "
                     f"({r['speed_ratio']:.0f}x the loop), max |dr| "
                     f"{r['max_abs_diff_yaw_rate_rad_s']:.2e} rad/s, max |d delta| "
                     f"{r['max_abs_diff_road_wheel_angle_rad']:.2e} rad (<= 1e-4: "
                     f"{'yes' if r['within_1e-4'] else 'NO'})")
    p = b["python_control"]
    if p.get("variant") is not None:
        lines.append(f"python-control input_output_response on as_nlsys ({p['variant']}) over {p['window_s']:g} s"
                     f"{' incl. the shot' if p['includes_shot'] else ''}: {p['wall_time_s']:.2f} s "
                     f"({p['speed_ratio']:.0f}x the loop; inputs {p['inputs_build_s']:.2f} s), max |dr| "
                     f"{p['max_abs_diff_yaw_rate_rad_s']:.2e} rad/s, max |d delta| "
                     f"{p['max_abs_diff_road_wheel_angle_rad']:.2e} rad")
    hl = b["hil_per_tick"]
    lines.append(f"HIL per-tick compute ({hl['scenario']} {hl['variant']}, {hl['cycles']} unpaced cycles, "
                 f"{hl['bus']}, gc frozen{', armed' if hl['armed'] else ', NOT ARMED'}), us p50/p99/max:")
    for clock, label in (("wall", "wall clock"), ("cpu", "thread CPU")):
        c = hl[clock]
        lines.append(f"  {label:<11}" + "  ".join(
            f"{part} {c[part]['p50_us']:.1f}/{c[part]['p99_us']:.1f}/{c[part]['max_us']:.0f}"
            for part in ("host_cycle", "rig_tick", "whole_cycle")))
    nz = hl["machine_noise_reference"]
    lines.append(f"  machine noise: a fixed ~{nz['p50_us']:.0f} us Python workload timed alike has p99/p50 "
                 f"{nz['p99_over_p50']:.2f} (1 on a quiet core)")
    t = b["sweep_throughput"]
    lines.append(f"sweep throughput: {t['runs']} run(s) of {t['duration_s']:g} s ({t['variant']}) on {t['workers']} "
                 f"worker(s) in {t['wall_time_s']:.1f} s = {t['runs_per_s']:.2f} runs/s")
    lines.append("not measured: " + "; ".join(b["not_measured"]))
    return "\n".join(lines)


def _written_by_bench(path: Path) -> bool:
    """True when ``path`` is a JSON file ``foma bench`` wrote (the only kind ``--json`` replaces)."""
    from scenarios.outputs.runfolder import json_written_by

    return json_written_by(path, "foma bench")


def cmd_bench(json_path: str | None = None, smoke: bool = False, workers: int = 2) -> int:
    if workers < 1:
        raise ParameterError("--workers: at least 1")
    if json_path:
        from scenarios.outputs.files import check_output_location

        check_output_location(Path(json_path), directory=False, option="--json", owned=_written_by_bench)
    b = run_bench(smoke=smoke, workers=workers)
    print(format_bench(b))
    if json_path:
        from scenarios.outputs.files import _clean, atomic_output

        target = Path(json_path)
        with atomic_output(target, option="--json", owned=_written_by_bench) as tmp:
            doc = {"written_by": "foma bench", **_clean(b)}
            tmp.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        print(f"wrote {target}")
    return 0 if all(math.isfinite(v["wall_time_s"]) for v in b["variants"].values()) else 1
