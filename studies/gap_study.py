"""What the wait of a paced loop does to the next HIL cycle (the table in ``hil/NOTES.md``).

``python -m studies.gap_study [--cycles N]`` times the host cycle and the rig tick of ``foma bench``'s HIL
measurement (the set-up of :func:`scenarios.apps.bench.hil_bench_case`, cycles on tick time, no pacing,
garbage collector frozen) with an untimed gap before each cycle: none; a Python busy-wait (what ``foma hil
--spin-ms`` does); a compiled arithmetic loop that touches no memory; a sleep. If the cycle is slower
after a gap in which this process touched nothing, its state (caches, predictors) decayed while it waited.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from hil.realtime import gc_paused
from scenarios.apps.bench import hil_bench_case
from scenarios.apps.hil import build_setup
from scenarios.core.jit import njit

#: (label, gap in µs, kind); the first row is repeated last to show the drift of the machine
GAPS = (("none", 0, "none"), ("Python spin 200 us", 200, "python"), ("Python spin 800 us", 800, "python"),
        ("compiled ALU loop 800 us", 800, "compiled"), ("sleep 800 us", 800, "sleep"), ("none (again)", 0, "none"))


@njit
def _alu(n: int) -> float:
    """``n`` floating-point additions that touch no memory (not reassociated: no fast-math)."""
    s = 0.0
    for i in range(n):
        s += i * 1e-9
    return s


def _alu_steps_per_us() -> float:
    _alu(10)
    t0 = time.perf_counter_ns()
    _alu(2_000_000)
    return 2_000_000 / ((time.perf_counter_ns() - t0) * 1e-3)


def _gap(us: int, kind: str):
    if kind == "none":
        return None
    ns = us * 1000
    clock = time.perf_counter_ns
    if kind == "python":
        def wait():
            end = clock() + ns
            while clock() < end:
                pass
    elif kind == "compiled":
        steps = int(us * _alu_steps_per_us())

        def wait():
            _alu(steps)
    else:
        def wait():
            time.sleep(ns * 1e-9)
    return wait


def time_cycles(host_half, rig_half, n_cycles: int, done: Callable[[], bool], gap=None) -> np.ndarray:
    """Wall time [ns] of each cycle's host and rig half, (cycles run, 2); ``gap()`` runs untimed before each cycle.

    The halves are called as ``half(k, None)`` (tick time), cycles 0..n_cycles-1 until ``done()``.
    """
    wall = np.zeros((n_cycles, 2), dtype=np.int64)
    clock = time.perf_counter_ns
    k = 0
    with gc_paused():
        while k < n_cycles and not done():
            if gap is not None:
                gap()
            w0 = clock()
            host_half(k, None)
            w1 = clock()
            rig_half(k, None)
            wall[k] = w1 - w0, clock() - w1
            k += 1
    return wall[:k]


def gap_row(n_cycles: int, gap) -> dict[str, dict[str, float]]:
    """p50/p99 [us] of host cycle and rig tick over ``n_cycles`` cycles of a fresh set-up, ``gap`` before each."""
    res, closed, cfg, opts = hil_bench_case(n_cycles)
    setup = build_setup(res, closed, cfg, opts)
    try:
        wall = time_cycles(setup.host_half, setup.rig_half, setup.n_cycles, lambda: setup.host.done, gap)
    finally:
        setup.close()
    return {part: {"p50_us": float(np.percentile(wall[:, i], 50)) * 1e-3,
                   "p99_us": float(np.percentile(wall[:, i], 99)) * 1e-3}
            for i, part in enumerate(("host_cycle", "rig_tick"))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.gap_study", description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=2000, help="cycles per row (default 2000)")
    args = ap.parse_args(argv)
    print("| gap before each cycle | host cycle p50 / p99 µs | rig tick p50 / p99 µs |")
    print("|---|---:|---:|")
    for label, us, kind in GAPS:
        out = gap_row(args.cycles, _gap(us, kind))
        h, r = out["host_cycle"], out["rig_tick"]
        print(f"| {label} | {h['p50_us']:.1f} / {h['p99_us']:.1f} | {r['p50_us']:.1f} / {r['p99_us']:.1f} |",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
