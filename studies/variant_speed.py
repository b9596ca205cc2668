"""Wall time of the compiled loop per variant of one scenario: best of 5 runs in one process, after compiling.

``python -m studies.variant_speed [SCENARIO] [--vehicle-ticks M]`` (default the flagship, its own vehicle
step; ``--vehicle-ticks 1``: the single-rate loop) prints ms per simulated run and the real-time factor; the
closed loops are built once (identification and plans are not timed). ``foma bench`` measures the same
and more, round-robin over the variants (about 10 min).
"""

from __future__ import annotations

import argparse
import sys
import time

from scenarios.runtime.compose import build_closed_loop, compile_loop, simulate
from scenarios.runtime.resolve import load_resolved

ROUNDS = 5


def best_simulate_s(closed, rounds: int = ROUNDS, clock=time.perf_counter) -> float:
    """Best of ``rounds`` runs of the compiled ``closed`` loop [s] on ``clock`` (compiled first)."""
    compile_loop(closed)
    best = float("inf")
    for _ in range(rounds):
        t0 = clock()
        simulate(closed)
        best = min(best, clock() - t0)
    return best


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="broadside_105mm_8x8")
    parser.add_argument("--vehicle-ticks", type=int, default=None,
                        help="the vehicle's coarse step in base ticks (1: single-rate; default: the scenario's)")
    args = parser.parse_args(argv)
    res = load_resolved(args.scenario)
    cache: dict = {}
    for variant in res.variants:
        best = best_simulate_s(build_closed_loop(res, variant, cache, vehicle_ticks=args.vehicle_ticks))
        print(f"{variant.name:16s} {best * 1e3:6.1f} ms per {res.duration_s:g} s "
              f"({res.duration_s / best:.0f}x real time)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
