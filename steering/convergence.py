"""Convergence study of the fixed-step plant integration against an implicit reference.

The closed tracking loop (SILS mode) is run twice over the same ticks: once with the
production integrator (:func:`steering.integrator.rk4_hold`, ``n`` RK4 sub-steps per
1 ms tick) and once with scipy's Radau (implicit, order 5) at tight tolerances, each
tick integrated separately with the controller's held voltage. Because the controller
is the same discrete map in both runs, the difference is the plant integration error
(propagated through the feedback). Halving the sub-step must divide the error by
2**4 for classical RK4; the observed order is the least-squares slope of
log(error) against log(step).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from steering import plant as P
from steering.control import N_CONTROLLER_STATES, cascade_reset, cascade_step
from steering.experiments import TrackingCase, mode_setup
from steering.integrator import DEFAULT_SUBSTEPS
from steering.simulate import simulate_tracking

NOMINAL_ORDER = 4
STUDY_CASE = TrackingCase("sine", 4.5, 1.0)
REFERENCE_RTOL = 1e-11


def _absolute_tolerances() -> np.ndarray:
    atol = np.full(P.N_STATES, 1e-12)
    for i in (P.X_SUPPLY_PRESSURE, P.X_LEFT_PRESSURE, P.X_RIGHT_PRESSURE):
        atol[i] = 1e-4  # Pa: 1e-10 of the 1e6 Pa working pressures
    atol[P.X_CURRENT] = 1e-9
    return atol


def radau_tracking(wheel_ref_rad: np.ndarray, plant, cascade, x0: np.ndarray) -> np.ndarray:
    """Road-wheel angle at every tick with the plant integrated by Radau (exact sensors)."""
    dt = cascade.sample_time_s
    x = np.array(x0, dtype=float)
    s = np.zeros(N_CONTROLLER_STATES)
    cascade_reset(s, wheel_ref_rad[0], x[P.X_ROAD_WHEEL_ANGLE], x[P.X_COLUMN_ANGLE], cascade)
    u = np.zeros(P.N_INPUTS)
    atol = _absolute_tolerances()
    wheel = np.empty(wheel_ref_rad.shape[0])
    for k, ref in enumerate(wheel_ref_rad):
        wheel[k] = x[P.X_ROAD_WHEEL_ANGLE]
        u[P.U_VOLTAGE] = cascade_step(ref, x[P.X_ROAD_WHEEL_ANGLE], x[P.X_COLUMN_ANGLE], cascade, s)[0]
        held = u.copy()
        sol = solve_ivp(
            lambda t, y: P.derivatives(t, y, held, plant),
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


def convergence_study(
    duration_s: float = 0.5, substeps: tuple[int, ...] = (4, 6, 8, 12)
) -> dict[str, object]:
    """Errors of the fixed-step loop for each sub-step count against the Radau reference.

    Returns the ``convergence`` block of ``validation.json``: nominal and observed order,
    the error at the default sub-step count, and the per-step errors [rad].
    """
    setup = mode_setup("sils")
    plant = setup.plant.numeric()
    cascade = setup.control.numeric(setup.plant, compensate=False)
    dt = cascade.sample_time_s
    time_s = np.arange(round(duration_s / dt)) * dt
    ref = STUDY_CASE.reference(time_s)
    x0 = P.neutral_state(plant)
    reference = radau_tracking(ref, plant, cascade, x0)

    def max_error(n: int) -> float:
        traces = simulate_tracking(ref, plant, cascade, n_substeps=n, x0=x0)
        return float(np.max(np.abs(traces["wheel_angle_rad"] - reference)))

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
            f"scipy solve_ivp Radau, rtol={REFERENCE_RTOL:g}, per-tick restart with the held voltage; "
            f"SILS loop, {STUDY_CASE.kind} {STUDY_CASE.amplitude_deg} deg {STUDY_CASE.freq_hz} Hz, "
            f"{duration_s:g} s"
        ),
        "duration_s": duration_s,
        "observed_order_is_nominal": math.isfinite(observed) and abs(observed - NOMINAL_ORDER) <= 0.5,
    }
