"""Design of the ``hils`` cascade (``steering/presets/control_hils.yaml``) for the emulated paper rig.

Run ``python -m studies.rig_cascade`` to re-run the design (Nelder-Mead, a few minutes on 2 cores)
and print its figures; ``--check`` only prints the figures of the bundled preset.

Structure (fixed): the paper's cascade (``steering/control.py``): ideal-form PIDs, derivative on the
measurement through a first-order filter of ``derivative_filter_s``, clamping anti-windup on both
loops, the Karnopp compensation inside the inner loop's clamp. Free: inner P, I, D and outer P, I, D
(6 gains, log-scaled). Plant: the emulated rig ``paper_rig`` (backlash, link friction, encoders,
20 ms dead time), 10 RK4 sub-steps per 1 ms tick as in ``foma validate`` (with 4 the friction-band
crossings move the figures by several points). Cost (each term zero inside its target):

- the paper's HILS steps of 4.5 and 9 deg with compensation, on the rig's 720-count wheel encoder and
  on one four times finer: 10-90 % rise 0.38 / 0.43 s (1 per 10 ms off, 10 more per 10 ms beyond
  40 ms), overshoot 11.3 / 10.2 % (1 per point off, 20 more per point beyond 2), 2 % dead time beyond
  0.06 s (1 per 10 ms);
- the share of ticks at the supply rail in the periodic tracking runs beyond 5 % (1 per percent);
- the compensation's relative RMS benefit against the loop without it for square and sawtooth at 0.5 Hz
  below 10 % (3 per percent, 5 more per percent below 7 %); at 1 Hz it is reported only (MODEL_NOTES C8);
- an overshoot that is the loop's dynamics, not a hunting limit cycle: the peak later than 1.2 s after
  the step (1 per 10 ms), the wheel's motion over the last 1.5 s of the hold beyond 2 % of the step
  (2 per percent).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np
from scipy.optimize import minimize

from steering.experiments import ModeSetup, TrackingCase, case_metrics, mode_setup, rail_share
from steering.simulate import simulate_tracking

#: inner p, i_per_s, d_s; outer p, i_per_s, d_s (the search's start)
START = (20.0, 0.5, 0.03, 1.0, 2.0, 0.01)
PAPER_STEPS = {4.5: (0.38, 11.3), 9.0: (0.43, 10.2)}
FC_SIGNALS = (("square", 0.5), ("square", 1.0), ("sawtooth", 0.5), ("sawtooth", 1.0))
SEARCH_SUBSTEPS = 10
#: weight of one percent of compensation benefit short of 10 % (against 1 per 10 ms of rise)
FC_WEIGHT = 3.0
#: frequencies whose compensation benefit enters the cost: 0.5 Hz only. At 1 Hz no loop with the
#: paper's step response tracks better than a wheel that stays put (MODEL_NOTES C8), so the benefit
#: there is only reachable by making the uncompensated loop worse; it is reported, not optimised
COST_FC_FREQS_HZ = (0.5,)
STEP_DURATION_S = 10.0


def with_gains(setup: ModeSetup, gains) -> ModeSetup:
    ip, ii, idd, op, oi, od = (float(g) for g in gains)
    control = setup.control.model_copy(
        update={
            "inner": setup.control.inner.model_copy(update={"p": ip, "i_per_s": ii, "d_s": idd}),
            "outer": setup.control.outer.model_copy(update={"p": op, "i_per_s": oi, "d_s": od}),
        }
    )
    return dataclasses.replace(setup, control=control)


def finer_wheel_encoder(setup: ModeSetup, factor: float = 4.0) -> ModeSetup:
    s = setup.sensors
    return dataclasses.replace(setup, sensors=s._replace(wheel_counts_per_rev=factor * s.wheel_counts_per_rev))


def _run(setup: ModeSetup, case: TrackingCase, duration_s: float, substeps: int):
    dt = setup.control.sample_time_s
    t = np.arange(round(duration_s / dt)) * dt
    c = setup.control.numeric(setup.plant, compensate=setup.compensate)
    return simulate_tracking(case.reference(t), setup.plant.numeric(), c, setup.sensors, n_substeps=substeps)


def figures(gains, substeps: int = SEARCH_SUBSTEPS) -> dict:
    """Step figures (both encoders), rail shares and FC benefits of ``gains`` on the rig."""
    fc = with_gains(mode_setup("hils_fc"), gains)
    nofc = dataclasses.replace(fc, compensate=False)
    out = {"steps": {}, "rail_pct": {}, "fc_benefit_pct": {}, "rms": {}, "hold_motion_pct": {}, "peak_time_s": {}}
    for label, setup in (("720", fc), ("2880", finer_wheel_encoder(fc))):
        for amp in PAPER_STEPS:
            case = TrackingCase("step", amp)
            tr = _run(setup, case, STEP_DURATION_S, substeps)
            m = case_metrics(case, tr)
            out["steps"][(label, amp)] = (m["rise_time_10_90_s"], m["overshoot_pct"], m["dead_time_s"])
            progress = tr["wheel_angle_rad"] / math.radians(amp)
            t = tr["time_s"]
            hold = progress[t >= STEP_DURATION_S - 1.5]
            out["hold_motion_pct"][(label, amp)] = 100.0 * float(hold.max() - hold.min())
            out["peak_time_s"][(label, amp)] = float(t[np.argmax(progress)]) - 3.0
            out["rail_pct"][("step", amp, label)] = 100 * rail_share(setup, tr)
    for kind, f in FC_SIGNALS:
        case = TrackingCase(kind, 4.5, f)
        rms = {}
        for name, setup in (("fc", fc), ("nofc", nofc)):
            tr = _run(setup, case, 10.0, substeps)
            rms[name] = case_metrics(case, tr)["rms_error_pct"]
            out["rail_pct"][(kind, f, name)] = 100 * rail_share(setup, tr)
        out["rms"][(kind, f)] = (rms["nofc"], rms["fc"])
        out["fc_benefit_pct"][(kind, f)] = 100 * (rms["nofc"] - rms["fc"]) / rms["nofc"]
    return out


def cost(fig: dict) -> float:
    """The design cost (module docstring)."""
    c = 0.0
    for (_, amp), (rise, os_, dead) in fig["steps"].items():
        rise_t, os_t = PAPER_STEPS[amp]
        rise_off = abs((rise if rise is not None else 2.0) - rise_t)
        c += rise_off / 0.01 + 10.0 * max(0.0, rise_off - 0.04) / 0.01
        c += abs(os_ - os_t) + 20.0 * max(0.0, abs(os_ - os_t) - 2.0)
        c += max(0.0, (dead if dead is not None else 1.0) - 0.06) / 0.01
    c += sum(2.0 * max(0.0, h - 2.0) for h in fig["hold_motion_pct"].values())
    c += sum(max(0.0, tp - 1.2) / 0.01 for tp in fig["peak_time_s"].values())
    c += sum(max(0.0, r - 5.0) for r in fig["rail_pct"].values())
    c += sum(FC_WEIGHT * max(0.0, 10.0 - b) + 5.0 * max(0.0, 7.0 - b)
             for (_, f), b in fig["fc_benefit_pct"].items() if f in COST_FC_FREQS_HZ)
    return c


def report(fig: dict) -> str:
    lines = []
    for (label, amp), (rise, os_, dead) in fig["steps"].items():
        lines.append(f"step {amp:g} deg, {label} counts/rev: rise {rise:.3f} s, overshoot {os_:.1f} % at "
                     f"{fig['peak_time_s'][(label, amp)]:.2f} s, dead {dead:.3f} s, motion while holding "
                     f"{fig['hold_motion_pct'][(label, amp)]:.1f} %")
    for key, (nofc, fc) in fig["rms"].items():
        lines.append(f"{key[0]} {key[1]:g} Hz: RMS no FC {nofc:.1f} %, FC {fc:.1f} %, benefit "
                     f"{fig['fc_benefit_pct'][key]:.1f} %")
    lines.append(f"max rail share {max(fig['rail_pct'].values()):.1f} %")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only the figures of the bundled preset")
    parser.add_argument("--start", type=float, nargs=6, default=START)
    parser.add_argument("--maxfev", type=int, default=300)
    args = parser.parse_args()
    if not args.check:
        t0 = time.perf_counter()
        res = minimize(lambda lx: cost(figures(np.exp(lx))), np.log(args.start), method="Nelder-Mead",
                       options={"maxfev": args.maxfev, "xatol": 1e-3, "fatol": 1e-2})
        print(report(figures(np.exp(res.x))))
        print(f"optimum after {res.nfev} evaluations ({time.perf_counter() - t0:.0f} s): cost {res.fun:.3f}, gains",
              ", ".join(f"{g:.4g}" for g in np.exp(res.x)))
    preset = mode_setup("hils_fc").control
    bundled = (preset.inner.p, preset.inner.i_per_s, preset.inner.d_s, preset.outer.p, preset.outer.i_per_s,
               preset.outer.d_s)
    fig = figures(bundled, substeps=10)
    print("bundled preset", ", ".join(f"{g:g}" for g in bundled), f"cost {cost(fig):.2f} (10 sub-steps)")
    print(report(fig))


if __name__ == "__main__":
    main()
