"""Compiled parts of the FOMA outer loop: reference model step, errors, controller step, limiter.

The reference model (the driver's intended motion) is the scenario's own nonlinear vehicle model
(:mod:`vehicle.model`: Magic Formula tyres, load transfer, relaxation, roll, planar kinematics)
without the firing loads, driven by the driver's road-wheel angle through the design's actuator model
(the actuator block of :func:`foma_control.design.nominal_model`, exact for the held angle). The
vehicle takes one RK4 step per reference step (``ticks`` base steps, a divisor of the driver's period,
so the driver's angle is constant over it: the driver's period when the FOMA's divides it,
:func:`scenarios.runtime.compose.reference_step_ticks`); the base ticks of the step read its cubic
Hermite dense output (:mod:`scenarios.core.dense_output`) on the states and the derivatives at its
two ends, the end derivative evaluated with the step's own road-wheel angle (the ideal actuator's jumps
with the driver's at the next step). RK4's global error and the Hermite's are both fourth order in the
step. Its heading and position are the reference vehicle's own states.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from foma_control.design import E_HEADING, E_LATERAL, E_LATERAL_VELOCITY, E_WHEEL, E_YAW_RATE
from scenarios.core.dense_output import hermite
from scenarios.core.jit import kernel, njit
from vehicle import model as VM

# reference kinematic state slots (at the current base tick)
R_X = 0
R_Y = 1
R_HEADING = 2
N_REFERENCE_KINEMATICS = 3
# reference outputs at the start and the end of the current reference step (ReferenceWork.start/.end, their
# time derivatives ReferenceWork.start_rate/.end_rate)
O_LATERAL_VELOCITY = 0
O_YAW_RATE = 1
O_HEADING = 2
O_X = 3
O_Y = 4
O_WHEEL = 5
N_REFERENCE_OUTPUTS = 6
#: reference state: the vehicle model's state, then the actuator model's states
R_ACTUATOR = VM.N_STATES


class ReferenceNumeric(NamedTuple):
    """The reference model: ``x0`` its state at time zero (vehicle, then actuator model), the actuator
    model sampled with a zero-order hold over half a reference step (``x <- a x + b delta``, wheel angle
    ``c x + d delta``; no states and ``d`` = 1 for the ideal actuator), its continuous form
    (``dx/dt = rate_a x + rate_b delta`` [1/s]), the reference step [s] and in base ticks."""

    x0: np.ndarray
    actuator_a: np.ndarray
    actuator_b: np.ndarray
    actuator_c: np.ndarray
    actuator_d: float
    actuator_rate_a: np.ndarray
    actuator_rate_b: np.ndarray
    step_s: float
    ticks: int


class ReferenceWork(NamedTuple):
    """Working storage of :func:`reference_advance` (allocated once by :func:`reference_work`)."""

    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    stage: np.ndarray
    vehicle_input: np.ndarray
    vehicle_output: np.ndarray
    actuator: np.ndarray
    start: np.ndarray
    end: np.ndarray
    start_rate: np.ndarray
    end_rate: np.ndarray


@njit
def reference_work(n_actuator_states):
    n = VM.N_STATES
    return ReferenceWork(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(VM.N_INPUTS),
                         np.zeros(VM.N_OUTPUTS), np.zeros(n_actuator_states), np.zeros(N_REFERENCE_OUTPUTS),
                         np.zeros(N_REFERENCE_OUTPUTS), np.zeros(N_REFERENCE_OUTPUTS), np.zeros(N_REFERENCE_OUTPUTS))


def reference_state0(speed_mps: float, n_actuator_states: int) -> np.ndarray:
    """The reference state at time zero: straight running at ``speed_mps`` from the origin, actuator at rest."""
    x = np.zeros(VM.N_STATES + n_actuator_states)
    x[:VM.N_STATES] = VM.initial_state(speed_mps)
    return x

class ControllerNumeric(NamedTuple):
    """Discrete linear controller (errors -> correction), feedforward profile and limits.

    ``correction = c.x + d.e + ff(j)``, limited in rate then angle. The state ``x <- a x + b e`` of a
    controller with ``applied_b`` zero (PID) is updated only when the limiter did not act (conditional
    integration: no wind-up); an observer (``applied_b`` nonzero: the correction's input matrix of its
    prediction) follows the applied correction every tick, ``x <- a x + b e + applied_b (out - c.x - d.e)``
    with ``out`` the limited correction (``ff(j)`` when the limiter does not act). ``ff(j)`` is
    the plan played by :func:`feedforward_value`: armed for the shot announced at FOMA tick
    ``arm_tick`` (-1: no plan), confirmed by the fired signal at ``fired_tick`` (-1: never), withdrawn
    to ``withdrawal_rad`` while no signal has come, recommitted by a late round within ``confirm_ticks``.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    applied_b: np.ndarray
    feedforward_rad: np.ndarray
    withdrawal_rad: np.ndarray
    arm_tick: int
    fired_tick: int
    confirm_ticks: int
    angle_limit_rad: float
    rate_limit_rad_s: float
    period_s: float
    wheel_error_used: float
    preview: PreviewNumeric


class PreviewNumeric(NamedTuple):
    """The receding-horizon law of :mod:`foma_control.preview` in compiled form (``enabled`` 0: unused).

    Observer and law on the error model ``z <- a z + b u + d``; ``term_first``/``dist_first``: the preview
    term and disturbance increments of the first event's announced rounds (moved or removed by the fired
    signal, :func:`preview_shift`), ``term_rest``/``dist_rest`` those of the later events (terms zero before
    each event's announcement). ``announce_tick``: the FOMA tick the first event is announced;
    ``unconfirmed_scale``: factor on the first event's preview term until its fired signal
    (``1 / (1 + misfire weight)``, :class:`foma_control.params.PreviewParams`); ``term_first_prior``: the
    first event's terms before its announced tick while nothing has fired, the mean over the fire-time
    prior (:func:`foma_control.preview.prior_terms`; ``term_first`` without a late share).
    """

    enabled: int
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    observer_gain: np.ndarray
    gain: np.ndarray
    term_first: np.ndarray
    term_rest: np.ndarray
    dist_first: np.ndarray
    dist_rest: np.ndarray
    announce_tick: int
    waiting_imminent: int
    unconfirmed_scale: float
    term_first_prior: np.ndarray


def no_preview(n_ticks: int) -> PreviewNumeric:
    """The unused law (types as the real one's, so every variant compiles the same loop)."""
    from foma_control.design import N_ERRORS

    return PreviewNumeric(0, np.zeros((0, 0)), np.zeros(0), np.zeros((N_ERRORS, 0)), np.zeros((0, N_ERRORS)),
                          np.zeros(1), np.zeros(n_ticks), np.zeros(n_ticks), np.zeros((n_ticks, 0)),
                          np.zeros((n_ticks, 0)), -1, 1, 1.0, np.zeros(n_ticks))


@kernel
def _actuator_angle(xr, rn, driver_angle):
    acc = rn.actuator_d * driver_angle
    for i in range(rn.actuator_c.shape[0]):
        acc += rn.actuator_c[i] * xr[R_ACTUATOR + i]
    return acc


@kernel
def _actuator_half_step(xr, rn, driver_angle, scratch):
    m = rn.actuator_c.shape[0]
    for i in range(m):
        acc = rn.actuator_b[i] * driver_angle
        for j in range(m):
            acc += rn.actuator_a[i, j] * xr[R_ACTUATOR + j]
        scratch[i] = acc
    for i in range(m):
        xr[R_ACTUATOR + i] = scratch[i]


@kernel
def _store_outputs(xr, rn, driver_angle, out):
    out[O_LATERAL_VELOCITY] = xr[VM.LATERAL_VELOCITY]
    out[O_YAW_RATE] = xr[VM.YAW_RATE]
    out[O_HEADING] = xr[VM.HEADING]
    out[O_X] = xr[VM.WORLD_X]
    out[O_Y] = xr[VM.WORLD_Y]
    out[O_WHEEL] = _actuator_angle(xr, rn, driver_angle)


@kernel
def _wheel_rate(xr, rn, driver_angle):
    """Time derivative of the actuator model's road-wheel angle [rad/s] (zero for the ideal actuator)."""
    m = rn.actuator_c.shape[0]
    acc = 0.0
    for i in range(m):
        rate = rn.actuator_rate_b[i] * driver_angle
        for q in range(m):
            rate += rn.actuator_rate_a[i, q] * xr[R_ACTUATOR + q]
        acc += rn.actuator_c[i] * rate
    return acc


@kernel
def _store_vehicle_rates(derivative, out):
    out[O_LATERAL_VELOCITY] = derivative[VM.LATERAL_VELOCITY]
    out[O_YAW_RATE] = derivative[VM.YAW_RATE]
    out[O_HEADING] = derivative[VM.HEADING]
    out[O_X] = derivative[VM.WORLD_X]
    out[O_Y] = derivative[VM.WORLD_Y]


@kernel
def _dense(o, theta, step_s, s, ds, e, de):
    return hermite(theta, step_s, s[o], ds[o], e[o], de[o])


@kernel
def reference_tick(k, xr, kin, rn, p, driver_angle, speed, work):
    """The reference at base tick ``k``: (lateral velocity [m/s], yaw rate [rad/s], wheel angle [rad]);
    ``kin`` receives its heading and position.

    On a reference tick (``k % rn.ticks == 0``) the reference takes the vehicle's forward speed ``speed``
    [m/s] (the FOMA steers, it does not drive: a recoil's loss of speed is not an error, and in a turn
    a reference running ahead would be chased round the curve), then its state is advanced over the
    whole reference step with the driver's angle of tick ``k`` (:func:`reference_advance`) and its
    derivative evaluated at the step's end with that angle; the ticks of the step read the outputs'
    cubic Hermite dense output between its two ends. ``p``: the vehicle's parameters of the current
    road segment.
    """
    j = k % rn.ticks
    s, e, ds, de = work.start, work.end, work.start_rate, work.end_rate
    if j == 0:
        xr[VM.FORWARD_SPEED] = speed
        _store_outputs(xr, rn, driver_angle, s)
        ds[O_WHEEL] = _wheel_rate(xr, rn, driver_angle)
        reference_advance(xr, rn, p, driver_angle, work)
        _store_vehicle_rates(work.k1, ds)
        _store_outputs(xr, rn, driver_angle, e)
        de[O_WHEEL] = _wheel_rate(xr, rn, driver_angle)
        VM.derivatives_into(0.0, xr[:VM.N_STATES], work.vehicle_input, p, work.k4, work.vehicle_output)
        _store_vehicle_rates(work.k4, de)
    theta = j / rn.ticks
    h = rn.step_s
    kin[R_X] = _dense(O_X, theta, h, s, ds, e, de)
    kin[R_Y] = _dense(O_Y, theta, h, s, ds, e, de)
    kin[R_HEADING] = _dense(O_HEADING, theta, h, s, ds, e, de)
    return (_dense(O_LATERAL_VELOCITY, theta, h, s, ds, e, de), _dense(O_YAW_RATE, theta, h, s, ds, e, de),
            _dense(O_WHEEL, theta, h, s, ds, e, de))


@kernel
def reference_advance(xr, rn, p, driver_angle, work):
    """Advance the reference state by one reference step with the driver angle held (in place).

    The actuator model is exact for the held angle (its value at the RK4 stage times), the vehicle one
    RK4 step without loads (``p``: its parameters). On return ``work.k1`` holds the vehicle's derivative
    at the step's start and ``work.vehicle_input`` its input at the step's end.
    """
    h = rn.step_s
    n = VM.N_STATES
    a0 = _actuator_angle(xr, rn, driver_angle)
    _actuator_half_step(xr, rn, driver_angle, work.actuator)
    a_mid = _actuator_angle(xr, rn, driver_angle)
    _actuator_half_step(xr, rn, driver_angle, work.actuator)
    a_end = _actuator_angle(xr, rn, driver_angle)
    u, y, xt = work.vehicle_input, work.vehicle_output, work.stage
    k1, k2, k3, k4 = work.k1, work.k2, work.k3, work.k4
    for i in range(VM.N_INPUTS):
        u[i] = 0.0
    u[VM.ROAD_WHEEL_ANGLE] = a0
    VM.derivatives_into(0.0, xr[:n], u, p, k1, y)
    u[VM.ROAD_WHEEL_ANGLE] = a_mid
    for i in range(n):
        xt[i] = xr[i] + 0.5 * h * k1[i]
    VM.derivatives_into(0.0, xt, u, p, k2, y)
    for i in range(n):
        xt[i] = xr[i] + 0.5 * h * k2[i]
    VM.derivatives_into(0.0, xt, u, p, k3, y)
    u[VM.ROAD_WHEEL_ANGLE] = a_end
    for i in range(n):
        xt[i] = xr[i] + h * k3[i]
    VM.derivatives_into(0.0, xt, u, p, k4, y)
    for i in range(n):
        xr[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@kernel
def wrap(a):
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@kernel
def lateral_error(x, y, kin):
    """Offset of (x, y) from the reference position, left of the reference heading positive (m)."""
    psi = kin[R_HEADING]
    return -(x - kin[R_X]) * math.sin(psi) + (y - kin[R_Y]) * math.cos(psi)


@kernel
def fill_errors(e, v_meas, r_meas, psi_meas, x_meas, y_meas, wheel_meas, v_ref, r_ref, wheel_ref, kin):
    """Error vector (actual minus intended) in the order of :data:`foma_control.design.ERROR_NAMES`."""
    e[E_LATERAL_VELOCITY] = v_meas - v_ref
    e[E_YAW_RATE] = r_meas - r_ref
    e[E_HEADING] = wrap(psi_meas - kin[R_HEADING])
    e[E_LATERAL] = lateral_error(x_meas, y_meas, kin)
    e[E_WHEEL] = wheel_meas - wheel_ref


@kernel
def feedforward_value(cn, j):
    """The feedforward of FOMA tick ``j`` [rad]: the plan aligned to the fired signal.

    On time (fired at the announced tick, or no plan): the plan itself. Early: at the fired tick the
    plan jumps to its announced-shot part. No fired signal at the announced tick: the withdrawal
    profile, until a late round fires within the window (then the shot part plays from its fired
    tick); a misfire, or a round after the window, keeps the withdrawal.
    """
    ff = cn.feedforward_rad
    a = cn.arm_tick
    f = cn.fired_tick
    if a < 0 or f == a or j < min(a, f if f >= 0 else a):
        return ff[j]
    last = ff.shape[0] - 1
    if 0 <= f <= a + cn.confirm_ticks and j >= f:
        return ff[min(j - f + a, last)]
    return cn.withdrawal_rad[j]


@kernel
def limit(raw, previous, cn):
    """Rate limit (per FOMA tick, from ``previous``), then angle limit [rad]."""
    step = cn.rate_limit_rad_s * cn.period_s
    out = max(previous - step, min(previous + step, raw))
    return max(-cn.angle_limit_rad, min(cn.angle_limit_rad, out))


@kernel
def preview_shift(cn, j):
    """(first event in the preview: 1/0, its shift in FOMA ticks from the announced tick) at tick ``j``.

    Not before the announcement. Fired (early, or late within the confirmation window): moved to the
    fired tick. Not fired by the announced tick: while within the window, ``waiting_imminent`` keeps it
    one tick ahead (else it is removed); after the window (misfire, or a later hang-fire): removed.
    """
    pv = cn.preview
    a = cn.arm_tick
    f = cn.fired_tick
    if a < 0 or j < pv.announce_tick:
        return 0, 0
    if 0 <= f <= j:
        if f <= a + cn.confirm_ticks:
            return 1, f - a
        return 0, 0
    if j < a:
        return 1, 0
    if j < a + cn.confirm_ticks and pv.waiting_imminent != 0:
        return 1, j + 1 - a
    return 0, 0


@kernel
def preview_step(xc, e, j, previous, cn, scratch):
    """One tick of the receding-horizon law: (limited, raw correction); ``xc`` holds the observer's
    prior estimate (updated every tick with the applied correction), ``scratch`` its corrected one."""
    pv = cn.preview
    n = pv.a.shape[0]
    for i in range(n):
        scratch[i] = xc[i]
    for r in range(e.shape[0]):
        innovation = e[r]
        for m in range(n):
            innovation -= pv.c[r, m] * xc[m]
        for i in range(n):
            scratch[i] += pv.observer_gain[i, r] * innovation
    armed, shift = preview_shift(cn, j)
    n_t = pv.term_rest.shape[0]
    js = j - shift
    first = armed != 0 and 0 <= js < n_t
    confirmed = 0 <= cn.fired_tick <= j
    term = 0.0
    if first and confirmed:
        term = pv.term_first[js]
    elif first:
        term = (pv.term_first_prior[j] if j < cn.arm_tick else pv.term_first[js]) * pv.unconfirmed_scale
    v = -pv.term_rest[j] - term - pv.gain[n] * previous
    for i in range(n):
        v -= pv.gain[i] * scratch[i]
    raw = previous + v
    out = limit(raw, previous, cn)
    for i in range(n):
        acc = pv.b[i] * out + pv.dist_rest[j, i]
        if first:
            acc += pv.dist_first[js, i]
        for m in range(n):
            acc += pv.a[i, m] * scratch[m]
        xc[i] = acc
    return out, raw


@kernel
def controller_step(xc, e, j, previous, cn, scratch):
    """One FOMA tick: (limited correction, raw correction). Updates ``xc`` unless limited, an observer's
    always (:class:`ControllerNumeric`; the receding-horizon law: :func:`preview_step`)."""
    if cn.preview.enabled != 0:
        return preview_step(xc, e, j, previous, cn, scratch)
    n = cn.a.shape[0]
    ne = e.shape[0]
    feedback = 0.0
    observer = False
    for i in range(n):
        feedback += cn.c[i] * xc[i]
        observer = observer or cn.applied_b[i] != 0.0
    for k in range(ne):
        feedback += cn.d[k] * e[k]
    raw = feedforward_value(cn, j) + feedback
    out = limit(raw, previous, cn)
    if out == raw or observer:
        for i in range(n):
            acc = cn.applied_b[i] * (out - feedback)
            for m in range(n):
                acc += cn.a[i, m] * xc[m]
            for k in range(ne):
                acc += cn.b[i, k] * e[k]
            scratch[i] = acc
        for i in range(n):
            xc[i] = scratch[i]
    return out, raw


@njit
def _repeated_ticks(cn, n_calls, xc, e, scratch):
    """``n_calls`` controller ticks over the run's FOMA ticks (errors held), for timing."""
    n_t = cn.preview.term_rest.shape[0]
    out = 0.0
    for i in range(n_calls):
        out, _ = controller_step(xc, e, i % n_t, out, cn, scratch)
    return out


def tick_cost_s(cn: ControllerNumeric, n_calls: int = 20000) -> float:
    """Wall time of one compiled controller tick [s] (median of 5 batches of ``n_calls``, compiled first)."""
    import time

    n = max(cn.a.shape[0], cn.preview.a.shape[0])
    xc, scratch, e = np.zeros(n), np.zeros(n), np.full(len(cn.d), 1e-3)
    _repeated_ticks(cn, 1, xc, e, scratch)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        _repeated_ticks(cn, n_calls, xc, e, scratch)
        times.append((time.perf_counter() - t0) / n_calls)
    return float(np.median(times))
