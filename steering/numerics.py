"""Stability bound of the steering plant's RK4 sub-step, from the plant's linearisation.

The loop (:mod:`scenarios.runtime.loop`) integrates the steering plant with classical RK4 at the sub-step
``h_s = base_step_s / actuator.substeps``. Explicit RK4 is stable for a linear mode ``lambda`` when
``|R(h_s lambda)| <= 1`` with ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``; on the negative real axis
that is ``|h_s lambda| <= 2.785``, on the imaginary axis ``2.828``. The bound used here:

    h_max = SAFETY * RK4_STABILITY_LIMIT / max |lambda|,   SAFETY = 0.75, RK4_STABILITY_LIMIT = 2.78

(``|h lambda| <= 2.09``), with ``lambda`` the eigenvalues of the plant's Jacobian
(:func:`steering.linear.jacobians`, central differences) at two operating points, the larger
magnitude wins:

- **rest**: neutral state, no input. The regularised Coulomb terms act as their steepest viscous
  dampers there (slope C/v_s), so this is the stiffest point of the friction model;
- **loaded**: the same plus the tyres' aligning moment reflected to the road wheel as a stiffness,
  ``M = -C_al delta`` (``C_al`` from the linear vehicle at the scenario's speed,
  :func:`aligning_stiffness_of`), the quasi-static limit of the relaxed moment (relaxation only lags it).

The safety factor leaves 25 % for the nonlinear terms (orifice flow, friction bands) that the
linearisation at these two points does not see. Paper plant, 8x8 at 40 km/h: fastest mode
-634 +- 6621j (|lambda| = 6.65e3 rad/s, torsion bar against the linkage mass), loaded the same
to 0.1 %: h_max = 0.31 ms, so 4 sub-steps per 1 ms tick (0.25 ms, |h lambda| = 1.66) are accepted
and 2 (0.5 ms, 3.3: unstable) refused.
"""

from __future__ import annotations

import functools
import json

import numpy as np

RK4_STABILITY_LIMIT = 2.78
SAFETY = 0.75


def rk4_amplification(z: np.ndarray) -> np.ndarray:
    """|R(z)| of classical RK4 for ``z = h lambda``."""
    z = np.asarray(z, dtype=complex)
    return np.abs(1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24)


def aligning_output(aligning_moment: str) -> str:
    """The vehicle output that loads the actuator, by the scenario's ``actuator.aligning_moment``:
    ``aligning_moment_nm`` for ``whole_steering``, ``aligning_moment_per_wheel_nm`` for ``per_wheel``."""
    return "aligning_moment_nm" if aligning_moment == "whole_steering" else "aligning_moment_per_wheel_nm"


def aligning_stiffness_of(vehicle_params, speed_m_s: float, aligning_moment: str) -> float:
    """Aligning stiffness (N m/rad, > 0) the actuator sees at straight running (``aligning_moment``: the scenario's
    ``actuator.aligning_moment``, ``whole_steering`` or ``per_wheel``)."""
    import vehicle

    lin = vehicle.linearize(vehicle_params, speed_m_s)
    return float(-lin.D[list(lin.output_labels).index(aligning_output(aligning_moment)), 0])


def plant_eigenvalues(plant_numeric, aligning_stiffness_nm_per_rad: float = 0.0) -> np.ndarray:
    """Eigenvalues of the plant linearised at rest, with ``M = -C_al delta`` closed around it."""
    from steering import plant as P
    from steering.linear import jacobians

    x0 = P.neutral_state(plant_numeric)
    u0 = np.zeros(P.N_INPUTS)
    a, _ = jacobians(plant_numeric, x0, u0)
    if aligning_stiffness_nm_per_rad:
        dm = 1.0
        up, um = u0.copy(), u0.copy()
        up[P.U_ALIGNING_MOMENT] += dm
        um[P.U_ALIGNING_MOMENT] -= dm
        b_m = (P.derivatives(0.0, x0, up, plant_numeric) - P.derivatives(0.0, x0, um, plant_numeric)) / (2 * dm)
        a = a.copy()
        a[:, P.X_ROAD_WHEEL_ANGLE] -= aligning_stiffness_nm_per_rad * b_m
    return np.linalg.eigvals(a)


@functools.lru_cache(maxsize=64)
def _bound_cached(plant_json: str, aligning_stiffness_nm_per_rad: float) -> tuple:
    from steering.parameters import SteeringParams

    plant = SteeringParams.model_validate(json.loads(plant_json)).numeric()
    rest = plant_eigenvalues(plant)
    loaded = plant_eigenvalues(plant, aligning_stiffness_nm_per_rad)
    lam = float(max(np.abs(rest).max(), np.abs(loaded).max()))
    return (float(np.abs(rest).max()), float(np.abs(loaded).max()), lam, SAFETY * RK4_STABILITY_LIMIT / lam)


def plant_substep_bound(plant_params, aligning_stiffness_nm_per_rad: float) -> dict[str, float]:
    """The largest accepted plant sub-step (s) and the eigenvalue magnitudes it comes from."""
    rest, loaded, lam, h_max = _bound_cached(plant_params.model_dump_json(), float(aligning_stiffness_nm_per_rad))
    return {"max_abs_eigenvalue_rest_per_s": rest, "max_abs_eigenvalue_loaded_per_s": loaded,
            "max_abs_eigenvalue_per_s": lam, "safety_factor": SAFETY,
            "rk4_stability_limit": RK4_STABILITY_LIMIT, "max_substep_s": h_max}
