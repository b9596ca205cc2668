"""Yaw-plane single-track model of a vehicle with 2 to 5 axles: states, inputs, outputs, dynamics.

Equations (x forward, y left, z up; axle i at ``x_i`` from the CG; ``k_i`` its steer ratio)::

    alpha_i = (v_y + x_i*r)/u - k_i*delta              geometric slip angle (small angles)
    d(alpha'_i)/dt = (u/sigma)*(alpha_i - alpha'_i)     tyre relaxation (when enabled)
    F_yi = axle force at the (relaxed) slip and the left/right loads
    m*(dv_y/dt + u*r) - m_s*h*phi'' = sum F_yi + F_y,dist
    I_z*dr/dt = sum x_i*F_yi + M_z,dist
    (I_xs + m_s*h^2)*phi'' - m_s*h*(dv_y/dt + u*r) = (m_s*g*h - K_phi)*phi - C_phi*phi' + M_x,roll axis
    du/dt = a_x,cmd + F_x,dist/m

with ``h`` the sprung-mass CG height above the (horizontal) roll axis and
``M_x,roll axis = M_x,dist - (h_cg - h_rc)*F_y,dist`` (the disturbance moment is given about the CG).
Left/right loads of axle i: ``F_z,i/2 -/+ dF_i`` with
``dF_i = (K_phi,i*phi + C_phi,i*phi' + h_rc*F_yi)/t_i`` (positive roll = right side down, the
right tyre gains ``dF_i``). The roll-centre term depends on ``F_yi`` which depends on the loads:
for the Magic Formula tyre the fixed point ``dF = g(dF) = dF_elastic + h_rc F_y(dF) / t`` is solved
per axle by ``LOAD_TRANSFER_PASSES`` = 3 evaluations: the first with the elastic transfer only, the
second at ``g`` of the first, the third at the secant step on ``g(dF) - dF`` through the first two.
The map contracts by about 0.05-0.07 at 0.4 g (the force depends on the transfer through the load
sensitivity only), so two plain passes would leave 3-6 % of the roll-centre term (-0.27 % yaw rate,
+2.4 % understeer at 0.42 g); the secant step leaves a residual ``|g(dF) - dF|`` of at most 6e-4 of
it (5.4 N; ``python -m studies.load_transfer_cost`` prints the residuals and the cost).
The forces and the aligning moments are those of the last evaluation, at the loads of its transfer.
Without the roll DOF there is no lateral load transfer. The aligning moment is
evaluated only for steered axles (``k_i != 0``), at the final loads.

The state vector always has ``N_STATES`` entries (roll and relaxation slots for 5 axles); slots of
disabled features and of absent axles have zero derivative and keep their initial value (zero).
"""

from __future__ import annotations

import math

import numpy as np

from scenarios.core.jit import kernel, njit
from vehicle.params import MAX_AXLES
from vehicle.tyre import mf_force8, mf_moment4

LATERAL_VELOCITY = 0
YAW_RATE = 1
HEADING = 2
WORLD_X = 3
WORLD_Y = 4
FORWARD_SPEED = 5
ROLL_ANGLE = 6
ROLL_RATE = 7
TRANSIENT_SLIP_0 = 8
N_STATES = TRANSIENT_SLIP_0 + MAX_AXLES

STATE_NAMES = (
    "lateral_velocity_m_s",
    "yaw_rate_rad_s",
    "heading_rad",
    "world_x_m",
    "world_y_m",
    "forward_speed_m_s",
    "roll_angle_rad",
    "roll_rate_rad_s",
) + tuple(f"axle{i + 1}_transient_slip_rad" for i in range(MAX_AXLES))

ROAD_WHEEL_ANGLE = 0
DISTURBANCE_FX = 1
DISTURBANCE_FY = 2
DISTURBANCE_MX = 3
DISTURBANCE_MZ = 4
LONGITUDINAL_ACCEL = 5
N_INPUTS = 6

#: Inputs. Disturbances act on the hull, at (forces) and about (moments) the CG, body axes.
#: ``longitudinal_accel_m_s2`` is the net acceleration the drive line produces (speed profile).
INPUT_NAMES = (
    "road_wheel_angle_rad",
    "disturbance_fx_n",
    "disturbance_fy_n",
    "disturbance_mx_nm",
    "disturbance_mz_nm",
    "longitudinal_accel_m_s2",
)

OUT_YAW_RATE = 0
OUT_LATERAL_ACCEL = 1
OUT_SIDESLIP = 2
OUT_HEADING = 3
OUT_WORLD_X = 4
OUT_WORLD_Y = 5
OUT_FORWARD_SPEED = 6
OUT_ROLL_ANGLE = 7
OUT_ALIGNING_MOMENT = 8
OUT_ALIGNING_MOMENT_PER_WHEEL = 9
OUT_AXLE_SLIP_0 = 10
OUT_AXLE_FORCE_0 = OUT_AXLE_SLIP_0 + MAX_AXLES
OUT_AXLE_TRANSFER_0 = OUT_AXLE_FORCE_0 + MAX_AXLES
N_OUTPUTS = OUT_AXLE_TRANSFER_0 + MAX_AXLES

OUTPUT_NAMES = (
    "yaw_rate_rad_s",
    "lateral_accel_m_s2",
    "sideslip_rad",
    "heading_rad",
    "world_x_m",
    "world_y_m",
    "forward_speed_m_s",
    "roll_angle_rad",
    "aligning_moment_nm",
    "aligning_moment_per_wheel_nm",
) + tuple(f"axle{i + 1}_slip_angle_rad" for i in range(MAX_AXLES)) + tuple(
    f"axle{i + 1}_lateral_force_n" for i in range(MAX_AXLES)
) + tuple(f"axle{i + 1}_load_transfer_n" for i in range(MAX_AXLES))

#: tyre-force evaluations per axle pair for the load-transfer fixed point (roll on): a plain step, then a
#: secant step, then the forces at that transfer. A fixed count, not a stop on a tolerance: a stop that
#: depends on the state makes the derivative a piecewise function of it (finite-difference Jacobians
#: and RK4's order see the jumps). At 0.4 g on the 8x8 the residual is 0.5-5.4 N, 1e-4 to 6e-4 of the
#: roll-centre term (``python -m studies.load_transfer_cost``); a fourth evaluation costs +35 %.
LOAD_TRANSFER_PASSES = 3


@njit
def evaluate(t, x, u, p):
    """Derivatives and outputs at one point; returns new arrays ``(dx, y)``.

    See :func:`evaluate_into` for the contract and the output definitions.
    """
    dx = np.zeros(N_STATES)
    y = np.zeros(N_OUTPUTS)
    evaluate_into(t, x, u, p, dx, y)
    return dx, y


@kernel
def evaluate_into(t, x, u, p, dx, y):
    """Write the derivatives into ``dx`` (``N_STATES``) and the outputs into ``y`` (``N_OUTPUTS``).

    Every entry of both arrays is overwritten (no allocation: for loops compiled with numba).
    :func:`derivatives_into` gives ``dx`` alone, the same numbers without the output-only work.

    Contract: ``x`` has ``N_STATES`` entries with forward speed > 0, ``u`` has ``N_INPUTS``,
    ``p`` is a :class:`vehicle.params.VehicleNumeric`. ``t`` is unused (time-invariant model).

    Outputs (``OUTPUT_NAMES``): ``lateral_accel_m_s2`` is ``dv_y/dt + u*r`` at the CG in body axes;
    ``aligning_moment_nm`` is the sum over steered axles of ``k_i*M_z,i`` (ISO sign, positive
    turns the wheels to the left): the moment the tyres apply to the actuator's road-wheel angle
    coordinate, i.e. to the whole steering system. ``aligning_moment_per_wheel_nm`` is that moment
    divided by the two wheels of the actuated axle: the load of one actuated road-wheel assembly,
    as in a steering plant that models a single road wheel (paper section 2).
    """
    _evaluate(x, u, p, dx, y, True)


@kernel
def derivatives_into(t, x, u, p, dx, y):
    """Write the derivatives alone into ``dx``: as :func:`evaluate_into`, without the aligning moments
    and the outputs (RK4 stages that need no output); ``y`` (``N_OUTPUTS``) is working storage.

    The project's model-function signature (:func:`steering.plant.derivatives_into` alike).
    """
    _evaluate(x, u, p, dx, y, False)


@kernel(inline="always")
def _axle_slot(y, p, a):
    """(slip angle [rad], elastic transfer [N], half static load [N], track [m]) of axle ``a`` from ``y``'s
    per-axle slots; an axle the vehicle does not have carries nothing (zeros, a unit track)."""
    if a < p.axle_x_m.shape[0]:
        return y[OUT_AXLE_SLIP_0 + a], y[OUT_AXLE_TRANSFER_0 + a], 0.5 * p.axle_static_load_n[a], p.axle_track_m[a]
    return 0.0, 0.0, 0.0, 1.0


@kernel(inline="always")
def _next_transfer(k, elastic, fy, track, h_rc, transfer, prev_transfer, prev_residual):
    """Iteration ``k`` of one axle's load-transfer fixed point (module docstring): the residual
    ``r = g(T) - T`` at the transfer ``T`` [N] and the axle force ``fy`` [N], then a plain step (``k`` 0,
    or where the secant is undefined) or the secant step on ``r``. Returns (next T, T, r) [N]."""
    r = elastic + h_rc * fy / track - transfer
    step = r
    if k > 0 and r != prev_residual:
        step = -r * (transfer - prev_transfer) / (r - prev_residual)
    return transfer + step, transfer, r


@kernel(inline="always")
def _store_axle(a, p, transfer, fy, y):
    """Write axle ``a``'s force ``fy`` [N] and final transfer [N] into ``y`` (when the vehicle has it)."""
    if a < p.axle_x_m.shape[0]:
        y[OUT_AXLE_FORCE_0 + a] = fy
        y[OUT_AXLE_TRANSFER_0 + a] = transfer


@kernel(inline="always")
def _pair_aligning(a, p, alpha_a, alpha_b, fy, fz, with_outputs):
    """``k_a M_z,a + k_a+1 M_z,a+1`` [N m] of axles ``a`` and ``a + 1``, their four tyres' moments in one call
    (``alpha_*`` [rad]; ``fy``, ``fz``: the tyres' forces and loads [N], left and right of each axle). An
    absent or unsteered axle adds nothing; 0 without ``with_outputs``."""
    n = p.axle_x_m.shape[0]
    ka = p.axle_steer_ratio[a] if a < n else 0.0
    kb = p.axle_steer_ratio[a + 1] if a + 1 < n else 0.0
    if not with_outputs or (ka == 0.0 and kb == 0.0):
        return 0.0
    m = mf_moment4((alpha_a, -alpha_a, alpha_b, -alpha_b), fz, fy, p.mf_coefficients, p.road_friction_scale)
    out = 0.0
    if ka != 0.0:
        out += ka * (m[0] - m[1])
    if kb != 0.0:
        out += kb * (m[2] - m[3])
    return out


@kernel(inline="always")
def _mf_axle_quad(i, p, passes, with_outputs, y):
    """Magic Formula forces of axles ``i`` to ``i + 3`` (those the vehicle has), eight tyres per evaluation.

    Reads each axle's slip angle and elastic load transfer from ``y``'s per-axle slots, writes its
    lateral force and final load transfer there (``passes`` evaluations of the load-transfer fixed
    point, see the module docstring; the axles' iterations are independent, so all four share each
    tyre call). Returns the axles' ``(k_i M_z,i + k_i+1 M_z,i+1) + (k_i+2 M_z,i+2 + k_i+3 M_z,i+3)``
    (0 unless ``with_outputs``; :func:`_pair_aligning`). Inlined at numba's IR level: a call passes the
    arrays of ``p`` field by field (15 % of the evaluation, measured).
    """
    c = p.mf_coefficients
    mu = p.road_friction_scale
    h_rc = p.roll_centre_height_m
    al0, el0, hf0, tr0 = _axle_slot(y, p, i)
    al1, el1, hf1, tr1 = _axle_slot(y, p, i + 1)
    al2, el2, hf2, tr2 = _axle_slot(y, p, i + 2)
    al3, el3, hf3, tr3 = _axle_slot(y, p, i + 3)
    t0, t1, t2, t3 = el0, el1, el2, el3
    pt0 = pt1 = pt2 = pt3 = 0.0
    pr0 = pr1 = pr2 = pr3 = 0.0
    f = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    fz = f
    for k in range(passes):
        fz = (max(hf0 - t0, 0.0), max(hf0 + t0, 0.0), max(hf1 - t1, 0.0), max(hf1 + t1, 0.0),
              max(hf2 - t2, 0.0), max(hf2 + t2, 0.0), max(hf3 - t3, 0.0), max(hf3 + t3, 0.0))
        # the right tyre of each axle is the mirrored left one: -F_y(-alpha)
        f = mf_force8((al0, -al0, al1, -al1, al2, -al2, al3, -al3), fz, c, mu)
        if k + 1 == passes:
            break
        t0, pt0, pr0 = _next_transfer(k, el0, f[0] - f[1], tr0, h_rc, t0, pt0, pr0)
        t1, pt1, pr1 = _next_transfer(k, el1, f[2] - f[3], tr1, h_rc, t1, pt1, pr1)
        t2, pt2, pr2 = _next_transfer(k, el2, f[4] - f[5], tr2, h_rc, t2, pt2, pr2)
        t3, pt3, pr3 = _next_transfer(k, el3, f[6] - f[7], tr3, h_rc, t3, pt3, pr3)
    _store_axle(i, p, t0, f[0] - f[1], y)
    _store_axle(i + 1, p, t1, f[2] - f[3], y)
    _store_axle(i + 2, p, t2, f[4] - f[5], y)
    _store_axle(i + 3, p, t3, f[6] - f[7], y)
    return (_pair_aligning(i, p, al0, al1, (f[0], f[1], f[2], f[3]), (fz[0], fz[1], fz[2], fz[3]), with_outputs)
            + _pair_aligning(i + 2, p, al2, al3, (f[4], f[5], f[6], f[7]), (fz[4], fz[5], fz[6], fz[7]), with_outputs))


@kernel
def _evaluate(x, u, p, dx, y, with_outputs):
    """Derivatives into ``dx``; ``y`` holds the per-axle slip, force and transfer (the outputs' slots)
    during the evaluation and, ``with_outputs``, receives every output."""
    dx[:] = 0.0
    if with_outputs:
        y[:] = 0.0
    n = p.axle_x_m.shape[0]
    vy = x[LATERAL_VELOCITY]
    r = x[YAW_RATE]
    psi = x[HEADING]
    speed = x[FORWARD_SPEED]
    phi = x[ROLL_ANGLE]
    phid = x[ROLL_RATE]
    delta = u[ROAD_WHEEL_ANGLE]
    fy_dist = u[DISTURBANCE_FY]
    roll_on = p.roll_enabled > 0.5
    relax_on = p.relaxation_enabled > 0.5
    h_rc = p.roll_centre_height_m
    k_roll = 0.0
    c_roll = 0.0
    for i in range(n):
        alpha_geo = (vy + p.axle_x_m[i] * r) / speed - p.axle_steer_ratio[i] * delta
        if relax_on:
            alpha = x[TRANSIENT_SLIP_0 + i]
            dx[TRANSIENT_SLIP_0 + i] = speed / p.relaxation_length_m * (alpha_geo - alpha)
        else:
            alpha = alpha_geo
        elastic = 0.0
        if roll_on:
            k_roll += p.axle_roll_stiffness_nm_per_rad[i]
            c_roll += p.axle_roll_damping_nms_per_rad[i]
            elastic = (p.axle_roll_stiffness_nm_per_rad[i] * phi
                       + p.axle_roll_damping_nms_per_rad[i] * phid) / p.axle_track_m[i]
        y[OUT_AXLE_SLIP_0 + i] = alpha
        y[OUT_AXLE_TRANSFER_0 + i] = elastic
    aligning = 0.0
    if p.tyre_model > 0.5:
        passes = LOAD_TRANSFER_PASSES if roll_on else 1
        for i in range(0, n, 4):
            aligning += _mf_axle_quad(i, p, passes, with_outputs, y)
    else:
        for i in range(n):
            alpha = y[OUT_AXLE_SLIP_0 + i]
            fy = -p.axle_cornering_stiffness_n_per_rad[i] * alpha
            aligning += p.axle_steer_ratio[i] * (p.axle_aligning_stiffness_nm_per_rad[i] * alpha)
            y[OUT_AXLE_FORCE_0 + i] = fy
            if roll_on:
                y[OUT_AXLE_TRANSFER_0 + i] += h_rc * fy / p.axle_track_m[i]
    sum_f = 0.0
    sum_m = 0.0
    for i in range(n):
        fy = y[OUT_AXLE_FORCE_0 + i]
        sum_f += fy
        sum_m += p.axle_x_m[i] * fy
    m = p.mass_kg
    force = sum_f + fy_dist
    if roll_on:
        ms = p.sprung_mass_kg
        h = p.sprung_cg_above_roll_axis_m
        inertia = p.roll_inertia_about_axis_kgm2
        mx_axis = u[DISTURBANCE_MX] - (p.cg_height_m - h_rc) * fy_dist
        rhs = (ms * p.gravity_m_s2 * h - k_roll) * phi - c_roll * phid + mx_axis
        det = m * inertia - (ms * h) ** 2
        accel = (inertia * force + ms * h * rhs) / det
        dx[ROLL_ANGLE] = phid
        dx[ROLL_RATE] = (ms * h * force + m * rhs) / det
    else:
        accel = force / m
    dx[LATERAL_VELOCITY] = accel - speed * r
    dx[YAW_RATE] = (sum_m + u[DISTURBANCE_MZ]) / p.yaw_inertia_kgm2
    dx[HEADING] = r
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    dx[WORLD_X] = speed * cpsi - vy * spsi
    dx[WORLD_Y] = speed * spsi + vy * cpsi
    dx[FORWARD_SPEED] = u[LONGITUDINAL_ACCEL] + u[DISTURBANCE_FX] / m
    if not with_outputs:
        return
    y[OUT_YAW_RATE] = r
    y[OUT_LATERAL_ACCEL] = accel
    y[OUT_SIDESLIP] = math.atan2(vy, speed)
    y[OUT_HEADING] = psi
    y[OUT_WORLD_X] = x[WORLD_X]
    y[OUT_WORLD_Y] = x[WORLD_Y]
    y[OUT_FORWARD_SPEED] = speed
    y[OUT_ROLL_ANGLE] = phi
    y[OUT_ALIGNING_MOMENT] = aligning
    y[OUT_ALIGNING_MOMENT_PER_WHEEL] = aligning / p.wheels_on_actuated_axle


@njit
def derivatives(t, x, u, p):
    """State derivative ``dx/dt`` (see :func:`evaluate` for the contract)."""
    return evaluate(t, x, u, p)[0]


@njit
def outputs(t, x, u, p):
    """Outputs ``OUTPUT_NAMES`` (see :func:`evaluate`)."""
    return evaluate(t, x, u, p)[1]


def initial_state(speed_mps: float) -> np.ndarray:
    """Straight running at ``speed_mps`` (> 0) from the origin, heading 0, all else zero."""
    if not speed_mps > 0.0:
        raise ValueError(f"speed_mps: must be > 0, got {speed_mps!r}")
    x = np.zeros(N_STATES)
    x[FORWARD_SPEED] = speed_mps
    return x


@njit
def speed_profile(t, times_s, speeds_mps):
    """Piecewise-linear speed profile: ``(speed m/s, acceleration m/s^2)`` at time ``t``.

    ``times_s`` strictly increasing; before the first and from the last point on the speed is held;
    at a breakpoint the acceleration of the segment that starts there is returned.
    Feed the acceleration to the ``longitudinal_accel_m_s2`` input.
    """
    n = times_s.shape[0]
    if t < times_s[0]:
        return speeds_mps[0], 0.0
    if t >= times_s[n - 1]:
        return speeds_mps[n - 1], 0.0
    j = np.searchsorted(times_s, t, side="right") - 1
    slope = (speeds_mps[j + 1] - speeds_mps[j]) / (times_s[j + 1] - times_s[j])
    return speeds_mps[j] + slope * (t - times_s[j]), slope


def simulate(p, x0: np.ndarray, t_end_s: float, step_s: float, inputs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fixed-step classical RK4 with inputs evaluated at the stage times (an offline helper).

    Args:
        p: :class:`vehicle.params.VehicleNumeric`.
        x0: initial state (``N_STATES``).
        t_end_s, step_s: end time and step (s); the number of steps is ``round(t_end/step)``.
        inputs: callable ``inputs(t, x) -> u`` (``N_INPUTS`` array), e.g. recoil loads at ``t``.

    Returns:
        (t of shape (k+1,), x of shape (k+1, N_STATES), y of shape (k+1, N_OUTPUTS)).
    """
    steps = int(round(t_end_s / step_s))
    h = step_s
    ts = np.arange(steps + 1) * h
    xs = np.empty((steps + 1, N_STATES))
    ys = np.empty((steps + 1, N_OUTPUTS))
    x = np.array(x0, dtype=np.float64)
    for k in range(steps):
        t = ts[k]
        u1 = inputs(t, x)
        k1, y = evaluate(t, x, u1, p)
        xs[k], ys[k] = x, y
        x2 = x + 0.5 * h * k1
        k2 = derivatives(t + 0.5 * h, x2, inputs(t + 0.5 * h, x2), p)
        x3 = x + 0.5 * h * k2
        k3 = derivatives(t + 0.5 * h, x3, inputs(t + 0.5 * h, x3), p)
        x4 = x + h * k3
        k4 = derivatives(t + h, x4, inputs(t + h, x4), p)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    xs[steps] = x
    ys[steps] = evaluate(ts[steps], x, inputs(ts[steps], x), p)[1]
    return ts, xs, ys
