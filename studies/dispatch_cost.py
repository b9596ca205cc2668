"""Cost of numba's dispatcher against a bound entry point for the HIL host's loop tick.

``python -m studies.dispatch_cost [--ticks N]`` builds ``hil_broadside_demo``'s ``foma_ff`` for the rig,
then times :func:`scenarios.runtime.loop.loop_tick` called through its dispatcher (argument typing
on every call) and through :func:`hil.fastcall.bind_trailing` (typed once), best of five rounds.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hil.fastcall import bind_trailing
from scenarios.runtime import loop as L
from scenarios.runtime.columns import N_COLUMNS
from scenarios.runtime.compose import build_closed_loop
from scenarios.runtime.resolve import load_resolved


def per_call_s(call, ticks: int, rounds: int = 5) -> float:
    """Best mean wall time [s] of ``call(k)`` over ``ticks`` consecutive ticks, of ``rounds`` rounds."""
    best = float("inf")
    k = 1
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(ticks):
            call(k)
            k += 1
        best = min(best, (time.perf_counter() - t0) / ticks)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.dispatch_cost", description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=1000)
    args = ap.parse_args(argv)
    res = load_resolved("hil_broadside_demo")
    variant = next(v for v in res.variants if v.name == "foma_ff")
    loop = build_closed_loop(res, variant, {}, actuator="rig").loop
    ws = L.loop_workspace(loop)
    L.loop_start(loop, ws)
    traces = np.full((loop.n_ticks + 1, N_COLUMNS), np.nan)
    L.loop_tick(0, loop, ws, traces)
    bound = bind_trailing(L.loop_tick, (0,), loop, ws, traces)
    ticks = min(args.ticks, (loop.n_ticks - 1) // 10)
    dispatched = per_call_s(lambda k: L.loop_tick(k, loop, ws, traces), ticks)
    direct = per_call_s(bound, ticks)
    print(f"loop_tick through the dispatcher {dispatched * 1e6:.1f} us, bound entry point {direct * 1e6:.1f} us "
          f"(best of 5 x {ticks} ticks)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
