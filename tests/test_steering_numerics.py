"""Numerics of the stiff plant: the sub-stepped RK4 converges at order 4 to the Radau solution."""

import pytest

from steering.convergence import NOMINAL_ORDER, convergence_study


@pytest.fixture(scope="module")
def study():
    return convergence_study()


def test_observed_order_is_the_nominal_order(study):
    assert abs(study["observed_order"] - NOMINAL_ORDER) <= 0.5


def test_error_at_the_default_step_is_far_below_the_budget(study):
    # acceptance: 1e-4 rad of road-wheel angle; the study measures ~4e-12 rad
    assert study["error_at_default_step_rad"] < 1e-4
    errors = list(study["max_error_rad"].values())
    assert all(a > b for a, b in zip(errors[:-1], errors[1:], strict=True))  # monotone in the step
