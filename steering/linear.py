"""Linearisation of the steering plant for design and analysis with python-control."""

from __future__ import annotations

import control
import numpy as np

from steering import plant as P

OUTPUT_NAMES = ("column_angle_rad", "road_wheel_angle_rad")


def jacobians(p, x0: np.ndarray, u0: np.ndarray, rel_step: float = 1e-7) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of dx/dt at (x0, u0) by central differences; B for the voltage input only.

    The step is ``rel_step`` times max(1, |x_i|): small against every state's scale, and
    large enough that round-off (about 1e-16 |f| / step) stays below 1e-8 relative.
    """
    n = x0.shape[0]
    a = np.empty((n, n))
    for i in range(n):
        h = rel_step * max(1.0, abs(x0[i]))
        xp = x0.copy()
        xm = x0.copy()
        xp[i] += h
        xm[i] -= h
        a[:, i] = (P.derivatives(0.0, xp, u0, p) - P.derivatives(0.0, xm, u0, p)) / (2.0 * h)
    up = u0.copy()
    um = u0.copy()
    up[P.U_VOLTAGE] += 1e-3
    um[P.U_VOLTAGE] -= 1e-3
    b = ((P.derivatives(0.0, x0, up, p) - P.derivatives(0.0, x0, um, p)) / 2e-3).reshape(n, 1)
    return a, b


def linearize_plant(p, x0: np.ndarray | None = None) -> control.StateSpace:
    """Continuous linear model, voltage in, (column angle, road-wheel angle) out, at rest.

    Around zero velocity the regularised Coulomb terms act as steep viscous dampers
    (slope C/v_s): the linear model is that of small motions inside the friction band.
    """
    x = P.neutral_state(p) if x0 is None else np.asarray(x0, dtype=float)
    a, b = jacobians(p, x, np.zeros(P.N_INPUTS))
    c = np.zeros((2, P.N_STATES))
    c[0, P.X_COLUMN_ANGLE] = 1.0
    c[1, P.X_ROAD_WHEEL_ANGLE] = 1.0
    return control.ss(
        a, b, c, np.zeros((2, 1)), states=list(P.STATE_NAMES), inputs=["armature_voltage_v"], outputs=list(OUTPUT_NAMES)
    )
