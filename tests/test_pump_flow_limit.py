"""Pump-flow limit of the hydraulic assist (``piston_flow_in_chambers``) against its closed forms.

The motor at the 24 V rail twists the torsion bar far past the valve's closing twist, so one pair of
metering edges is shut down to its leakage area and the pump flow goes to one chamber. Against an
aligning moment that the motor alone cannot carry, the piston then moves only as fast as the pump
fills the chamber: ``A_p v = Q_s - (leakage and relief flows) <= Q_s``. Above the assist's capacity
the piston stalls and the pump flow leaves over the relief valve.
"""

import numpy as np
import pytest

from steering import plant as P
from steering.capability import piston_travel_per_wheel_rad, pump_flow_slew_bound
from steering.integrator import new_work, rk4_hold
from steering.parameters import SteeringParams
from steering.sizing import sized_params

#: the sized 8x8 steering with a valve the motor at the rail shuts: 10 N m of torsion-bar torque half closes
#: an edge (the bundled 35 N m valve is only partly closed by the motor's 68 N m), so the pump flow goes to
#: one chamber and the closed forms below apply
_BUNDLED = sized_params("8x8_boxer_like")
SIZED = SteeringParams(**{**_BUNDLED.model_dump(),
                          "valve_closing_twist_rad": 10.0 / _BUNDLED.torsion_bar_stiffness_nm_per_rad})


def run(p: SteeringParams, moment_nm: float, seconds: float = 0.6, voltage: float = 24.0) -> np.ndarray:
    """States per 1 ms tick of the plant at ``voltage`` against a constant aligning moment (10 sub-steps)."""
    pn = p.numeric()
    x = P.neutral_state(pn)
    u = np.zeros(P.N_INPUTS)
    u[P.U_VOLTAGE] = voltage
    u[P.U_ALIGNING_MOMENT] = moment_nm
    work = new_work()
    out = np.empty((round(seconds / 1e-3), P.N_STATES))
    for k in range(out.shape[0]):
        rk4_hold(x, u, pn, 1e-3, 10, work)
        out[k] = x
    return out


def piston_speed(p: SteeringParams, x: np.ndarray) -> np.ndarray:
    """Piston speed [m/s] from the linkage velocity, l_p G dy_L/dt."""
    return p.piston_lever_m_per_rad * p.worm_rad_per_linkage_m * x[..., P.X_LINKAGE_VEL]


def test_the_slew_bound_is_pump_flow_over_piston_area_in_road_wheel_terms():
    r_p = piston_travel_per_wheel_rad(SIZED)
    # r_p = l_p G N_M: 5.5 mm/rad x 112.3 rad/m x 0.2 m/rad, exact arithmetic up to round-off
    assert r_p == pytest.approx(5.5e-3 * (7.3 / 0.5 / 0.13) * 0.2, rel=1e-14)
    assert pump_flow_slew_bound(SIZED) * SIZED.piston_area_m2 * r_p == pytest.approx(SIZED.pump_flow_m3_s, rel=1e-14)


def test_loaded_piston_speed_is_at_most_pump_flow_over_area_and_the_loss_is_the_leakage():
    x = run(SIZED, -4000.0, seconds=0.3)
    late = x[-50:]
    v = piston_speed(SIZED, late)
    bound = SIZED.pump_flow_m3_s / SIZED.piston_area_m2
    # quasi-steady: over the last 50 ms the speed varies by less than 4 % (the 14 Hz road-wheel mode has
    # nearly decayed; the load grows slowly with the wheel self-centring stiffness)
    assert np.ptp(v) < 4e-2 * bound
    assert v.max() <= bound
    # the shut edges pass their leakage area (10 % of the full area) at up to 100 bar: a loss of a third at most
    assert v.mean() > 0.6 * bound
    # continuity at the steady state: pump flow = piston flow + flows that bypass it (orifice law)
    pn = SIZED.numeric()
    xs = late[-1]
    twist = P.universal_joint(xs[P.X_COLUMN_ANGLE], pn.universal_joint_angle_rad)[0] - pn.worm_rad_per_linkage_m * xs[
        P.X_LINKAGE_POS]
    a_open, a_shut = P.metering_area(-twist, pn), P.metering_area(twist, pn)
    ps, pl, pr = xs[P.X_SUPPLY_PRESSURE], xs[P.X_LEFT_PRESSURE], xs[P.X_RIGHT_PRESSURE]
    bypass = P.orifice_flow(a_shut, ps - pr, pn) + P.orifice_flow(a_shut, pl - pn.return_pressure_pa, pn)
    relief = pn.relief_conductance_m3_s_per_pa * P._softplus(ps - pn.relief_pressure_pa,
                                                             pn.orifice_transition_pressure_pa)
    piston_flow = SIZED.piston_area_m2 * piston_speed(SIZED, xs)
    # the compressibility flows (V/beta dP/dt) of the slowly drifting pressures are below 0.5 % of Q_s
    assert piston_flow + bypass + relief == pytest.approx(SIZED.pump_flow_m3_s, rel=1e-2)
    assert a_open == pytest.approx(pn.orifice_area_max_m2, rel=1e-6)


def test_without_piston_flow_the_same_drive_outruns_the_pump():
    """The paper's eq. 8 (no displacement flow) has no such bound: the model that lacks it exceeds Q_s/A_p."""
    p = SteeringParams(**{**SIZED.model_dump(), "piston_flow_in_chambers": False})
    v = piston_speed(p, run(p, -4000.0, seconds=0.3)[-50:])
    # it oscillates (no displacement flow: no hydraulic damping of the piston) and exceeds the bound
    assert v.max() > 1.2 * p.pump_flow_m3_s / p.piston_area_m2


def test_more_pump_flow_with_the_valve_scaled_alike_moves_the_loaded_piston_proportionally_faster():
    """The sizing rule's S3: pump flow, metering and leakage areas and relief conductance scale together."""
    slow = piston_speed(SIZED, run(SIZED, -4000.0, seconds=0.3)[-1])
    scaled = {name: 1.5 * getattr(SIZED, name) for name in (
        "pump_flow_m3_s", "orifice_area_max_m2", "orifice_area_leak_m2", "relief_conductance_m3_s_per_pa")}
    fast_p = SteeringParams(**{**SIZED.model_dump(), **scaled})
    fast = piston_speed(fast_p, run(fast_p, -4000.0, seconds=0.3)[-1])
    # every flow of the valve scales by 1.5 at the same twist and pressures; at the higher speed the motor's
    # back-EMF leaves less torque to twist the valve shut, so the speed grows less (measured 1.22), never more
    assert 1.1 < fast / slow < 1.5


def test_beyond_the_assists_capacity_the_piston_stalls_and_the_pump_flow_goes_over_the_relief_valve():
    capacity = (SIZED.forward_efficiency * SIZED.piston_area_m2 * SIZED.relief_pressure_pa
                * piston_travel_per_wheel_rad(SIZED))
    x = run(SIZED, -1.5 * capacity, seconds=0.4)
    late = x[-50:]
    v = piston_speed(SIZED, late)
    # pushed back: the piston does not advance
    assert v.max() <= 0.0
    ps = late[:, P.X_SUPPLY_PRESSURE]
    # relief characteristic q = g (p_s - p_relief) far above p_t: it passes the pump flow plus what the
    # back-driven piston returns, so p_relief < p_s <= p_relief + (Q_s + A_p |v|)/g (+ p_t, the softplus's
    # rounding near the setting)
    assert ps.min() > SIZED.relief_pressure_pa
    returned = SIZED.pump_flow_m3_s + SIZED.piston_area_m2 * np.abs(v)
    assert np.all(ps < SIZED.relief_pressure_pa + returned / SIZED.relief_conductance_m3_s_per_pa
                  + SIZED.orifice_transition_pressure_pa)


def test_chamber_pressures_stay_near_the_return_when_the_piston_is_driven_past_the_pump():
    """With the aligning moment pulling the wheel along, the expanding chamber is fed by its check valve."""
    x = run(SIZED, +20000.0, seconds=0.3, voltage=24.0)
    low = np.minimum(x[:, P.X_LEFT_PRESSURE], x[:, P.X_RIGHT_PRESSURE])
    demand = SIZED.piston_area_m2 * np.abs(piston_speed(SIZED, x))
    # the check valve q = g_r softplus(p_o - p) feeds at most the piston's whole displacement flow, so the
    # suction is at most A_p |v| / g_r (+ p_t for the softplus near zero); 20 % for the lag of the
    # chamber's pressure behind the accelerating piston
    assert np.all(low > SIZED.return_pressure_pa - 1.2 * demand / SIZED.replenishing_conductance_m3_s_per_pa
                  - SIZED.orifice_transition_pressure_pa)
    # without the check valves the same drive sinks the chamber far below the return line
    p = SteeringParams(**{**SIZED.model_dump(), "replenishing_conductance_m3_s_per_pa": 1e-15})
    assert run(p, +20000.0, seconds=0.3)[:, P.X_LEFT_PRESSURE:].min() < 10 * low.min()
