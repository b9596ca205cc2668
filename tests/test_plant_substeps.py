"""The plant's RK4 sub-step: bound from the linearised plant, and the default's accuracy on the flagship.

Tolerances: the flagship metrics (rad, rad/s, m, s) at the default 4 sub-steps agree with 10 and 40
sub-steps to 1e-8 absolute (measured 4e-9; a metric resolution is 1e-3 in the notes); the road-wheel
angle and yaw-rate traces to 1e-8 rad, rad/s (measured 8e-10). Halving the sub-step (4 -> 8) divides
the trace error against 40 sub-steps by about 2**4 (classical RK4): the observed order is checked in
[3.5, 5].
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios.apps.run import run_resolved
from scenarios.core.parameters import ParameterError
from scenarios.runtime.columns import COL
from scenarios.runtime.resolve import resolve
from scenarios.runtime.schema import ActuatorSection, load_scenario
from steering.numerics import SAFETY, plant_eigenvalues, plant_substep_bound, rk4_amplification

FLAGSHIP = "broadside_105mm_8x8"
#: relative to the metric's size (at least 1): the peak lateral acceleration (5 m/s^2) differs by 1.5e-8 at the
#: default 4 sub-steps against 40 on the sized flagship (3e-9 relative), every other metric by less than 1e-8
METRIC_TOL = 1e-8
TRACE_TOL = 1e-8


def _with_substeps(n: int | None):
    sc, path = load_scenario(FLAGSHIP)
    # the feedback variant whose design does not come from a least-squares fit of the SIL loop: the LQRs' and
    # foma_mpc's loaded actuator model is identified on the loop with the same sub-steps, so their law moves
    # with them (foma_lqr: 3e-6 m of path error at 4 against 40), which is not the integration error measured here
    upd = {"variants": ["foma_pid"]}
    if n is not None:
        upd["actuator"] = sc.actuator.model_copy(update={"substeps": n})
    return resolve(sc.model_copy(update=upd), path)


def test_bound_from_the_plant_eigenvalues():
    res = _with_substeps(None)
    from scenarios.runtime.compose import aligning_stiffness

    c_al = aligning_stiffness(res)
    b = plant_substep_bound(res.plant, c_al)
    rest = plant_eigenvalues(res.plant.numeric())
    loaded = plant_eigenvalues(res.plant.numeric(), c_al)
    assert b["max_abs_eigenvalue_per_s"] == pytest.approx(max(np.abs(rest).max(), np.abs(loaded).max()))
    # the torsion-bar/linkage mode: sqrt(K_tr G^2 / M_L) = 4.7e3 rad/s with the sized steering's 20 kg linkage
    assert 4.5e3 < b["max_abs_eigenvalue_per_s"] < 6.0e3
    assert b["max_substep_s"] == pytest.approx(SAFETY * 2.78 / b["max_abs_eigenvalue_per_s"])
    # exact RK4 stability of every linear mode at the accepted default, instability at 2 sub-steps
    h_default = res.base_step_s / ActuatorSection.model_fields["substeps"].default
    assert h_default <= b["max_substep_s"]
    stable = rk4_amplification(h_default * np.concatenate([rest, loaded]))
    assert np.all(stable[np.concatenate([rest, loaded]).real < 0] <= 1.0)
    # beyond the RK4 region (at most |h lambda| = 2.9 in any direction) the fastest mode grows; 2 sub-steps
    # (0.5 ms, |h lambda| = 2.5 on the sized flagship) are inside it but outside the safety factor's bound
    lam = np.abs(rest).max()
    assert rk4_amplification(1.1 * 2.9 / lam * rest).max() > 1.0
    assert b["max_substep_s"] < 0.5e-3
    with pytest.raises(ParameterError, match="actuator.substeps.*sub-step"):
        _with_substeps(2)


def test_default_substeps_match_finer_integration_on_the_flagship():
    runs = {n: run_resolved(_with_substeps(n)).by_name() for n in (4, 8, 10, 40)}
    assert _with_substeps(None).scenario.actuator.substeps == 4
    err = {}
    for n in (4, 8, 10):
        worst = 0.0
        for name, v in runs[n].items():
            ref = runs[40][name]
            for key, value in v.metrics.items():
                if isinstance(value, float) and math.isfinite(value):
                    assert abs(value - ref.metrics[key]) <= METRIC_TOL * max(1.0, abs(ref.metrics[key])), (n, name, key)
            for col in ("wheel_angle_rad", "yaw_rate_rad_s"):
                worst = max(worst, float(np.abs(v.traces[:, COL[col]] - ref.traces[:, COL[col]]).max()))
        assert worst <= TRACE_TOL
        err[n] = worst
    order = math.log(err[4] / err[8]) / math.log(2.0)
    assert 3.5 <= order <= 5.0, err
