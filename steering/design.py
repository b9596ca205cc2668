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
    dead_time_from_voltage,
    dead_time_ticks,
    interval_estimates,
    no_step,
)
from steering.synthetic_log import synthesise_log


def predict_intervals(setup, names: tuple[str, ...], command: np.ndarray, seed: int = 0) -> dict:
    """Predicted 95 % intervals of ``names`` for a log of ``command`` on ``setup``: a log synthesised on
    ``setup`` (encoders, dead time, default logging noise, ``seed``), the dead time read from its voltage
    (:func:`steering.identification.dead_time_from_voltage`) and the response-surface intervals of the other
    parameters around the true values (no fit: the prediction of a converged one). ``worst_relative_half_width``
    is over the response surface's parameters."""
    log = synthesise_log(setup, command, seed)
    continuous = tuple(n for n in names if n != DEAD_TIME)
    dt = setup.control.sample_time_s
    tick_range = dead_time_ticks(dt) if DEAD_TIME in names else (0, 0)
    from_voltage = dead_time_from_voltage([log], setup, tick_range)[0] if DEAD_TIME in names else None
    scanned = DEAD_TIME in names and from_voltage is None
    start = {n: current_value(setup, n) for n in continuous}
    problem = Problem([log], setup, continuous)
    problem.set_scales(setup)
    residual = problem.residual(setup)
    inflation = correlated_inflation([residual], [len(problem.channels(log))])
    estimates, _, details, _ = interval_estimates(problem, setup, start, np.zeros(len(continuous)), scanned,
                                                  tick_range, seed, no_step, inflation, current_value(setup, DEAD_TIME),
                                                  from_voltage)
    # the design's objective: the intervals the command shapes (a dead time read from the voltage is to the
    # tick whatever the command)
    worst = max((e["relative_half_width"] for n, e in estimates.items() if n != DEAD_TIME or scanned), default=0.0)
    return {"parameters": estimates, **details, "variance_inflation": inflation,
            "worst_relative_half_width": worst}


#: predictions within this share of the best are a tie: a prediction is local (around the true values)
#: and moves by a few % with the synthesised noise. A tie goes to the largest sine (more sliding: friction
#: and stiffness are read over more of the log); on a 6 deg sine, predicted +-3.5 % like 7.2 deg's, one of
#: ten seeded +-30 % trials fitted friction 30 % off at the same RMS error, which 7.2 deg's log resolved
PREDICTION_TIE = 0.10


def design_input(setup, names: tuple[str, ...], duration_s: float,
                 step: Step = no_step) -> tuple[ExcitationDesign, np.ndarray, dict]:
    """The candidate whose largest predicted relative interval is smallest, ties (:data:`PREDICTION_TIE`)
    going to the largest sine: (design, command, prediction)."""
    dt = setup.control.sample_time_s
    candidates = []
    for design in candidate_designs(duration_s):
        with step(f"sine {math.degrees(design.sine_amplitude_rad):.1f} deg at {design.sine_freq_hz:.3f} Hz"):
            command = design.command(dt)
            candidates.append((design, command, predict_intervals(setup, names, command)))
    least = min(c[2]["worst_relative_half_width"] for c in candidates)
    tied = [c for c in candidates if c[2]["worst_relative_half_width"] <= (1.0 + PREDICTION_TIE) * least]
    return max(tied, key=lambda c: c[0].sine_amplitude_rad)
