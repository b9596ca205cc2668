"""Fixed-step integration of the plant between control ticks.

The controllers run at 1 kHz (paper section 4.2); inputs are held over a tick.
The plant's fastest modes (torsion bar against the linkage mass, about 6.9e3 rad/s;
hydraulic nodes, 2e3 s^-1; armature, 1e3 s^-1) make a single explicit RK4 step of
1 ms unstable (|h lambda| = 6.9 > 2.78), so each tick is split into ``n_substeps``
classical RK4 steps. :data:`DEFAULT_SUBSTEPS` (10, |h lambda| <= 0.7: stable and well
inside RK4's accuracy region) is the count of the steering experiments, the emulated rig
and the convergence study. The co-simulation's ``actuator.substeps`` (scenario schema,
default 4: 0.25 ms) is checked per scenario against the plant's RK4 stability bound of
:mod:`steering.numerics` (0.31 ms for the paper plant on the 8x8). ``tests/test_steering_numerics.py``
measures the order (4) and the error against a Radau reference.
"""

from __future__ import annotations

import numpy as np

from scenarios.core.jit import kernel
from steering.plant import N_STATES, derivatives_into

DEFAULT_SUBSTEPS = 10
#: rows of :func:`rk4_hold`'s scratch: the four stage derivatives, the stage state, the plant outputs
WORK_ROWS = 6


@kernel
def rk4_hold(x, u, p, dt, n_substeps, work):
    """Advance ``x`` in place over ``dt`` [s] with input ``u`` held, in ``n_substeps`` RK4 steps.

    ``work`` is a (WORK_ROWS, N_STATES) scratch array so no allocation happens per call.
    """
    h = dt / n_substeps
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    xs = work[4]
    y = work[5]
    n = x.shape[0]
    for _ in range(n_substeps):
        derivatives_into(0.0, x, u, p, k1, y)
        for i in range(n):
            xs[i] = x[i] + 0.5 * h * k1[i]
        derivatives_into(0.0, xs, u, p, k2, y)
        for i in range(n):
            xs[i] = x[i] + 0.5 * h * k2[i]
        derivatives_into(0.0, xs, u, p, k3, y)
        for i in range(n):
            xs[i] = x[i] + h * k3[i]
        derivatives_into(0.0, xs, u, p, k4, y)
        for i in range(n):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


def new_work() -> np.ndarray:
    """Scratch array for :func:`rk4_hold`."""
    return np.zeros((WORK_ROWS, N_STATES))
