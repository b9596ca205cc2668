"""Fire-control frontier of the receding-horizon FOMA (``foma_mpc``) on the flagship broadside.

Run ``python -m studies.fire_control_frontier`` (a few minutes; the first run compiles the loop and
identifies the loaded actuator). For each setting of the knobs that plausibly move the frontier
(correction rate limit, confirmation window, waiting mode, misfire weight, preview weights, arming
time) it runs the flagship four times, as ``tests/test_foma_preview.py`` measures fire control:
the round on time, 50 ms late, 50 ms early and misfired, each against ``driver_only`` of the same
firing. Columns: peak heading and yaw-rate reduction on time, the late and early rounds' heading
reduction, a misfire's peak heading as a share of the on-time shot's driver-only peak, the
heading already turned at the announced tick (the pre-turn, the same in both runs until then), the
correction and the road-wheel angle it has moved at the announced tick on time (the pre-position),
and in the misfire run the most negative correction (the opposite pulse) and the time from the announced tick until the
correction first returns to zero.

The last columns are a lower bound on the misfire share for that pre-position (:func:`misfire_bound`):
the heading of the linear vehicle under the fastest possible excursion of the road wheel through the
pre-position at the announced tick, ramping up and then down (and on, negative) at the rate limit.

The second table is the frontier of any law on the design model (:func:`frontier_bound`): a linear
program over the correction of both outcomes, the same before the announced tick, each within the rate
and angle limits, that minimises a misfire's peak heading while the on-time shot's heading stays
within a given residual of the driver-only peak. The last table moves the outcomes' split back by a fired
signal that arrives some time before the recoil pulse (``signal_lead_s``).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.linalg import toeplitz
from scipy.optimize import linprog

from foma_control import design as D
from foma_control import feedforward as FF
from scenarios.runtime import compose as C
from scenarios.runtime.columns import COL
from scenarios.runtime.resolve import resolve
from scenarios.runtime.schema import load_scenario

FLAGSHIP = "broadside_105mm_8x8"
OFFSET_S = 0.05
DEG = math.pi / 180.0
ACTUATOR_LOADED_SLEW_RAD_S = 26.0 * DEG  # the sized SIL actuator's loaded slew (1 deg step, 92 ms rise)
#: fired-signal leads over the recoil pulse [s] for the frontier's last table (multiples of the 5 ms FOMA period)
SIGNAL_LEADS_S = (0.0, 0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1)

#: (label, overrides of the FOMA preset)
SETTINGS: tuple[tuple[str, dict], ...] = (
    ("default (20 deg/s, w 0, withdrawn)", {}),
    ("rate 26 deg/s", {"limits.rate_rad_s": 26.0 * DEG}),
    ("rate 26, step 0.004", {"limits.rate_rad_s": 26.0 * DEG, "preview.correction_step_scale_rad": 0.004}),
    ("rate 26, w 0.5", {"limits.rate_rad_s": 26.0 * DEG, "preview.misfire_weight": 0.5}),
    ("rate 26, w 1", {"limits.rate_rad_s": 26.0 * DEG, "preview.misfire_weight": 1.0}),
    ("rate 26, w 2", {"limits.rate_rad_s": 26.0 * DEG, "preview.misfire_weight": 2.0}),
    ("w 0.5", {"preview.misfire_weight": 0.5}),
    ("w 1", {"preview.misfire_weight": 1.0}),
    ("w 2", {"preview.misfire_weight": 2.0}),
    ("imminent, window 0.1", {"preview.waiting": "imminent"}),
    ("imminent, window 0.05", {"preview.waiting": "imminent", "feedforward.confirm_window_s": 0.05}),
    ("imminent, w 1", {"preview.waiting": "imminent", "preview.misfire_weight": 1.0}),
    ("window 0.05", {"feedforward.confirm_window_s": 0.05}),
    ("heading 0.002, step 0.002", {"preview.heading_scale_rad": 0.002, "preview.correction_step_scale_rad": 0.002}),
    ("rate 26, yaw 0.01", {"limits.rate_rad_s": 26.0 * DEG, "preview.yaw_rate_scale_rad_s": 0.01}),
    ("rate 26, yaw 0.01, w 0.5", {"limits.rate_rad_s": 26.0 * DEG, "preview.yaw_rate_scale_rad_s": 0.01,
                                  "preview.misfire_weight": 0.5}),
    ("yaw 0.0025", {"preview.yaw_rate_scale_rad_s": 0.0025}),
    ("yaw 0.01", {"preview.yaw_rate_scale_rad_s": 0.01}),
    ("w 1, yaw 0.0025", {"preview.misfire_weight": 1.0, "preview.yaw_rate_scale_rad_s": 0.0025}),
    ("lead 0.5 s", {"feedforward.lead_s": 0.5}),
    ("lead 0.25 s", {"feedforward.lead_s": 0.25}),
    ("lead 0.1 s", {"feedforward.lead_s": 0.1}),
)


def flagship_run(overrides: dict, **event):
    """``driver_only`` and ``foma_mpc`` on the flagship with the first event updated (``fire_offset_s``,
    ``misfire``) and the FOMA preset overridden; returns (resolved scenario, variant results by name)."""
    from scenarios.apps.run import run_resolved

    sc, path = load_scenario(FLAGSHIP)
    ev = sc.firing.events[0].model_copy(update=event)
    update = {"firing": sc.firing.model_copy(update={"events": [ev]}), "variants": ["driver_only", "foma_mpc"]}
    if overrides:
        update["controllers"] = sc.controllers.model_copy(update={"overrides": {**sc.controllers.overrides,
                                                                                  **overrides}})
    res = resolve(sc.model_copy(update=update), path)
    return res, run_resolved(res).by_name()


def _reduction(run, metric: str) -> float:
    return 1.0 - run["foma_mpc"].metrics[metric] / run["driver_only"].metrics[metric]


def _at(traces: np.ndarray, column: str, time_s: float) -> float:
    return float(np.interp(time_s, traces[:, COL["time_s"]], traces[:, COL[column]]))


def heading_from_wheel(res):
    """The linear vehicle of ``res`` (relaxation and roll) from the road-wheel angle to the heading (SISO)."""
    return D.nominal_model(res.vehicle, res.speed_m_s, 0.0, relaxation=True, roll=True)[D.E_HEADING, 0]


def misfire_bound(heading_model, wheel_at_shot_rad: float, rate_rad_s: float, window_s: float = 3.0) -> float:
    """Peak heading [rad] of ``heading_model`` (wheel angle in) under the road-wheel excursion
    ``max(0, wheel_at_shot - rate (t_shot - t))`` up to the shot and ``wheel_at_shot - rate (t - t_shot)``
    after it: the pointwise-smallest wheel angle a rate-limited actuator can have when it must be at
    ``wheel_at_shot_rad`` at the announced time. Where the heading's impulse response is non-negative
    (checked; raises otherwise) every feasible excursion gives at least this heading at every instant,
    so its positive peak bounds a misfire's (from a straight, unturned start)."""
    import control

    step_s = 1e-3
    t = np.arange(0.0, window_s, step_s)
    impulse = np.asarray(control.impulse_response(heading_model, t).outputs).ravel()
    if impulse.min() < -1e-6 * impulse.max():
        raise ValueError("heading impulse response changes sign: the pointwise bound does not hold")
    t_shot = wheel_at_shot_rad / rate_rad_s
    wheel = np.where(t <= t_shot, np.maximum(0.0, wheel_at_shot_rad - rate_rad_s * (t_shot - t)),
                     wheel_at_shot_rad - rate_rad_s * (t - t_shot))
    heading = np.asarray(control.forced_response(heading_model, t, wheel).outputs).ravel()
    return float(heading.max())


def measure(overrides: dict) -> dict:
    """The frontier figures of one setting (see the module docstring)."""
    res, on_time = flagship_run(overrides)
    _, late = flagship_run(overrides, fire_offset_s=OFFSET_S)
    _, early = flagship_run(overrides, fire_offset_s=-OFFSET_S)
    _, misfire = flagship_run(overrides, misfire=True)
    shot_s = float(res.shot_times_s[0])
    shot_peak = on_time["driver_only"].metrics["peak_heading_dev_rad"]
    tr_on = on_time["foma_mpc"].traces
    tr_mis = misfire["foma_mpc"].traces
    time_s = tr_mis[:, COL["time_s"]]
    after = time_s >= shot_s
    correction = tr_mis[:, COL["foma_correction_rad"]]
    crossing = np.flatnonzero(after & (correction <= 0.0))
    wheel_at_shot = _at(tr_on, "wheel_angle_rad", shot_s) - _at(tr_on, "driver_wheel_angle_rad", shot_s)
    rate = res.foma.limits.rate_rad_s
    return {
        "on_time": _reduction(on_time, "peak_heading_dev_rad"),
        "yaw": _reduction(on_time, "peak_yaw_rate_dev_rad_s"),
        "late": _reduction(late, "peak_heading_dev_rad"),
        "early": _reduction(early, "peak_heading_dev_rad"),
        "misfire": misfire["foma_mpc"].metrics["peak_heading_dev_rad"] / shot_peak,
        "heading_at_shot": abs(_at(tr_on, "heading_dev_rad", shot_s)) / shot_peak,
        "correction_at_shot_deg": _at(tr_on, "foma_correction_rad", shot_s) / DEG,
        "wheel_at_shot_deg": wheel_at_shot / DEG,
        "opposite_pulse_deg": float(correction[after].min()) / DEG,
        "unwind_s": float(time_s[crossing[0]] - shot_s) if crossing.size else math.nan,
        "bound_rate": misfire_bound(heading_from_wheel(res), max(wheel_at_shot, 0.0), rate) / shot_peak,
        "bound_slew": misfire_bound(heading_from_wheel(res), max(wheel_at_shot, 0.0),
                                    ACTUATOR_LOADED_SLEW_RAD_S) / shot_peak,
    }


def command_pulse_response(model, period_s: float, n_ticks: int, output: int) -> np.ndarray:
    """Output ``output`` of ``model`` (input 0: the correction command) at ticks 0.. after a unit command
    held over tick 0 (zero-order hold at ``period_s``)."""
    import control

    sampled = control.c2d(model[:, 0], period_s, method="zoh")
    pulse = np.zeros(n_ticks)
    pulse[0] = 1.0
    resp = control.forced_response(sampled, timepts=np.arange(n_ticks) * period_s, inputs=pulse)
    return np.asarray(resp.outputs)[output]


def frontier_lp(shot_heading_rad: np.ndarray, pulse_response: np.ndarray, shared_ticks: int, step_rad: float,
                angle_rad: float, on_time_limit_rad: float,
                late: tuple[np.ndarray, int, float] | None = None) -> float:
    """Smallest peak misfire heading [rad] over correction sequences ``u_on``, ``u_mis`` (ticks of the
    window, zero before it) equal over the first ``shared_ticks``, each changing at most ``step_rad`` a
    tick and within ``+-angle_rad``, with the on-time heading ``|shot_heading + G u_on|`` at most
    ``on_time_limit_rad`` at every tick (``G``: the lower-triangular Toeplitz matrix of
    ``pulse_response``); misfire heading ``G u_mis``. ``late``: (its shot heading, its delay in ticks,
    its limit): a third sequence, equal to ``u_mis`` until the late round fires, with its heading within
    its limit. ``inf`` if the limits cannot be met."""
    n = shot_heading_rad.size
    g = toeplitz(pulse_response[:n], np.zeros(n))
    shared = list(range(shared_ticks))
    post = n - shared_ticks
    on = shared + list(range(shared_ticks, n))
    mis = shared + list(range(n, n + post))
    branches = [(on, shot_heading_rad, on_time_limit_rad)]
    n_u = n + post
    if late is not None:
        late_heading, delay, late_limit = late
        own = n - shared_ticks - delay
        branches.append((mis[:shared_ticks + delay] + list(range(n_u, n_u + own)), late_heading, late_limit))
        n_u += own
    n_var = n_u + 1

    def pick(index: list[int]) -> np.ndarray:
        m = np.zeros((n, n_var))
        m[np.arange(n), index] = 1.0
        return m

    diff = np.eye(n) - np.eye(n, k=-1)
    peak = np.zeros((n, n_var))
    peak[:, -1] = -1.0
    heading_mis = g @ pick(mis)
    rows = [heading_mis + peak, -heading_mis + peak]
    rhs = [np.zeros(n), np.zeros(n)]
    for index, shot, limit_rad in branches:
        heading = g @ pick(index)
        rows += [heading, -heading]
        rhs += [limit_rad - shot, limit_rad + shot]
    for index in [mis] + [branch[0] for branch in branches]:
        rate = diff @ pick(index)
        rows += [rate, -rate]
        rhs += [np.full(n, step_rad)] * 2
    return least_peak(rows, rhs, n_u, angle_rad)


def least_peak(rows: list[np.ndarray], rhs: list[np.ndarray], n_corrections: int, angle_rad: float) -> float:
    """The least last variable (the peak) of the linear program ``vstack(rows) v <= concatenate(rhs)`` over
    ``v = [corrections (n_corrections, each within +-angle_rad); peak >= 0]`` (HiGHS); ``inf`` if infeasible."""
    cost = np.zeros(n_corrections + 1)
    cost[-1] = 1.0
    bounds = [(-angle_rad, angle_rad)] * n_corrections + [(0.0, None)]
    out = linprog(cost, A_ub=np.vstack(rows), b_ub=np.concatenate(rhs), bounds=bounds, method="highs")
    return float(out.x[-1]) if out.status == 0 else math.inf


def shot_response(res, cache: dict | None = None):
    """``foma_mpc``'s design model of ``res`` (``cache``: the actuator identification), its states under the
    scenario's recoil loads at the FOMA ticks, and the first round's FOMA tick."""
    variant = next(v for v in res.variants if v.name == "foma_mpc")
    model, _ = C.design_model(res, variant, {} if cache is None else cache)
    _, path = C._driver(res)
    times = np.arange(res.n_ticks + 1) * res.base_step_s
    states = FF.disturbance_response(model, res.base_step_s, C.recoil_inputs(res, path, model, times))
    return model, states[::res.foma_ticks], int(round(float(res.shot_times_s[0]) / res.foma.period_s))


@functools.lru_cache(maxsize=4)
def _rate_limited_flagship(rate_rad_s: float):
    """:func:`flagship_run` at the correction rate limit ``rate_rad_s`` [rad/s], run once per rate."""
    return flagship_run({"limits.rate_rad_s": rate_rad_s})


def frontier_bound(rate_rad_s: float, residuals: tuple[float, ...], pre_s: float = 1.0, post_s: float = 0.3,
                   late_points: float | None = None, signal_lead_s: float = 0.0) -> tuple[list[float], float]:
    """Per on-time residual (share of the shot's driver-only peak heading), the smallest misfire share any
    correction reaches on ``foma_mpc``'s design model (loaded actuator, relaxation, roll) at ``rate_rad_s``
    (:func:`frontier_lp`), with the heading constrained from ``pre_s`` before the announced round to
    ``post_s`` after it: the driver is left out, so ``post_s`` stays within its reaction (0.2 s delay,
    0.1 s lag). ``late_points``: also a round ``OFFSET_S`` late (the same loads later) within that many
    points of the on-time residual. ``signal_lead_s``: the fired signal arrives that long before the recoil
    pulse (a multiple of the FOMA period), so the outcomes share the corrections only until then. Also
    returns the design model's shot heading at ``post_s`` as a share of the SIL driver-only peak (a check
    of the linear model against the run)."""
    res, run = _rate_limited_flagship(rate_rad_s)
    model, states, shot = shot_response(res)
    period = res.foma.period_s
    heading = states @ np.asarray(model.C)[D.E_HEADING]
    first, last = shot - int(round(pre_s / period)), shot + int(round(post_s / period))
    pulse = command_pulse_response(model, period, last - first, D.E_HEADING)
    peak = run["driver_only"].metrics["peak_heading_dev_rad"]
    delay = int(round(OFFSET_S / period))
    lead = int(round(signal_lead_s / period))
    if lead < 0 or abs(lead * period - signal_lead_s) > 1e-9:
        raise ValueError(f"signal_lead_s: {signal_lead_s} s is not a non-negative multiple of the FOMA period")
    late_heading = np.r_[np.zeros(delay), heading[first:last - delay]]
    shares = []
    for residual in residuals:
        late = None if late_points is None else (late_heading, delay, (residual + late_points) * peak)
        shares.append(frontier_lp(heading[first:last], pulse, shot - first - lead, rate_rad_s * period,
                                  res.foma.limits.angle_rad, residual * peak, late) / peak)
    return shares, float(abs(heading[last - 1])) / peak


def meets_targets(m: dict) -> bool:
    """On time >= 90 % heading and >= 50 % yaw rate, misfire <= 10 %, late and early within 5 points."""
    return (m["on_time"] >= 0.90 and m["yaw"] >= 0.50 and m["misfire"] <= 0.10
            and m["late"] >= m["on_time"] - 0.05 and m["early"] >= m["on_time"] - 0.05)


def main() -> None:
    header = (f"{'setting':38s} {'on time':>8s} {'yaw':>6s} {'late':>7s} {'early':>7s} {'misfire':>8s} "
              f"{'h@shot':>7s} {'u@shot':>7s} "
              f"{'wheel':>6s} {'min u':>6s} {'unwind':>7s} {'bound':>6s} {'b@26':>6s}  all")
    print("flagship foma_mpc: heading reduction on time / 50 ms late / 50 ms early, yaw-rate reduction on")
    print("time; misfire: peak heading / the shot's driver-only peak; h@shot: the heading already turned at the")
    print("shot; u@shot, wheel: correction and its road-wheel angle [deg] at the announced tick; min u [deg],")
    print("unwind [s]: the misfire's opposite pulse and the time to zero correction; bound: misfire share for")
    print("that wheel at the correction rate limit (b@26: at the actuator's 26 deg/s loaded slew)")
    print(header)
    for label, overrides in SETTINGS:
        m = measure(overrides)
        print(f"{label:38s} {m['on_time']:8.1%} {m['yaw']:6.1%} {m['late']:7.1%} {m['early']:7.1%} "
              f"{m['misfire']:8.1%} {m['heading_at_shot']:7.1%} {m['correction_at_shot_deg']:7.2f} "
              f"{m['wheel_at_shot_deg']:6.2f} "
              f"{m['opposite_pulse_deg']:6.2f} {m['unwind_s']:7.3f} {m['bound_rate']:6.1%} {m['bound_slew']:6.1%}"
              f"  {'yes' if meets_targets(m) else 'no'}", flush=True)
    residuals = (0.10, 0.15, 0.20, 0.25)
    print()
    print("frontier of any correction on the design model: least misfire share for an on-time heading residual")
    print("(1 - reduction) of ..., heading constrained until 0.3 s after the shot (0.2 s: in brackets)")
    print(f"{'rate limit':22s}" + "".join(f"{r:>16.0%}" for r in residuals) + "   linear shot at 0.3 s")
    for label, rate in (("20 deg/s (preset)", 20.0), ("26 deg/s (loaded slew)", 26.0),
                        ("40 deg/s (beyond it)", 40.0)):
        shares, check = frontier_bound(rate * DEG, residuals)
        short, _ = frontier_bound(rate * DEG, residuals, post_s=0.2)
        cells = "".join(f"{a:>9.1%} ({b:4.1%})" for a, b in zip(shares, short, strict=True))
        print(f"{label:22s}{cells}   {check:8.1%}", flush=True)
    print()
    print("the same with a 50 ms late round within 5 points of the on-time residual (0.3 s after the shot)")
    print(f"{'rate limit':22s}" + "".join(f"{r:>16.0%}" for r in residuals))
    for label, rate in (("20 deg/s (preset)", 20.0), ("26 deg/s (loaded slew)", 26.0)):
        shares, _ = frontier_bound(rate * DEG, residuals, late_points=0.05)
        print(f"{label:22s}" + "".join(f"{a:>16.1%}" for a in shares), flush=True)
    print()
    print("the same (a 50 ms late round within 5 points) with a fired signal that lead before the recoil pulse:")
    print("least misfire share at residual 10 % (the -90 % target) and 20 %")
    print(f"{'fired signal lead':22s}{'20 deg/s':>20s}{'26 deg/s':>20s}")
    for lead_s in SIGNAL_LEADS_S:
        cells = ""
        for rate in (20.0, 26.0):
            shares, _ = frontier_bound(rate * DEG, (0.10, 0.20), late_points=0.05, signal_lead_s=lead_s)
            cells += f"{shares[0]:>11.1%} /{shares[1]:>6.1%}"
        print(f"{lead_s * 1e3:19.0f} ms{cells}", flush=True)


if __name__ == "__main__":
    main()
