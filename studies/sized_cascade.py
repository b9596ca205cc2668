"""Design of the ``sized`` cascade (``steering/presets/control_sized.yaml``) for the vehicle-sized steerings.

Run ``python -m studies.sized_cascade`` (about 4 minutes on 2 cores, 200 evaluations) to re-run the design from the
paper's cascade structure and print its figures; ``--check`` only prints the figures of the bundled
preset (10 s).

Structure (fixed): the paper's cascade (``steering/control.py``), ideal-form PIDs, derivative on the
measurement through a first-order filter of ``DERIVATIVE_FILTER_S``. Free: inner P, I, D and outer
P, I, D (6 gains, log-scaled). Cases: the four sized steerings (:data:`steering.sizing.SIZED_VEHICLES`)
under their vehicle's aligning stiffness at 40 km/h (weight 1) and unloaded (weight 0.3), each with
the loaded-actuator loop of ``steering.capability`` (exact sensors, 4 RK4 sub-steps per 1 ms tick).
Cost per case: 10 per 10 ms of 1 deg 10-90 % rise beyond 80 ms; overshoot beyond 4 % (points) for
0.5, 1, 2, 4 deg steps; 20 x the share of ticks at the voltage rail for the 0.5 and 1 deg steps; the
2 % settling time (5 when not settled in 2 s); 5 per volt of motor-voltage RMS beyond 1 V under a
200 Hz white command noise of 3e-4 rad (the FOMA LQR command's noise on the flagship's straight
driving with the scenario's sensor noise). Design cost: worst case plus 0.1 x the sum (Nelder-Mead
from the gains below).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.optimize import minimize

from steering import capability as SC
from steering.sizing import SIZED_VEHICLES, demand, sized_params
from steering.tracking_config import load_control_preset

DERIVATIVE_FILTER_S = 0.005
#: inner p, i_per_s, d_s; outer p, i_per_s, d_s: where the search starts (the previous design's optimum)
START = (6.369, 0.5035, 0.08616, 14.12, 1.728, 0.007434)
STEPS_DEG = (0.5, 1.0, 2.0, 4.0)
NOISE_RAD = 3e-4
WINDOW_S = 2.0
SUBSTEPS = 4


def cases() -> list[tuple[str, object, float, float]]:
    """(name, plant numeric, aligning stiffness [N m/rad], weight) of every design case."""
    out = []
    for name in SIZED_VEHICLES:
        plant = sized_params(name).numeric()
        out.append((name, plant, demand(name).aligning_stiffness_nm_per_rad, 1.0))
        out.append((f"{name} unloaded", plant, 0.0, 0.3))
    return out


def cascade(gains, plant_params) -> object:
    """The cascade numeric of ``gains`` (ideal form) on the sized plant's motor and ratio."""
    base = load_control_preset("sized")[0].numeric(plant_params)
    ip, ii, idd, op, oi, od = gains
    return base._replace(inner_kp=ip, inner_ki=ip * ii, inner_kd=ip * idd, outer_kp=op, outer_ki=op * oi,
                         outer_kd=op * od, derivative_filter_s=DERIVATIVE_FILTER_S)


def noise_command() -> np.ndarray:
    """1.5 s of 200 Hz white command noise held over 1 ms ticks [rad] (seeded)."""
    return np.repeat(np.random.default_rng(0).normal(0.0, NOISE_RAD, 300), 5)


def case_figures(c, plant, k_al: float) -> tuple[list, float]:
    """(step figures of :data:`STEPS_DEG`, motor-voltage RMS under the command noise [V])."""
    steps = [SC.step_figures(math.radians(s), k_al, plant, c, SUBSTEPS, window_s=WINDOW_S) for s in STEPS_DEG]
    noise = noise_command()
    _, volts = SC._run(noise, np.zeros(noise.size), k_al, plant, c, SUBSTEPS)
    return steps, float(np.sqrt(np.mean(volts[200:] ** 2)))


def case_cost(steps, noise_rms_v: float) -> float:
    """The design cost of one case (module docstring)."""
    cost = 0.0
    for s in steps:
        if abs(math.degrees(s.step_rad) - 1.0) < 1e-9:
            cost += 10.0 * max(0.0, (s.rise_time_10_90_s or 1.0) - 0.08) / 0.01
        cost += max(0.0, s.overshoot_pct - 4.0)
        if math.degrees(s.step_rad) <= 1.0 + 1e-9:
            cost += 20.0 * s.rail_share
        cost += 5.0 if s.settling_time_2pct_s is None else s.settling_time_2pct_s
    return cost + 5.0 * max(0.0, noise_rms_v - 1.0)


def design_cost(gains, all_cases, plant_params, verbose: bool = False) -> float:
    costs = []
    for name, plant, k_al, weight in all_cases:
        steps, noise = case_figures(cascade(gains, plant_params), plant, k_al)
        costs.append(weight * case_cost(steps, noise))
        if verbose:
            print(f"{name:24}", "  ".join(f"{math.degrees(s.step_rad):g} deg: rise {_ms(s.rise_time_10_90_s)}, "
                                           f"overshoot {s.overshoot_pct:.1f} %" for s in steps),
                  f"  noise {noise:.2f} V rms")
    return max(costs) + 0.1 * sum(costs)


def _ms(value: float | None) -> str:
    return "n/a" if value is None else f"{value * 1e3:.0f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only the figures of the bundled preset")
    args = parser.parse_args()
    from steering.parameters import load_plant_preset

    plant_params = load_plant_preset(SIZED_VEHICLES[0])[0]
    all_cases = cases()
    preset = load_control_preset("sized")[0]
    bundled = (preset.inner.p, preset.inner.i_per_s, preset.inner.d_s, preset.outer.p, preset.outer.i_per_s,
               preset.outer.d_s)
    if not args.check:
        t0 = time.perf_counter()
        res = minimize(lambda lx: design_cost(np.exp(lx), all_cases, plant_params), np.log(START),
                       method="Nelder-Mead", options={"maxfev": 400, "xatol": 1e-3, "fatol": 1e-3})
        print(f"optimum after {res.nfev} evaluations ({time.perf_counter() - t0:.0f} s): cost {res.fun:.3f}, gains",
              ", ".join(f"{g:.4g}" for g in np.exp(res.x)))
    print("bundled preset", ", ".join(f"{g:g}" for g in bundled))
    print(f"cost {design_cost(bundled, all_cases, plant_params, verbose=True):.3f}")


if __name__ == "__main__":
    main()
