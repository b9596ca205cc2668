"""The vehicle's step schedule of the multirate loop: which ticks start an RK4 step, and how long it is.

The vehicle (non-stiff: its fastest mode the tyre relaxation, ``u/sigma`` about 15 1/s) takes RK4 steps
of ``coarse_ticks`` base ticks where nothing needs it finer, and single ticks where something does. The
rule, decided before time zero (:func:`vehicle_steps`):

- a tick is *fine* (:func:`fine_ticks`) when a recoil pulse of any round is non-zero somewhere in
  ``[t_k, t_k+1]`` (closed: a pulse starting or ending on a tick makes that tick fine), or when a
  road-friction segment starts at ``t_k+1`` (the segment's parameters then apply from a step start, and
  no step's dense output mixes two parameter sets);
- a step starting at tick ``k`` is coarse when ``k`` is a multiple of ``coarse_ticks``, ``k +
  coarse_ticks <= n`` (the run's end) and none of its ticks is fine; otherwise it is one tick.

Coarse steps thus start on multiples of ``coarse_ticks``, and every multiple of it is a step start: with
``coarse_ticks`` dividing the driver's and the FOMA's periods
(:func:`scenarios.runtime.compose.common_period_ticks`) the sensors read the vehicle's state only at
step starts (checked by :func:`scenarios.runtime.compose.build_closed_loop`). The loop takes no speed
profile (the forward speed changes only by the recoil's longitudinal load), so there are no
speed breakpoints to step on. ``coarse_ticks`` 1 is one step per tick (the single-rate loop).
"""

from __future__ import annotations

import numpy as np

from firing.recoil import KIND_TABLE


def pulse_supports_s(recoil) -> np.ndarray:
    """``(rounds, 2)`` array of each round's closed interval [s] outside which its force is exactly zero."""
    if recoil.kind == KIND_TABLE:
        start, end = float(recoil.table_time_s[0]), float(recoil.table_time_s[-1])
    else:
        start, end = 0.0, float(recoil.duration_s)
    times = np.asarray(recoil.shot_times_s, dtype=np.float64)
    return np.column_stack([times + start, times + end])


def fine_ticks(n_ticks: int, step_s: float, recoils, friction_ticks: np.ndarray) -> np.ndarray:
    """``n_ticks`` flags (uint8): 1 where tick ``[t_k, t_k+1]`` must be a single vehicle step (see the module).

    ``recoils``: the :class:`firing.recoil.RecoilNumeric` shot trains whose pulses count.
    """
    fine = np.zeros(n_ticks, dtype=np.uint8)
    slack_s = 1e-6 * step_s  # round-off of the tick times: a pulse edge on a tick counts on both sides
    supports = [pulse_supports_s(r) for r in recoils]
    for start_s, end_s in np.concatenate(supports) if supports else np.zeros((0, 2)):
        first = max(int(np.floor(start_s / step_s)) - 1, 0)
        last = min(int(np.ceil(end_s / step_s)) + 1, n_ticks - 1)
        for k in range(first, last + 1):
            if k * step_s <= end_s + slack_s and (k + 1) * step_s >= start_s - slack_s:
                fine[k] = 1
    for k in np.asarray(friction_ticks, dtype=np.int64)[1:]:
        if 1 <= k <= n_ticks:
            fine[k - 1] = 1
    return fine


def vehicle_steps(fine: np.ndarray, coarse_ticks: int) -> np.ndarray:
    """``n + 1`` ticks of the vehicle step starting at each tick (0: inside a step; 1 at the last tick).

    ``fine`` has ``n`` flags (:func:`fine_ticks`); ``coarse_ticks`` >= 1.
    """
    if coarse_ticks < 1:
        raise ValueError(f"coarse_ticks: must be at least 1, got {coarse_ticks}")
    n = fine.shape[0]
    steps = np.zeros(n + 1, dtype=np.int64)
    k = 0
    while k < n:
        m = coarse_ticks
        if m > 1 and (k % m != 0 or k + m > n or fine[k:k + m].any()):
            m = 1
        steps[k] = m
        k += m
    steps[n] = 1
    return steps
