"""Dense output of one vehicle RK4 step: cubic Hermite interpolation on the step's two ends.

Over a step of ``H`` seconds from ``(a, da)`` (value and time derivative at its start) to ``(b, db)`` (at
its end), the point at the fraction ``theta`` of the step (0 to 1) is

    p(theta) = h00 a + h10 H da + h01 b + h11 H db,
    h00 = 2 theta^3 - 3 theta^2 + 1, h10 = theta^3 - 2 theta^2 + theta, h01 = 3 theta^2 - 2 theta^3,
    h11 = theta^3 - theta^2,

and its time derivative ``p'``. For a smooth x with exact end data the error is
``x''''(xi) theta^2 (1 - theta)^2 H^4 / 24`` (at most ``H^4 max|x''''| / 384``, fourth order, the
order of RK4's own global error) and that of the derivative ``O(H^3)``
(``tests/test_vehicle_multirate.py`` checks both on a closed form). The loop
(:mod:`scenarios.runtime.loop`) fills the trace rows inside a vehicle step of several base ticks
with it; the end derivative is the next step's first RK4 stage.
"""

from __future__ import annotations

from scenarios.core.jit import kernel


@kernel(inline="always")
def hermite(theta, step_s, a, da, b, db):
    """Cubic Hermite value at the fraction ``theta`` of a step of ``step_s`` [s] (see the module)."""
    t2 = theta * theta
    t3 = t2 * theta
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * a + (t3 - 2.0 * t2 + theta) * step_s * da
            + (3.0 * t2 - 2.0 * t3) * b + (t3 - t2) * step_s * db)


@kernel(inline="always")
def hermite_rate(theta, step_s, a, da, b, db):
    """Time derivative [unit/s] of :func:`hermite` at the fraction ``theta`` of the step."""
    t2 = theta * theta
    return ((6.0 * t2 - 6.0 * theta) * (a - b) / step_s + (3.0 * t2 - 4.0 * theta + 1.0) * da
            + (3.0 * t2 - 2.0 * theta) * db)
