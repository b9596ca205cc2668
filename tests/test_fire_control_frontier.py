"""The bounds of ``studies.fire_control_frontier`` against closed forms on a heading that integrates the wheel."""

from __future__ import annotations

import math

import control
import numpy as np

from studies.fire_control_frontier import frontier_lp, misfire_bound


def test_the_misfire_bound_of_an_integrating_heading_is_the_wheel_excursions_area():
    """Heading = G * integral of the wheel angle: the positive lobe of the fastest excursion through
    ``w0`` at rate ``R`` is a triangle of area ``w0^2 / R``, so the bound is ``G w0^2 / R``. Tolerance
    1 % : the excursion is sampled at 1 ms over a 0.2 s lobe."""
    gain, w0, rate = 2.0, math.radians(1.9), math.radians(20.0)
    bound = misfire_bound(control.tf([gain], [1.0, 0.0]), w0, rate, window_s=1.0)
    assert abs(bound - gain * w0 ** 2 / rate) <= 0.01 * gain * w0 ** 2 / rate


def test_the_frontier_of_an_integrating_heading_against_a_heading_step():
    """Heading = T * sum of the corrections, the shot a heading step ``a`` at the announced tick, limits
    generous: the shared corrections turn the vehicle by ``H`` by the announced tick, the on-time heading
    there is ``a + H`` and the misfire's ``H``, so ``|a + H| <= eps`` leaves a misfire at least ``a - eps``
    (reached: the corrections after the tick hold either heading). Tolerance 1e-9 of ``a``: a linear
    program solved to the solver's default feasibility tolerance."""
    period_s, n, shared, a = 0.005, 60, 40, 1e-3
    pulse = np.r_[0.0, np.full(n - 1, period_s)]
    shot = np.where(np.arange(n) >= shared, a, 0.0)
    for eps in (0.3 * a, 0.6 * a):
        least = frontier_lp(shot, pulse, shared, step_rad=1.0, angle_rad=10.0, on_time_limit_rad=eps)
        assert abs(least - (a - eps)) <= 1e-9 * a


def test_a_late_round_shares_the_misfires_corrections_until_it_fires():
    """As above with a round ``d`` ticks late: its corrections are the misfire's until it fires, so its
    limit ``eps_late`` leaves a misfire at least ``a - eps_late`` as well: the least misfire is
    ``a - min(eps, eps_late)``; and until it fires it is a misfire, so it meets the on-time pre-turn
    ``H`` unopposed: ``|H| <= eps_late`` and ``|a + H| <= eps`` have no solution when
    ``eps + eps_late < a``. Tolerance as above."""
    period_s, n, shared, a, delay = 0.005, 60, 40, 1e-3, 10
    pulse = np.r_[0.0, np.full(n - 1, period_s)]
    ticks = np.arange(n)
    shot = np.where(ticks >= shared, a, 0.0)
    late_shot = np.where(ticks >= shared + delay, a, 0.0)
    def least(eps: float, eps_late: float) -> float:
        return frontier_lp(shot, pulse, shared, step_rad=1.0, angle_rad=10.0, on_time_limit_rad=eps,
                           late=(late_shot, delay, eps_late))

    for eps, eps_late in ((0.8 * a, 0.4 * a), (0.5 * a, 0.7 * a)):
        assert abs(least(eps, eps_late) - (a - min(eps, eps_late))) <= 1e-9 * a
    assert least(0.6 * a, 0.3 * a) == math.inf


def test_a_fired_signal_before_the_shot_lets_the_outcomes_part_before_it():
    """As above, with the shared corrections ending one tick before the heading step (the fired signal's
    lead): the heading at tick ``k`` sums the corrections before ``k``, so the on-time correction of
    that one tick, at most the angle limit ``A``, turns the vehicle by up to ``T A`` when the step comes.
    The shared heading ``H`` is the on-time heading before the step (``|H| <= eps``) and the misfire's
    peak, and the step needs ``H - T A + a <= eps``: the least misfire is ``max(0, a - eps - T A)``,
    zero with a generous limit, and no correction meets the residual when ``a - T A > 2 eps``.
    Tolerance as above."""
    period_s, n, shared, a = 0.005, 60, 40, 1e-3
    pulse = np.r_[0.0, np.full(n - 1, period_s)]
    shot = np.where(np.arange(n) >= shared, a, 0.0)

    def least(eps: float, turn: float) -> float:
        return frontier_lp(shot, pulse, shared - 1, step_rad=1.0, angle_rad=turn / period_s,
                           on_time_limit_rad=eps)

    assert least(0.0, 10.0 * a) <= 1e-9 * a
    assert abs(least(0.4 * a, 0.3 * a) - 0.3 * a) <= 1e-9 * a
    assert least(0.3 * a, 0.35 * a) == math.inf
