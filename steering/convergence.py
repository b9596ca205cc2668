"""Convergence study of the fixed-step plant integration against an implicit reference.

The voltage sequence of a closed SILS tracking run (:data:`STUDY_CASE`, with the outer
clamp at :data:`STUDY_COLUMN_REFERENCE_LIMIT_RAD`) is replayed on the
plant with the steering wheel free: once with the production integrator
(:func:`steering.integrator.rk4_hold`, ``n`` RK4 sub-steps per 1 ms tick) and once with
scipy's Radau (implicit, order 5) at tight tolerances, restarted at every tick with
the held voltage. Replaying the voltage isolates the plant integration: in closed loop
the controller's clamping anti-windup switches on comparisons, so round-off-sized
differences could flip a branch and blur the order. Halving the sub-step must divide
the error by 2**4 for classical RK4; the observed order is the least-squares slope of
log(error) against log(step).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from steering import plant as P
from steering.experiments import TrackingCase, mode_setup
from steering.integrator import DEFAULT_SUBSTEPS
from steering.simulate import run_open_loop, simulate_tracking

NOMINAL_ORDER = 4
STUDY_CASE = TrackingCase("sine", 4.5, 1.0)
#: outer clamp of the SILS run whose voltage is replayed: the lock travel, which bounds the column rate
#: to 6.2 rad/s so the regularised friction bands are crossed over several sub-steps and the error is
#: in RK4's asymptotic range (observed order 4.03). With the SILS preset's 60 rad the column reverses
#: faster, the bands are crossed within one or two sub-steps and the observed order over 4-12 sub-steps
#: drops to 2.97 (errors 6.3e-11 rad at 4 sub-steps, 3.7e-12 at 10: MODEL_NOTES N2)
STUDY_COLUMN_REFERENCE_LIMIT_RAD = 16.8
REFERENCE_RTOL = 1e-12


def _absolute_tolerances() -> np.ndarray:
    atol = np.full(P.N_STATES, 1e-12)
    for i in (P.X_SUPPLY_PRESSURE, P.X_LEFT_PRESSURE, P.X_RIGHT_PRESSURE):
        atol[i] = 1e-4  # Pa: 1e-10 of the 1e6 Pa working pressures
    atol[P.X_CURRENT] = 1e-9
    return atol


def radau_replay(voltage_v: np.ndarray, plant, x0: np.ndarray, dt: float) -> np.ndarray:
    """Road-wheel angle at every tick with the plant integrated by Radau, voltage held per tick."""
    x = np.array(x0, dtype=float)
    atol = _absolute_tolerances()
    wheel = np.empty(voltage_v.shape[0])
    for k, voltage in enumerate(voltage_v):
        wheel[k] = x[P.X_ROAD_WHEEL_ANGLE]
        held = np.zeros(P.N_INPUTS)
        held[P.U_VOLTAGE] = voltage
        sol = solve_ivp(
            lambda t, y, u=held: P.derivatives(t, y, u, plant),
            (0.0, dt),
            x,
            method="Radau",
            rtol=REFERENCE_RTOL,
            atol=atol,
        )
        if not sol.success:
            raise RuntimeError(f"Radau reference failed at tick {k}: {sol.message}")
        x = sol.y[:, -1]
    return wheel


def convergence_study(duration_s: float = 0.5, substeps: tuple[int, ...] = (4, 6, 8, 12)) -> dict[str, object]:
    """Errors of the fixed-step loop for each sub-step count against the Radau reference.

    Returns the ``convergence`` block of ``validation.json``: nominal and observed order,
    the error at the default sub-step count, and the per-step errors [rad].
    """
    setup = mode_setup("sils")
    plant = setup.plant.numeric()
    control = setup.control.model_copy(update={"column_reference_limit_rad": STUDY_COLUMN_REFERENCE_LIMIT_RAD})
    cascade = control.numeric(setup.plant, compensate=False)
    dt = cascade.sample_time_s
    time_s = np.arange(round(duration_s / dt)) * dt
    ref = STUDY_CASE.reference(time_s)
    x0 = P.neutral_state(plant)
    voltage = simulate_tracking(ref, plant, cascade, x0=x0)["motor_voltage_v"]
    reference = radau_replay(voltage, plant, x0, dt)
    zeros = np.zeros_like(voltage)

    def max_error(n: int) -> float:
        replay = run_open_loop(zeros, voltage, zeros, 0.0, x0, plant, dt, n)
        return float(np.max(np.abs(replay[:, 0] - reference)))

    errors = {n: max_error(n) for n in substeps}
    steps = np.array([dt / n for n in substeps])
    observed = float(np.polyfit(np.log(steps), np.log([errors[n] for n in substeps]), 1)[0])
    return {
        "nominal_order": NOMINAL_ORDER,
        "observed_order": observed,
        "error_at_default_step_rad": max_error(DEFAULT_SUBSTEPS),
        "default_substeps": DEFAULT_SUBSTEPS,
        "substep_s": {str(n): dt / n for n in substeps},
        "max_error_rad": {str(n): errors[n] for n in substeps},
        "reference": (
            f"scipy solve_ivp Radau, rtol={REFERENCE_RTOL:g}, per-tick restart with the held voltage "
            f"of a SILS run ({STUDY_CASE.kind} {STUDY_CASE.amplitude_deg} deg {STUDY_CASE.freq_hz} Hz, outer clamp "
            f"{STUDY_COLUMN_REFERENCE_LIMIT_RAD:g} rad), "
            f"{duration_s:g} s"
        ),
        "duration_s": duration_s,
        "observed_order_is_nominal": math.isfinite(observed) and abs(observed - NOMINAL_ORDER) <= 0.5,
    }
