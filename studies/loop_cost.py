"""Where a tick of the compiled loop goes: the per-tick cost split into its components.

``python -m studies.loop_cost [SCENARIO] [--variants A,B] [--reps N] [--vehicle-ticks M]`` (default the
flagship's foma_mpc, driver_only and ideal_actuator; the scenario's vehicle step) runs each variant's loop
up to a few sample ticks (before, during and after the shot) and there times, in compiled loops restoring
the state before each repetition (best of five rounds, averaged over the sample ticks):

- the vehicle's RK4 step (firing loads and ``evaluate_into`` at stage 1, three ``derivatives_into``)
  times the run's vehicle steps per base tick (counted over a run: 1 single-rate, about 0.25 multirate on
  the flagship), and its two derivative calls on their own;
- the dense output of the rows inside the multirate's coarse steps (:func:`scenarios.runtime.loop.fill_step_rows`
  over one coarse step) times their share of the run;
- the steering plant over one base step (one ``plant_advance``, SIL only);
- the steering cascade tick (SIL), per base tick at its period;
- the reference model, :func:`foma_control.runtime.reference_tick` averaged over one reference step;
- the driver tick and the FOMA tick (errors and controller step), per base tick at their periods;

then the whole tick (the run's time over its ticks, best of five) and the rest (trace row,
sensors, dispatch: whole minus the components). A benchmark, not a test: the figures depend on the
machine and its load. Times are the thread's CPU time (``time.thread_time``), less sensitive than wall
time to the other processes on a shared machine (the load average is printed); ``studies.variant_speed``
gives the wall time.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from foma_control.driver import driver_step
from foma_control.runtime import controller_step, fill_errors, reference_tick
from scenarios.core.jit import njit
from scenarios.runtime import loop as L
from scenarios.runtime.columns import N_COLUMNS
from scenarios.runtime.compose import build_closed_loop
from scenarios.runtime.coupling import vehicle_inputs_into
from scenarios.runtime.resolve import load_resolved
from steering import plant as SP
from steering.actuator import controller_tick, plant_advance
from studies.variant_speed import best_simulate_s
from vehicle import model as VM

DEFAULT_VARIANTS = ("foma_mpc", "driver_only", "ideal_actuator")
#: sample ticks as fractions of the run (the flagship's shot is at 2 s of 10 s)
SAMPLE_FRACTIONS = (0.1, 0.2005, 0.21, 0.5)
ROUNDS = 5
STEPS_PER_TICK = "vehicle steps per tick"
#: the SIL loop's speed target in times real time (scenarios/NOTES.md, speed): a tick within base_step_s / TARGET_RTF
TARGET_RTF = 200.0


@njit
def _start(loop):
    ws = L.loop_workspace(loop)
    L.loop_start(loop, ws)
    return ws


@njit
def _advance(loop, ws, traces, k_from, k_to):
    for k in range(k_from, k_to):
        L.loop_tick(k, loop, ws, traces)


@njit
def _vehicle_rk4(loop, ws, k, reps):
    """``reps`` vehicle RK4 steps from the state at tick ``k`` (restored before each)."""
    x0 = ws.vehicle_state.copy()
    h = loop.step_s
    t = k * h
    p = loop.vehicle_params[int(ws.scalars[L.SV_SEGMENT])]
    delta = ws.actuator.x[SP.X_ROAD_WHEEL_ANGLE]
    for _ in range(reps):
        ws.vehicle_state[:] = x0
        vehicle_inputs_into(t, ws.vehicle_state[VM.HEADING], delta, loop.recoil, loop.turret, ws.loads,
                            ws.vehicle_input)
        VM.evaluate_into(t, ws.vehicle_state, ws.vehicle_input, p, ws.k1, ws.vehicle_output)
        L.vehicle_rk4_rest(t, h, delta, delta, loop.recoil, loop.turret, p, ws)
    ws.vehicle_state[:] = x0


@njit
def _dense_rows(loop, ws, traces, k, m, reps):
    """``reps`` fills of the ``m - 1`` rows inside a step of ``m`` ticks from tick ``k`` (state unchanged)."""
    for _ in range(reps):
        L.fill_step_rows(traces, k, k + m, ws.k1, ws.scalars[L.SV_ALIGNING], True, loop, ws)


@njit
def _vehicle_calls(loop, ws, reps, with_outputs):
    """``reps`` calls of ``evaluate_into`` (``with_outputs``) or ``derivatives_into`` at the current state."""
    p = loop.vehicle_params[int(ws.scalars[L.SV_SEGMENT])]
    acc = 0.0
    for _ in range(reps):
        if with_outputs:
            VM.evaluate_into(0.0, ws.vehicle_state, ws.vehicle_input, p, ws.k2, ws.vehicle_output_scratch)
        else:
            VM.derivatives_into(0.0, ws.vehicle_state, ws.vehicle_input, p, ws.k2, ws.vehicle_output_scratch)
        acc += ws.k2[VM.YAW_RATE]
    return acc


@njit
def _plant_step(loop, ws, reps):
    """``reps`` steering-plant base steps (one call; the loop's ticks that hold a vehicle step's mid-point
    take two halves) from the current state (restored before each)."""
    x0 = ws.actuator.x.copy()
    h = loop.step_s
    voltage = ws.scalars[L.SV_VOLTAGE]
    moment = ws.scalars[L.SV_ALIGNING_PREV]
    for _ in range(reps):
        ws.actuator.x[:] = x0
        plant_advance(ws.actuator, loop.plant, voltage, moment, h, loop.substeps)
    ws.actuator.x[:] = x0


@njit
def _cascade_tick(loop, ws, reps):
    s0 = ws.actuator.s.copy()
    d0 = ws.actuator.delay.copy()
    x = ws.actuator.x
    command = ws.io[L.IO_COMMAND]
    acc = 0.0
    for _ in range(reps):
        ws.actuator.s[:] = s0
        ws.actuator.delay[:] = d0
        v, _, _ = controller_tick(ws.actuator, command, x[SP.X_ROAD_WHEEL_ANGLE], x[SP.X_COLUMN_ANGLE], loop.cascade)
        acc += v
    ws.actuator.s[:] = s0
    ws.actuator.delay[:] = d0
    return acc


@njit
def _reference_step(loop, ws, k0, reps):
    """``reps`` reference steps of ``ticks`` base ticks each from reference tick ``k0`` (state restored)."""
    xr0 = ws.reference_state.copy()
    rn = loop.reference
    p = loop.vehicle_params[int(ws.scalars[L.SV_SEGMENT])]
    speed = ws.vehicle_state[VM.FORWARD_SPEED]
    angle = ws.scalars[L.SV_DRIVER_ANGLE]
    acc = 0.0
    for _ in range(reps):
        ws.reference_state[:] = xr0
        for j in range(rn.ticks):
            v, r, w = reference_tick(k0 + j, ws.reference_state, ws.reference_kinematics, rn, p, angle, speed,
                                     ws.reference_scratch)
            acc += r
    ws.reference_state[:] = xr0
    return acc


@njit
def _driver_tick(loop, ws, k, reps):
    st0 = ws.driver_state.copy()
    de0 = ws.driver_delay.copy()
    xv = ws.vehicle_state
    acc = 0.0
    for _ in range(reps):
        ws.driver_state[:] = st0
        ws.driver_delay[:] = de0
        acc += driver_step(k * loop.step_s, xv[VM.WORLD_X], xv[VM.WORLD_Y], xv[VM.HEADING], xv[VM.FORWARD_SPEED],
                           loop.driver, ws.driver_state, ws.driver_delay)
    ws.driver_state[:] = st0
    ws.driver_delay[:] = de0
    return acc


@njit
def _foma_tick(loop, ws, k, reps):
    xc0 = ws.controller_state.copy()
    xv = ws.vehicle_state
    kin = ws.reference_kinematics
    j = k // loop.foma_ticks
    acc = 0.0
    for _ in range(reps):
        ws.controller_state[:] = xc0
        fill_errors(ws.errors, xv[VM.LATERAL_VELOCITY], xv[VM.YAW_RATE], xv[VM.HEADING], xv[VM.WORLD_X],
                    xv[VM.WORLD_Y], ws.actuator.x[SP.X_ROAD_WHEEL_ANGLE], 0.0, 0.0, 0.0, kin)
        out, _ = controller_step(ws.controller_state, ws.errors, j, ws.scalars[L.SV_CORRECTION], loop.controller,
                                 ws.controller_scratch)
        acc += out
    ws.controller_state[:] = xc0
    return acc


def best_per_call_s(call, reps: int) -> float:
    """Best mean thread CPU time [s] of one repetition of ``call(reps)`` over :data:`ROUNDS` rounds (compiled first)."""
    call(1)
    best = float("inf")
    for _ in range(ROUNDS):
        t0 = time.thread_time()
        call(reps)
        best = min(best, (time.thread_time() - t0) / reps)
    return best


def vehicle_steps_taken(loop) -> int:
    """Vehicle RK4 steps of a whole run of ``loop`` (the schedule with the loop's own refinements)."""
    ws = _start(loop)
    _advance(loop, ws, np.zeros((loop.n_ticks + 1, N_COLUMNS)), 0, loop.n_ticks + 1)
    return int(ws.scalars[L.SV_VEHICLE_STEPS])


def at_tick(loop, ws, traces, k: int, reps: int, n_steps: int) -> dict[str, float]:
    """Per-base-tick cost [s] of each component at the state of tick ``k`` (``ws``, a reference tick); the run
    takes ``n_steps`` vehicle steps."""
    rt = loop.reference.ticks
    m = int(loop.vehicle_steps.max())
    inside_share = (loop.n_ticks - n_steps) / (loop.n_ticks + 1)
    row = {
        "vehicle RK4 (4 evaluations)": best_per_call_s(lambda r: _vehicle_rk4(loop, ws, k, r), reps)
        * n_steps / loop.n_ticks,
        "dense output (rows inside steps)": 0.0 if m == 1 else
        best_per_call_s(lambda r: _dense_rows(loop, ws, traces, k, m, r), max(reps // m, 1)) / (m - 1) * inside_share,
        "reference model": best_per_call_s(lambda r: _reference_step(loop, ws, k, r), max(reps // rt, 1)) / rt,
        "driver": best_per_call_s(lambda r: _driver_tick(loop, ws, k, r), reps) / loop.driver_ticks,
        "FOMA errors + controller": best_per_call_s(lambda r: _foma_tick(loop, ws, k, r), reps) / loop.foma_ticks,
        "  vehicle evaluate_into (1 call)": best_per_call_s(lambda r: _vehicle_calls(loop, ws, r, True), reps),
        "  vehicle derivatives_into (1 call)": best_per_call_s(lambda r: _vehicle_calls(loop, ws, r, False), reps),
    }
    if loop.actuator_kind == L.ACTUATOR_SIL:
        row["steering plant (substeps RK4)"] = best_per_call_s(lambda r: _plant_step(loop, ws, r), reps)
        row["steering cascade"] = best_per_call_s(lambda r: _cascade_tick(loop, ws, r), reps) / loop.actuator_ticks
    return row


def split(closed, reps: int) -> dict[str, float]:
    """Per-base-tick cost [s] of each component of ``closed``'s loop, averaged over the sample ticks."""
    loop = closed.loop
    n = loop.n_ticks
    rt = loop.reference.ticks
    rows: list[dict[str, float]] = []
    n_steps = vehicle_steps_taken(loop)
    for fraction in SAMPLE_FRACTIONS:
        ws = _start(loop)
        k = int(fraction * n) // rt * rt
        traces = np.zeros((n + 1, N_COLUMNS))
        _advance(loop, ws, traces, 0, k)
        rows.append(at_tick(loop, ws, traces, k, reps, n_steps))
    out = {name: float(np.mean([r[name] for r in rows])) for name in rows[0]}
    out["whole tick"] = best_simulate_s(closed, ROUNDS, time.thread_time) / (n + 1)
    out[STEPS_PER_TICK] = n_steps / n
    out["rest (trace row, sensors, dispatch)"] = out["whole tick"] - sum(
        v for name, v in out.items() if not name.startswith(" ") and name not in ("whole tick", STEPS_PER_TICK))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="broadside_105mm_8x8")
    parser.add_argument("--variants", default=",".join(DEFAULT_VARIANTS))
    parser.add_argument("--reps", type=int, default=2000)
    parser.add_argument("--vehicle-ticks", type=int, default=None,
                        help="the vehicle's coarse step in base ticks (1: single-rate; default: the scenario's)")
    args = parser.parse_args()
    res = load_resolved(args.scenario)
    wanted = args.variants.split(",")
    cache: dict = {}
    print(f"load average {os.getloadavg()[0]:.2f} (1 min); ns per base tick, best of {ROUNDS}, "
          f"mean over ticks at {', '.join(f'{f:g}' for f in SAMPLE_FRACTIONS)} of the run")
    for variant in res.variants:
        if variant.name not in wanted:
            continue
        figures = split(build_closed_loop(res, variant, cache, vehicle_ticks=args.vehicle_ticks), args.reps)
        whole = figures["whole tick"]
        steps = figures.pop(STEPS_PER_TICK)
        print(f"\n{variant.name}: {whole * 1e9:.0f} ns per tick ({whole * (res.n_ticks + 1) * 1e3:.1f} ms per run, "
              f"{steps:.3f} vehicle steps per tick; {res.base_step_s / whole:.0f}x real time, "
              f"target {TARGET_RTF:.0f}x: {res.base_step_s / TARGET_RTF * 1e9:.0f} ns per tick)")
        for name, value in figures.items():
            share = "" if name.startswith(" ") else f" {100 * value / whole:5.1f} %"
            print(f"  {name:38s} {value * 1e9:7.0f} ns{share}")


if __name__ == "__main__":
    main()
