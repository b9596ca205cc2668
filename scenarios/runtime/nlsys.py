"""``as_nlsys()``: the coupled plant (vehicle + steering plant) as a python-control ``NonlinearIOSystem``.

For users who design in python-control. One model definition: the update function calls the same
compiled derivatives as the loop (:func:`vehicle.model.evaluate_into`,
:func:`steering.plant.derivatives_into`), with the aligning moment fed from the vehicle to the plant
continuously. Inputs (named): ``armature_voltage_v`` (SIL actuator) or ``road_wheel_angle_rad``
(ideal actuator), then ``disturbance_fx_n``, ``disturbance_fy_n``, ``disturbance_mx_nm``,
``disturbance_mz_nm`` (loads at the CG, vehicle frame, as the firing load path gives them). States:
the vehicle's :data:`vehicle.model.STATE_NAMES` then (SIL) the plant's
:data:`steering.plant.STATE_NAMES`. Outputs: :data:`OUTPUT_NAMES`. Vehicle parameters: the first
road-friction segment of the closed loop.
"""

from __future__ import annotations

import control
import numpy as np

from scenarios.runtime import loop as L
from scenarios.core.jit import njit
from steering import plant as SP
from vehicle import model as VM

DISTURBANCE_NAMES = ("disturbance_fx_n", "disturbance_fy_n", "disturbance_mx_nm", "disturbance_mz_nm")
OUTPUT_NAMES = ("yaw_rate_rad_s", "heading_rad", "lateral_velocity_m_s", "world_x_m", "world_y_m",
                "road_wheel_angle_rad", "aligning_moment_nm")


@njit
def coupled_derivatives(y, u, sil, p, sp, aligning_index, uv, yv, us, dy):
    """d/dt [vehicle, plant (SIL)] for inputs ``u`` = (voltage or wheel angle, Fx, Fy, Mx, Mz)."""
    nv = VM.N_STATES
    xv = y[:nv]
    uv[VM.DISTURBANCE_FX] = u[1]
    uv[VM.DISTURBANCE_FY] = u[2]
    uv[VM.DISTURBANCE_MX] = u[3]
    uv[VM.DISTURBANCE_MZ] = u[4]
    uv[VM.ROAD_WHEEL_ANGLE] = y[nv + SP.X_ROAD_WHEEL_ANGLE] if sil else u[0]
    VM.evaluate_into(0.0, xv, uv, p, dy[:nv], yv)
    if sil:
        us[SP.U_VOLTAGE] = u[0]
        us[SP.U_ALIGNING_MOMENT] = yv[aligning_index]
        SP.derivatives_into(y[nv:], us, sp, dy[nv:])
    return uv[VM.ROAD_WHEEL_ANGLE], yv[aligning_index]


def as_nlsys(closed, name: str = "foma_plant") -> control.NonlinearIOSystem:
    """The coupled plant of a built closed loop (:func:`scenarios.runtime.compose.build_closed_loop`)."""
    (_, _, _, _, _, _, vps, _, xv0, kind, sp, _, xs0, ai, *_rest) = closed.args
    if kind == L.ACTUATOR_RIG:
        raise ValueError("as_nlsys: a rig closed loop has no plant on the host")
    sil = kind == L.ACTUATOR_SIL
    p = vps[0]
    n = VM.N_STATES + (SP.N_STATES if sil else 0)
    uv, yv, us = np.zeros(VM.N_INPUTS), np.zeros(VM.N_OUTPUTS), np.zeros(SP.N_INPUTS)

    def _eval(x, u):
        dy = np.zeros(n)
        y = np.ascontiguousarray(x, dtype=np.float64)
        if not sil:
            y = np.concatenate([y, np.zeros(SP.N_STATES)])
            dy = np.zeros(n + SP.N_STATES)
        wheel, moment = coupled_derivatives(y, np.ascontiguousarray(u, dtype=np.float64), sil, p, sp, ai,
                                            uv, yv, us, dy)
        return dy[:n], wheel, moment

    def updfcn(t, x, u, params):
        return _eval(x, u)[0]

    def outfcn(t, x, u, params):
        _, wheel, moment = _eval(x, u)
        return np.array([x[VM.YAW_RATE], x[VM.HEADING], x[VM.LATERAL_VELOCITY], x[VM.WORLD_X], x[VM.WORLD_Y],
                         wheel, moment])

    first = "armature_voltage_v" if sil else "road_wheel_angle_rad"
    states = list(VM.STATE_NAMES) + ([f"steering_{s}" for s in SP.STATE_NAMES] if sil else [])
    sys = control.nlsys(updfcn, outfcn, states=states, inputs=[first, *DISTURBANCE_NAMES],
                        outputs=list(OUTPUT_NAMES), name=name)
    return sys


def initial_state(closed) -> np.ndarray:
    """The closed loop's state at time zero in the order of :func:`as_nlsys`'s states."""
    xv0, kind, xs0 = closed.args[8], closed.args[9], closed.args[12]
    return np.concatenate([xv0, xs0]) if kind == L.ACTUATOR_SIL else np.array(xv0, dtype=float)


#: input samples per base step of :func:`loop_inputs` (the recoil pulse is resolved at h/10)
INPUT_SAMPLES_PER_TICK = 10


def loop_inputs(closed, traces: np.ndarray, n_ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """Time points and inputs of :func:`as_nlsys` that replay the loop's run over ticks ``0..n_ticks``.

    First input: the loop's held discrete input (SIL: armature voltage; ideal: road-wheel command)
    as a zero-order hold, with a point 1 ns before each tick so the step falls at the tick; then the
    recoil loads at the CG on a grid of ``h / INPUT_SAMPLES_PER_TICK``, with the heading of the trace.
    Returns ``(t of shape (m,), u of shape (5, m))``.
    """
    from firing.loadpath import FX, FY, MX, MZ, firing_loads_into

    h, kind, recoil, turret = closed.args[1], closed.args[9], closed.args[14], closed.args[15]
    n = int(n_ticks)
    held = traces[:n, L.COL["motor_voltage_v" if kind == L.ACTUATOR_SIL else "wheel_angle_cmd_rad"]]
    ticks = np.arange(n + 1) * h
    fine = np.unique(np.concatenate([np.arange(n * INPUT_SAMPLES_PER_TICK + 1) * (h / INPUT_SAMPLES_PER_TICK),
                                     ticks[1:] - 1e-9]))
    u0 = held[np.clip(np.searchsorted(ticks, fine, side="right") - 1, 0, n - 1)]
    heading = np.interp(fine, traces[:, 0], traces[:, L.COL["heading_rad"]])
    loads = np.zeros(6)
    dist = np.zeros((4, fine.size))
    for i, t in enumerate(fine):
        firing_loads_into(t, heading[i], recoil, turret, loads)
        dist[:, i] = loads[FX], loads[FY], loads[MX], loads[MZ]
    return fine, np.vstack([u0, dist])
