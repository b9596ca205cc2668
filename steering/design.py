"""Choice of the identification command (``foma identify --design-input``) and its predicted intervals.

Each candidate of :func:`steering.excitation.candidate_designs` is predicted on the preset model: a log
of it is synthesised there (:mod:`steering.synthetic_log`: encoders, dead time, default logging noise)
and the intervals of :mod:`steering.identification` (response surface: the response's roughness plus the
noise) are computed around the true values. The design with the smallest largest relative interval is
chosen. The prediction is that of a converged fit (it does not include a fit's start-up error).
"""

from __future__ import annotations

import math

import numpy as np

from steering.excitation import ExcitationDesign, candidate_designs
from steering.identification import (
    DEAD_TIME,
    Problem,
    Step,
    correlated_inflation,
    current_value,
    no_step,
    parameter_bounds,
    response_surface,
    surface_estimates,
)
from steering.synthetic_log import synthesise_log


def predict_intervals(setup, names: tuple[str, ...], command: np.ndarray, seed: int = 0) -> dict:
    """Predicted 95 % intervals of ``names`` for a log of ``command`` on ``setup``: a log synthesised on
    ``setup`` (encoders, dead time, default logging noise, ``seed``) and the response-surface intervals of
    :mod:`steering.identification` around the true values (no fit: the prediction of a converged one)."""
    log = synthesise_log(setup, command, seed)
    continuous = tuple(n for n in names if n != DEAD_TIME)
    dead = DEAD_TIME in names
    start = {n: current_value(setup, n) for n in continuous}
    problem = Problem([log], setup, continuous)
    problem.set_scales(setup)
    residual = problem.residual(setup)
    inflation = correlated_inflation([residual], [len(problem.channels(log))])
    dt = setup.control.sample_time_s
    tick_range = (0, 0)
    if dead:
        lo, hi = parameter_bounds(DEAD_TIME)
        tick_range = (int(math.ceil(lo / dt - 1e-9)), int(math.floor(hi / dt + 1e-9)))
    x0 = np.array([0.0] * len(continuous) + ([setup.sensors.dead_ticks] if dead else []), dtype=float)
    surface, _ = response_surface(problem, setup, start, x0, dead, tick_range, seed, no_step)
    estimates, _, details = surface_estimates(problem, start, surface, dead, dt, tick_range, inflation,
                                       current_value(setup, DEAD_TIME))
    worst = max((e["relative_half_width"] for e in estimates.values()), default=0.0)
    return {"parameters": estimates, **details, "variance_inflation": inflation,
            "worst_relative_half_width": worst}


def design_input(setup, names: tuple[str, ...], duration_s: float,
                 step: Step = no_step) -> tuple[ExcitationDesign, np.ndarray, dict]:
    """The candidate whose largest predicted relative interval is smallest: (design, command, prediction)."""
    best = None
    dt = setup.control.sample_time_s
    for design in candidate_designs(duration_s):
        with step(f"sine {math.degrees(design.sine_amplitude_rad):.1f} deg at {design.sine_freq_hz:.3f} Hz"):
            command = design.command(dt)
            prediction = predict_intervals(setup, names, command)
        if best is None or prediction["worst_relative_half_width"] < best[2]["worst_relative_half_width"]:
            best = (design, command, prediction)
    return best
