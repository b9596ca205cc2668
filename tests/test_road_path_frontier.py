"""The road-path bound of ``studies.road_path_frontier`` against a closed form on a vehicle whose heading
integrates the correction and whose lateral offset integrates the heading."""

from __future__ import annotations

import numpy as np

from foma_control import design as D
from studies.road_path_frontier import path_lp


def test_the_least_peak_offset_against_a_lateral_step_with_the_heading_bounded():
    """Heading ``psi_k = T sum_{i<k} u_i``, offset ``y_k = V T sum_{i<k} psi_i``, the shot an offset step ``-a``
    at tick ``m``, heading within ``H``, rate and angle generous. The pre-offset before the shot is
    ``q = y_(m-1) <= V T H (m - 2)`` and ``y_m <= q + V T H``, so the peak is at least
    ``max(q, a - q - V T H)``: ``(a - V T H) / 2`` when that ``q`` is reachable, else ``a - V T H (m - 1)``
    (the heading held at ``H`` from tick 1 on). Tolerance 1e-9 of ``a``: a linear program solved to the
    solver's default feasibility tolerance."""
    period_s, speed_m_s, n, a = 0.005, 10.0, 80, 0.02
    ticks = np.arange(n)
    heading_pulse = np.where(ticks >= 1, period_s, 0.0)
    lateral_pulse = speed_m_s * period_s * np.maximum(ticks - 1, 0) * period_s
    # (40, 1e-2): the balanced pre-offset is reachable; (20, 1e-2) just not; (40, 1e-3) far from it
    for m, bound_rad, reachable in ((40, 1e-2, True), (20, 1e-2, False), (40, 1e-3, False)):
        shot = {D.E_LATERAL: np.where(ticks >= m, -a, 0.0), D.E_HEADING: np.zeros(n)}
        pulse = {D.E_LATERAL: lateral_pulse, D.E_HEADING: heading_pulse}
        least = path_lp(shot, pulse, {D.E_HEADING: bound_rad}, step_rad=10.0, angle_rad=100.0)
        step = speed_m_s * period_s * bound_rad
        assert (step * (m - 2) >= (a - step) / 2.0) == reachable
        expected = max((a - step) / 2.0, a - step * (m - 1))
        assert abs(least - expected) <= 1e-9 * a


def test_the_linear_driver_is_the_driver_model_to_first_order_on_a_straight_road():
    """:class:`LinearDriver` against the compiled driver (:func:`foma_control.driver.driver_step`) on the
    flagship's straight road, tick by tick through its delay and lag, for offsets up to 5 cm and headings up to
    0.1 deg (seeded). Tolerance 1e-4 of the largest angle: the linearisation drops terms of relative size
    ``(y_t / d)^2`` and ``psi y / d`` (``d`` = 22 m), below 3e-5 here (measured 6e-6)."""
    from foma_control.driver import N_DRIVER_STATES, driver_reset, driver_step
    from scenarios.runtime import compose as C
    from scenarios.runtime.resolve import resolve
    from scenarios.runtime.schema import load_scenario
    from studies.road_path_frontier import LinearDriver

    sc, path = load_scenario("broadside_105mm_8x8")
    res = resolve(sc, path)
    dn, _ = C._driver(res)
    state, delay = np.zeros(N_DRIVER_STATES), np.zeros(max(dn.delay_ticks, 1))
    driver_reset(state, delay, 0.0)
    linear = LinearDriver(dn, res.speed_m_s)
    rng = np.random.default_rng(3)
    n = 3 * dn.delay_ticks
    offsets, headings = rng.uniform(-0.05, 0.05, n), rng.uniform(-1.75e-3, 1.75e-3, n)
    exact, approx = np.zeros(n), np.zeros(n)
    for k in range(n):
        t = k * res.driver.period_s
        exact[k] = driver_step(t, res.speed_m_s * t, offsets[k], headings[k], res.speed_m_s, dn, state, delay)
        approx[k] = linear.step(offsets[k], headings[k])
    assert np.abs(exact).max() > 1e-4
    assert np.abs(approx - exact).max() <= 1e-4 * np.abs(exact).max()
