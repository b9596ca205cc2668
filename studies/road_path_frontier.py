"""Road-path frontier of any correction on the flagship broadside, against ``foma_mpc``'s weights.

Run ``python -m studies.road_path_frontier`` (about a minute after the loop is compiled). The first
table runs ``driver_only`` and ``foma_mpc`` on the flagship for preview weights along the trade between
heading and lateral error (``preview.heading_scale_rad``, ``preview.lateral_scale_m``) and prints the
reductions of the peak heading deviation, peak yaw-rate deviation and peak road-path error against
``driver_only``.

The second table is a bound for any law on ``foma_mpc``'s design model (loaded actuator, relaxation,
roll; :func:`path_lp`): a linear program over the correction sequence, rate- and angle-limited, from
the announcement (``feedforward.lead_s`` before the round) to ``post_s`` after it, that minimises the
peak lateral offset of the linear vehicle while its heading stays within a residual of the SIL
``driver_only`` peak heading deviation and its yaw rate within a residual of the peak yaw-rate deviation.
The driver is left out (on a straight road the lateral offset is then the road-path error): the figure
is a share of the SIL ``driver_only`` peak road-path error, so the bound is the least road-path error
any correction reaches while the vehicle keeps to the road without the driver's help; within
``post_s`` = 0.45 s the driver (0.2 s delay, 0.1 s lag, 2 s preview) has hardly reacted to the shot (the
SIL peak comes 0.42 s after the round, the reference then 0.003 m off the road), though before the round
it counter-steers the correction's pre-offset (-0.02 to -0.034 deg).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import toeplitz

from foma_control import design as D
from scenarios.runtime import compose as C
from studies.fire_control_frontier import command_pulse_response, flagship_run, least_peak, shot_response

#: (heading scale rad, lateral scale m) of the first table; the preset is (0.001, 0.05)
WEIGHTS: tuple[tuple[float, float], ...] = (
    (0.0007, 0.05), (0.001, 0.05), (0.001, 0.04), (0.001, 0.035), (0.001, 0.03), (0.001, 0.025),
    (0.001, 0.02), (0.0008, 0.02), (0.0012, 0.02),
)
METRICS = ("peak_heading_dev_rad", "peak_yaw_rate_dev_rad_s", "peak_path_error_m")


def reductions(overrides: dict) -> dict[str, float]:
    """``foma_mpc``'s reductions of :data:`METRICS` against ``driver_only`` on the flagship."""
    _, run = flagship_run(overrides)
    return {m: 1.0 - run["foma_mpc"].metrics[m] / run["driver_only"].metrics[m] for m in METRICS}


def peak_lp(shot: dict[int, np.ndarray], response: dict[int, np.ndarray], limits: dict[int, float], step_rad: float,
            angle_rad: float) -> float:
    """Least peak ``|shot[E_LATERAL] + G[E_LATERAL] u|`` [m] over correction sequences ``u`` (ticks of the window,
    zero before it) changing at most ``step_rad`` a tick within ``+-angle_rad``, with every output ``k`` of
    ``limits`` within ``|shot[k] + G[k] u| <= limits[k]`` at every tick (``G[k] = response[k]``: column ``i`` the
    output's response to a unit correction held over tick ``i``); ``inf`` if the limits cannot be met."""
    n = shot[D.E_LATERAL].size
    n_var = n + 1

    def g(k: int) -> np.ndarray:
        m = np.zeros((n, n_var))
        m[:, :n] = response[k]
        return m

    peak = np.zeros((n, n_var))
    peak[:, -1] = -1.0
    lat = g(D.E_LATERAL)
    rows = [lat + peak, -lat + peak]
    rhs = [-shot[D.E_LATERAL], shot[D.E_LATERAL]]
    for k, limit_value in limits.items():
        rows += [g(k), -g(k)]
        rhs += [limit_value - shot[k], limit_value + shot[k]]
    diff = np.zeros((n, n_var))
    diff[:, :n] = np.eye(n) - np.eye(n, k=-1)
    rows += [diff, -diff]
    rhs += [np.full(n, step_rad)] * 2
    return least_peak(rows, rhs, n, angle_rad)


def path_lp(shot: dict[int, np.ndarray], pulse: dict[int, np.ndarray], limits: dict[int, float], step_rad: float,
            angle_rad: float) -> float:
    """:func:`peak_lp` on a time-invariant model: ``G[k]`` the lower-triangular Toeplitz matrix of ``pulse[k]``,
    the output's response to a unit correction held over one tick."""
    n = shot[D.E_LATERAL].size
    response = {k: toeplitz(pulse[k][:n], np.zeros(n)) for k in pulse}
    return peak_lp(shot, response, limits, step_rad, angle_rad)


class LinearDriver:
    """The driver of :mod:`foma_control.driver` linearised on a straight road along x: the preview point at
    ``distance_m`` ahead on the road, ``wanted = -gain (y + distance psi)`` [rad] (pure pursuit with
    ``x_t = distance``, ``y_t = -(y + distance psi)`` to first order in ``y/distance`` and ``psi``), then the
    reaction delay (a FIFO of ``delay_ticks`` driver ticks) and the neuromuscular lag ``lag_coefficient``."""

    def __init__(self, dn, speed_m_s: float):
        self.distance_m = max(dn.min_preview_distance_m, dn.preview_time_s * speed_m_s)
        self.gain_rad_per_m = (dn.gain * (dn.effective_wheelbase_m + dn.understeer_rad_per_m_s2 * speed_m_s ** 2)
                               * 2.0 / self.distance_m ** 2)
        self.lag_coefficient = dn.lag_coefficient
        self.fifo = np.zeros(dn.delay_ticks)
        self.head = 0
        self.angle_rad = 0.0

    def step(self, lateral_m: float, heading_rad: float) -> float:
        """One driver tick from the vehicle's offset and heading; returns the driver's road-wheel angle [rad]."""
        wanted = -self.gain_rad_per_m * (lateral_m + self.distance_m * heading_rad)
        delayed = wanted
        if self.fifo.size:
            delayed = self.fifo[self.head]
            self.fifo[self.head] = wanted
            self.head = (self.head + 1) % self.fifo.size
        self.angle_rad = self.lag_coefficient * self.angle_rad + (1.0 - self.lag_coefficient) * delayed
        return self.angle_rad


def driver_loop_outputs(vehicle, reference, make_driver, driver_every: int, correction: np.ndarray,
                        loads: np.ndarray) -> np.ndarray:
    """Rows per FOMA tick: road offset [m], heading and yaw-rate deviation from the reference [rad, rad/s] of the
    discrete ``vehicle`` (input: the command, ``loads`` its state increments per tick) driven by the driver's
    angle plus ``correction``, and of the discrete ``reference`` (input: the command) driven by the driver's angle
    alone; the driver (``make_driver()``, a :class:`LinearDriver`) steps every ``driver_every`` ticks from the
    vehicle's offset and heading (outputs in the order of :data:`foma_control.design.ERROR_NAMES`)."""
    (aa, ba, ca), (ar, br, cr) = vehicle, reference
    xa, xr = np.zeros(aa.shape[0]), np.zeros(ar.shape[0])
    driver = make_driver()
    out = np.zeros((correction.size, 3))
    for j in range(correction.size):
        if j % driver_every == 0:
            driver.step(ca[D.E_LATERAL] @ xa, ca[D.E_HEADING] @ xa)
        out[j] = (ca[D.E_LATERAL] @ xa, ca[D.E_HEADING] @ xa - cr[D.E_HEADING] @ xr,
                  ca[D.E_YAW_RATE] @ xa - cr[D.E_YAW_RATE] @ xr)
        xa = aa @ xa + ba * (driver.angle_rad + correction[j]) + loads[j]
        xr = ar @ xr + br * driver.angle_rad
    return out


def path_bound(heading_residuals: tuple[float, ...], yaw_residuals: tuple[float, ...],
               post_s: float = 0.45) -> dict[float, list[float]]:
    """Per yaw-rate residual and heading residual (shares of the SIL ``driver_only`` peak deviations): the least
    peak road-path error any correction reaches on ``foma_mpc``'s design model (:func:`path_lp`) until
    ``post_s`` after the round, as a share of the SIL ``driver_only`` peak road-path error."""
    res, run = flagship_run({})
    model, states, shot_tick = shot_response(res)
    period = res.foma.period_s
    first = shot_tick - int(round(res.foma.feedforward.lead_s / period))
    last = shot_tick + int(round(post_s / period))
    outputs = (D.E_LATERAL, D.E_HEADING, D.E_YAW_RATE)
    shot = {k: states[first:last] @ np.asarray(model.C)[k] for k in outputs}
    pulse = {k: command_pulse_response(model, period, last - first, k) for k in outputs}
    base = run["driver_only"].metrics
    out: dict[float, list[float]] = {}
    for yaw_residual in yaw_residuals:
        out[yaw_residual] = []
        for residual in heading_residuals:
            limits = {D.E_HEADING: residual * base["peak_heading_dev_rad"],
                      D.E_YAW_RATE: yaw_residual * base["peak_yaw_rate_dev_rad_s"]}
            peak_m = path_lp(shot, pulse, limits, res.foma.limits.rate_rad_s * period, res.foma.limits.angle_rad)
            out[yaw_residual].append(peak_m / base["peak_path_error_m"])
    return out


def driver_path_bound(heading_residuals: tuple[float, ...], yaw_residual: float, post_s: float = 0.8) -> list[float]:
    """As :func:`path_bound` with the driver in the model: ``foma_mpc``'s design model closed with the
    :class:`LinearDriver` (its angle added to the correction), the heading and yaw rate measured against the
    reference model (the vehicle's linear model behind the reference's first-order actuator, driven by the
    driver's angle), the road offset of the vehicle; the same at every tick, so the window runs on to
    ``post_s`` after the round (the driver's reaction counts)."""
    import control

    res, run = flagship_run({})
    cache: dict = {}
    model, states, shot_tick = shot_response(res, cache)
    mpc_actuator = next(v.actuator for v in res.variants if v.name == "foma_mpc")
    tau_s = C.actuator_time_constant(res, mpc_actuator, cache)[0]
    veh = res.design_vehicle
    ref = D.nominal_model(veh, res.speed_m_s, tau_s, relaxation=veh.tyre.relaxation_enabled, roll=veh.roll.enabled)
    dn, _ = C._driver(res)
    period = res.foma.period_s
    vehicle, reference = ((np.asarray(s.A), np.asarray(s.B)[:, 0], np.asarray(s.C))
                          for s in (control.c2d(m[:, 0], period, method="zoh") for m in (model, ref)))
    first = shot_tick - int(round(res.foma.feedforward.lead_s / period))
    last = shot_tick + int(round(post_s / period))
    loads = np.zeros((last, vehicle[0].shape[0]))
    loads[:-1] = states[1:last] - states[:last - 1] @ vehicle[0].T
    every = int(round(res.driver.period_s / period))
    rows = (D.E_LATERAL, D.E_HEADING, D.E_YAW_RATE)

    def outputs(correction: np.ndarray, with_loads: bool) -> np.ndarray:
        return driver_loop_outputs(vehicle, reference, lambda: LinearDriver(dn, res.speed_m_s), every, correction,
                                   loads if with_loads else np.zeros_like(loads))[first:]

    base_out = outputs(np.zeros(last), True)
    shot = {k: base_out[:, i] for i, k in enumerate(rows)}
    n = last - first
    response = {k: np.zeros((n, n)) for k in rows}
    for col in range(n):
        unit = np.zeros(last)
        unit[first + col] = 1.0
        out = outputs(unit, False)
        for i, k in enumerate(rows):
            response[k][:, col] = out[:, i]
    base = run["driver_only"].metrics
    shares = []
    for residual in heading_residuals:
        limits = {D.E_HEADING: residual * base["peak_heading_dev_rad"],
                  D.E_YAW_RATE: yaw_residual * base["peak_yaw_rate_dev_rad_s"]}
        peak_m = peak_lp(shot, response, limits, res.foma.limits.rate_rad_s * period, res.foma.limits.angle_rad)
        shares.append(peak_m / base["peak_path_error_m"])
    return shares


def main() -> None:
    print("flagship foma_mpc, reduction against driver_only: peak heading / yaw-rate deviation / road-path error")
    print(f"{'heading scale rad':>18s} {'lateral scale m':>16s} {'heading':>8s} {'yaw':>6s} {'path':>6s}")
    for heading_scale, lateral_scale in WEIGHTS:
        r = reductions({"preview.heading_scale_rad": heading_scale, "preview.lateral_scale_m": lateral_scale})
        print(f"{heading_scale:18.4f} {lateral_scale:16.3f} {r[METRICS[0]]:8.1%} {r[METRICS[1]]:6.1%} "
              f"{r[METRICS[2]]:6.1%}", flush=True)
    residuals = (0.05, 0.08, 0.10, 0.12, 0.15, 0.20)
    print()
    print("least road-path error of any correction on the design model (share of driver_only's peak), heading within")
    print("a residual of driver_only's peak deviation, yaw rate within 50 % (in brackets: unconstrained), until 0.45 s")
    print("after the round")
    print("".join(f"{r:>18.0%}" for r in residuals))
    bound = path_bound(residuals, (0.5, 1e3))
    print("".join(f"{a:>10.1%} ({b:5.1%})" for a, b in zip(bound[0.5], bound[1e3], strict=True)), flush=True)
    print()
    print("the same with the linearised driver in the model (heading and yaw rate against the reference), until 0.8 s")
    print("after the round")
    print("".join(f"{r:>18.0%}" for r in residuals))
    print("".join(f"{a:>18.1%}" for a in driver_path_bound(residuals, 0.5)), flush=True)


if __name__ == "__main__":
    main()
