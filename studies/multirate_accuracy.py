"""Accuracy and cost of the multirate vehicle step against the single-rate loop and the Radau reference.

``python -m studies.multirate_accuracy [SCENARIO] [--variant NAME] [--window-s S]`` (default the flagship's
foma_mpc over the first 2.6 s) runs the variant's loop single-rate (one vehicle step per tick), multirate
(the default) and multirate without its run-time refinement (``aligning_tolerance_nm`` infinite), and
prints for each the vehicle steps per tick, the largest difference of yaw rate [rad/s], road-wheel angle
[rad] and heading [rad] against the single-rate loop over the run, and max |dr| and max |d delta| against
:func:`scenarios.runtime.radau.radau_reference` (rtol 1e-10, the loop's own held voltages) over the window.
The Radau reference takes about a minute per second of simulated time.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from scenarios.core.jit import njit
from scenarios.runtime import loop as L
from scenarios.runtime.columns import COL, N_COLUMNS
from scenarios.runtime.compose import build_closed_loop
from scenarios.runtime.radau import radau_reference
from scenarios.runtime.resolve import load_resolved

COMPARED = ("yaw_rate_rad_s", "wheel_angle_rad", "heading_rad")


@njit
def run_counting_steps(loop, traces):
    """Run ``loop`` into ``traces``; returns the vehicle RK4 steps it took."""
    ws = L.loop_workspace(loop)
    L.loop_start(loop, ws)
    for k in range(loop.n_ticks + 1):
        L.loop_tick(k, loop, ws, traces)
    return ws.scalars[L.SV_VEHICLE_STEPS]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="broadside_105mm_8x8")
    parser.add_argument("--variant", default="foma_mpc")
    parser.add_argument("--window-s", type=float, default=2.6, help="Radau window from time zero [s] (0: none)")
    args = parser.parse_args()
    res = load_resolved(args.scenario)
    variant = next(v for v in res.variants if v.name == args.variant)
    n_radau = min(int(round(args.window_s / res.base_step_s)), res.n_ticks)
    cache: dict = {}
    single = None
    for label, kw in (("single-rate", {"vehicle_ticks": 1}), ("multirate", {}),
                      ("multirate, no refinement", {"aligning_tolerance_nm": math.inf})):
        closed = build_closed_loop(res, variant, cache, **kw)
        traces = np.empty((closed.n_ticks + 1, N_COLUMNS))
        steps = run_counting_steps(closed.loop, traces)
        single = traces if single is None else single
        diffs = " ".join(f"{c} {np.abs(traces[:, COL[c]] - single[:, COL[c]]).max():.2e}" for c in COMPARED)
        line = f"{label:26s} {steps / closed.n_ticks:.3f} steps/tick; against single-rate {diffs}"
        if n_radau > 0:
            ref = radau_reference(closed, traces, n_ticks=n_radau)
            dr = np.abs(traces[: n_radau + 1, COL["yaw_rate_rad_s"]] - ref["yaw_rate_rad_s"]).max()
            dd = np.abs(traces[: n_radau + 1, COL["wheel_angle_rad"]] - ref["road_wheel_angle_rad"]).max()
            line += f"; Radau 0-{n_radau * res.base_step_s:g} s max|dr| {dr:.2e} max|d delta| {dd:.2e}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
