"""What the SIL steering actuator delivers at the road wheel under the tyres' aligning moment.

The actuator is the one actuator tick (:mod:`steering.actuator`: exact sensors, no dead time, the
cascade every ``c.sample_time_s``, the plant in ``n_substeps`` RK4 sub-steps per tick) with the
aligning moment ``-K_al * delta + M_ext(t)`` on the road wheel: ``K_al`` the vehicle's aligning
stiffness at the scenario speed (:func:`steering.numerics.aligning_stiffness_of`), as in
:func:`foma_control.actuator_model.loaded_step_response`, and ``M_ext`` an external moment history
(zero except for the shot). Figures, all SI:

- loaded step responses (:data:`STEP_SIZES_RAD`): 10-90 % rise, overshoot, 2 % settling, 63 % time,
  share of ticks at the voltage rail;
- slew rate: peak road-wheel rate of a large step (:data:`SLEW_STEP_RAD` or the angle limit if larger),
  loaded and unloaded; the largest angle that step reaches in :data:`SLEW_WINDOW_S`; the pump-flow
  bound Q_s / (A_p r_p) (:func:`pump_flow_slew_bound`) and whether the plant models it;
- small-signal frequency response: the fundamental of the response to sine commands of
  :data:`SINE_AMPLITUDE_RAD` (:func:`fundamental_with_drift`) and the linear closed loop
  (:func:`linear_closed_loop`: the plant's Jacobian at rest, voltage and spring moment held over the
  tick, the cascade's exact linear form); their -3 dB frequencies;
- static compliance: road-wheel angle per aligning moment with the steering column held
  (:func:`static_compliance`);
- deflection under an external moment history with zero command (:func:`moment_deflection`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import control
import numpy as np

from scenarios.core.jit import njit
from steering import plant as P
from steering.actuator import (
    EXACT_SENSORS,
    controller_reset,
    controller_tick,
    new_actuator_state,
    plant_advance,
    sample_sensors,
)
from steering.control import N_CONTROLLER_STATES, cascade_step
from steering.linear import jacobians
from steering.metrics import step_metrics

#: commanded road-wheel steps of the step-response table [rad] (0.5, 1, 2, 4 deg)
STEP_SIZES_RAD = tuple(math.radians(d) for d in (0.5, 1.0, 2.0, 4.0))
#: window of each step response [s]: the loaded 4 deg step settles within 2 % in 4.1 s on the 8x8
STEP_WINDOW_S = 6.0
#: settling band, fraction of the step
SETTLING_FRACTION = 0.02
#: large step for the slew rate [rad] (10 deg; the angle limit when that is larger)
SLEW_STEP_RAD = math.radians(10.0)
#: window of the slew step [s]: long enough to slew 10 deg at 4 deg/s
SLEW_WINDOW_S = 4.0
#: sine amplitude of the small-signal frequency response [rad] (0.1 deg)
SINE_AMPLITUDE_RAD = math.radians(0.1)
#: sine frequencies [Hz]
SINE_FREQUENCIES_HZ = (0.2, 0.5, 1.0, 2.0, 3.0, 5.0)
#: time before the fundamental is measured [s]: the 0.64 s closed-loop mode of the 8x8 flagship has
#: decayed to e^-9 (at 3 s it leaves 1e-3 in the gain)
SINE_SETTLE_S = 6.0
#: whole periods measured after the settling time
SINE_PERIODS = 3
#: gain of the -3 dB point
MINUS_3DB = 10.0 ** (-3.0 / 20.0)
#: |V| at or above ``(1 - RAIL_RTOL) * limit`` counts as at the rail: the drive clips the voltage to
#: the limit exactly, so any relative slack far above round-off (1e-16) and far below a meaningful
#: margin (1 mV in 24 V is 4e-5) gives the same count
RAIL_RTOL = 1e-9


@njit
def loaded_response(ref_rad, moment_nm, aligning_stiffness_nm_per_rad, p, c, x0, n_substeps, spring_lag=0.0):
    """(road-wheel angle [rad], applied voltage [V]) per tick against ``-K_al * z + moment_nm[k]``.

    ``ref_rad[k]`` is the wheel-angle command of tick k, ``moment_nm[k]`` [N m] the external moment
    held over tick k; ``z`` is the wheel angle sampled at the tick (``spring_lag`` = 0) or its first-order
    lag, ``z_k = spring_lag * z_(k-1) + (1 - spring_lag) * delta_k`` (``spring_lag = exp(-dt / tau)``,
    tau the tyres' relaxation time). The cascade starts at rest on a zero command. With
    ``spring_lag`` = 0, a constant command and zero moment this is
    :func:`foma_control.actuator_model.loaded_step_response`.
    """
    n = ref_rad.shape[0]
    act = new_actuator_state(x0, 0)
    wheel_out = np.empty(n)
    volt_out = np.empty(n)
    wheel, column = sample_sensors(act, EXACT_SENSORS)
    controller_reset(act, 0.0, wheel, column, c)
    z = wheel
    for k in range(n):
        wheel, column = sample_sensors(act, EXACT_SENSORS)
        wheel_out[k] = wheel
        z = spring_lag * z + (1.0 - spring_lag) * wheel
        voltage, _, _ = controller_tick(act, ref_rad[k], wheel, column, c)
        volt_out[k] = voltage
        plant_advance(act, p, voltage, moment_nm[k] - aligning_stiffness_nm_per_rad * z, c.sample_time_s, n_substeps)
    return wheel_out, volt_out


@dataclass(frozen=True)
class StepFigures:
    """One loaded step response: times [s] from the step at tick resolution (None: not reached in the
    window), overshoot in % of the step, ``rail_share`` the fraction of the window's ticks with the
    voltage at the limit, ``peak_rate_rad_s`` the largest tick-to-tick road-wheel rate."""

    step_rad: float
    rise_time_10_90_s: float | None
    overshoot_pct: float
    settling_time_2pct_s: float | None
    time_to_63pct_s: float | None
    rail_share: float
    peak_rate_rad_s: float


@dataclass(frozen=True)
class FrequencyPoint:
    """Closed-loop command-to-wheel response at one frequency: nonlinear sine and linear model."""

    frequency_hz: float
    gain: float
    phase_rad: float
    linear_gain: float
    linear_phase_rad: float


def _run(ref, moment, k_al, p, c, n_substeps, relaxation_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    lag = math.exp(-c.sample_time_s / relaxation_s) if relaxation_s > 0.0 else 0.0
    return loaded_response(np.ascontiguousarray(ref, dtype=np.float64), np.ascontiguousarray(moment, dtype=np.float64),
                           float(k_al), p, c, P.neutral_state(p), int(n_substeps), lag)


def step_response(step_rad: float, k_al: float, p, c, n_substeps: int,
                  window_s: float = STEP_WINDOW_S) -> tuple[np.ndarray, np.ndarray]:
    """(road-wheel angle [rad], voltage [V]) per tick of a step of ``step_rad`` at t = 0 against ``-K_al * delta``."""
    n = int(round(window_s / c.sample_time_s))
    return _run(np.full(n, step_rad), np.zeros(n), k_al, p, c, n_substeps)


def step_figures(step_rad: float, k_al: float, p, c, n_substeps: int, window_s: float = STEP_WINDOW_S) -> StepFigures:
    """Figures of a loaded step of ``step_rad`` at t = 0 (``k_al`` [N m/rad], 0: unloaded)."""
    dt = c.sample_time_s
    wheel, volt = step_response(step_rad, k_al, p, c, n_substeps, window_s)
    n = wheel.size
    t = np.arange(n) * dt
    m = step_metrics(t, wheel, 0.0, 0.0, step_rad)
    progress = wheel / step_rad
    outside = np.flatnonzero(np.abs(progress - 1.0) > SETTLING_FRACTION)
    settled = outside.size == 0 or outside[-1] < n - 1
    settling = (float(t[outside[-1] + 1]) if outside.size else 0.0) if settled else None
    above = np.flatnonzero(progress >= 1.0 - math.exp(-1.0))
    return StepFigures(
        step_rad=float(step_rad),
        rise_time_10_90_s=m["rise_time_10_90_s"],
        overshoot_pct=m["overshoot_pct"],
        settling_time_2pct_s=settling,
        time_to_63pct_s=float(t[above[0]]) if above.size else None,
        rail_share=float(np.mean(np.abs(volt) >= (1.0 - RAIL_RTOL) * c.voltage_limit_v)),
        peak_rate_rad_s=float(np.max(np.abs(np.diff(wheel))) / dt),
    )


def slew(step_rad: float, k_al: float, p, c, n_substeps: int, window_s: float = SLEW_WINDOW_S) -> tuple[float, float]:
    """(peak road-wheel rate [rad/s] over ticks, largest |angle| reached [rad]) of a step of ``step_rad``."""
    n = int(round(window_s / c.sample_time_s))
    wheel, _ = _run(np.full(n, step_rad), np.zeros(n), k_al, p, c, n_substeps)
    return float(np.max(np.abs(np.diff(wheel))) / c.sample_time_s), float(np.max(np.abs(wheel)))


def fundamental_with_drift(time_s: np.ndarray, signal: np.ndarray, freq_hz: float) -> complex:
    """Complex amplitude of the ``freq_hz`` component, fitted with an offset and a linear drift.

    Least squares on (sin, cos, 1, t). The cascade's inner integrator gives the closed loop a pole
    of about 100 s (8x8 flagship): its start-up transient is a slow drift over the window, which a
    plain projection over whole periods (:func:`steering.metrics.fundamental`) partly folds into the
    fundamental. On the linear closed loop after 6 s: within 9e-6 of its frequency response at
    0.2-5 Hz (the projection: 2e-5).
    """
    w = 2.0 * math.pi * freq_hz * time_s
    tc = time_s - time_s.mean()
    basis = np.column_stack([np.sin(w), np.cos(w), np.ones_like(tc), tc])
    coef, *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return complex(coef[1], -coef[0])


def sine_response(freq_hz: float, amplitude_rad: float, k_al: float, p, c, n_substeps: int,
                  settle_s: float = SINE_SETTLE_S, periods: int = SINE_PERIODS) -> complex:
    """Complex gain (wheel over command) of the response to ``amplitude * sin(2 pi f t)``.

    The fundamental (:func:`fundamental_with_drift`) over ``periods`` whole periods after ``settle_s``.
    """
    dt = c.sample_time_s
    period = 1.0 / freq_hz
    n_settle = int(round(settle_s / dt))
    n_window = int(round(periods * period / dt))
    n = n_settle + n_window
    t = np.arange(n) * dt
    ref = amplitude_rad * np.sin(2.0 * math.pi * freq_hz * t)
    wheel, _ = _run(ref, np.zeros(n), k_al, p, c, n_substeps)
    tw = t[n_settle:]
    return fundamental_with_drift(tw, wheel[n_settle:], freq_hz) / fundamental_with_drift(tw, ref[n_settle:], freq_hz)


def cascade_matrices(c) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of the cascade tick as a discrete linear system, inputs (command, wheel, column) [rad].

    ``s[k+1] = A s[k] + B u[k]``, ``V[k] = C s[k] + D u[k]``. Away from the voltage and reference
    limits the tick is linear in (s, u), so unit-scaled columns of the map are exact up to round-off
    (1e-16 relative). A Karnopp compensation is taken inside its stick band (its small-signal form).
    """
    n = N_CONTROLLER_STATES
    scale = 1e-9

    def tick(s0: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, float]:
        s = s0.copy()
        voltage, _, _ = cascade_step(u[0], u[1], u[2], c, s)
        return s, voltage

    a, b = np.empty((n, n)), np.empty((n, 3))
    cc, d = np.empty(n), np.empty(3)
    for i in range(n):
        s0 = np.zeros(n)
        s0[i] = scale
        s1, v = tick(s0, np.zeros(3))
        a[:, i], cc[i] = s1 / scale, v / scale
    for j in range(3):
        u = np.zeros(3)
        u[j] = scale
        s1, v = tick(np.zeros(n), u)
        b[:, j], d[j] = s1 / scale, v / scale
    return a, b, cc.reshape(1, n), d.reshape(1, 3)


#: relative step of the plant's central differences, refined once by Richardson extrapolation. The
#: valve's metering edges close over a softplus of scale 0.1 x valve_closing_twist (2e-4 rad on the
#: paper plant, 2.9e-5 rad on the sized ones) and a linkage step h twists the valve by h x 112 rad/m:
#: the central difference's truncation error grows as (h / scale)^2 (steering.linear's default 1e-7
#: moves the paper plant's slowest mode by a factor 2; 1e-9 leaves 5e-4 of the sized flagship's loaded
#: gain at 0.5 Hz). Richardson's (4 J(h/2) - J(h)) / 3 cancels the h^2 term: at 1e-9 what is left of the
#: truncation is below 1e-6 on both, and the round-off (1e-16 of the 1e9 Pa/s flow terms over h)
#: stays below 1e-6 relative.
JACOBIAN_REL_STEP = 1e-9


def plant_jacobian(p) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the plant at rest, inputs (voltage [V], aligning moment [N m]) (central differences)."""
    x0 = P.neutral_state(p)
    u0 = np.zeros(P.N_INPUTS)
    a_h, b_v = jacobians(p, x0, u0, rel_step=JACOBIAN_REL_STEP)
    a_half, _ = jacobians(p, x0, u0, rel_step=0.5 * JACOBIAN_REL_STEP)
    a = (4.0 * a_half - a_h) / 3.0
    up, um = u0.copy(), u0.copy()
    up[P.U_ALIGNING_MOMENT] += 1.0
    um[P.U_ALIGNING_MOMENT] -= 1.0
    b_m = (P.derivatives(0.0, x0, up, p) - P.derivatives(0.0, x0, um, p)) / 2.0
    return a, np.column_stack([b_v[:, 0], b_m])


def linear_closed_loop(p, c, k_al: float) -> control.StateSpace:
    """Discrete closed loop, command -> road-wheel angle [rad/rad], sampled at the cascade period.

    The plant at rest (:func:`plant_jacobian`) with the voltage and the aligning moment held over each
    tick (zero-order hold, python-control ``c2d``), the moment ``-K_al * delta`` of the sample at the
    tick and the voltage from :func:`cascade_matrices`: the linear form of :func:`loaded_response`
    step for step. Small motions at rest: the regularised Coulomb terms act as their steepest
    viscous dampers there.
    """
    dt = c.sample_time_s
    a, b = plant_jacobian(p)
    cy = np.zeros((2, P.N_STATES))
    cy[0, P.X_ROAD_WHEEL_ANGLE] = 1.0
    cy[1, P.X_COLUMN_ANGLE] = 1.0
    plant_d = control.c2d(control.ss(a, b, cy, np.zeros((2, 2))), dt, method="zoh")
    ad, bd = np.asarray(plant_d.A), np.asarray(plant_d.B)
    bv, bm = bd[:, :1], bd[:, 1:]
    ad = ad - k_al * bm @ cy[:1]
    ac, bc, cc, dc = cascade_matrices(c)
    d_r, d_y = dc[:, :1], dc[:, 1:]
    b_r, b_y = bc[:, :1], bc[:, 1:]
    a_cl = np.block([[ad + bv @ d_y @ cy, bv @ cc], [b_y @ cy, ac]])
    b_cl = np.vstack([bv @ d_r, b_r])
    c_cl = np.hstack([cy[:1], np.zeros((1, ac.shape[0]))])
    return control.ss(a_cl, b_cl, c_cl, np.zeros((1, 1)), dt, inputs=["wheel_angle_cmd_rad"],
                      outputs=["road_wheel_angle_rad"])


def linear_gain(sys: control.StateSpace, freq_hz: np.ndarray) -> np.ndarray:
    """Complex frequency response of ``sys`` at ``freq_hz`` (python-control ``frequency_response``)."""
    resp = control.frequency_response(sys, 2.0 * math.pi * np.atleast_1d(np.asarray(freq_hz, dtype=float)))
    return np.atleast_1d(np.squeeze(resp.magnitude * np.exp(1j * resp.phase)))


def minus_3db_from_points(freq_hz, gain) -> float | None:
    """First -3 dB crossing [Hz] of measured gains, interpolated in log frequency and dB (None: not crossed)."""
    f = np.asarray(freq_hz, dtype=float)
    g = 20.0 * np.log10(np.asarray(gain, dtype=float))
    below = np.flatnonzero(g <= -3.0)
    if not below.size:
        return None
    i = below[0]
    if i == 0:
        return None
    w = (-3.0 - g[i - 1]) / (g[i] - g[i - 1])
    return float(10.0 ** (math.log10(f[i - 1]) + w * (math.log10(f[i]) - math.log10(f[i - 1]))))


def minus_3db_linear(sys: control.StateSpace, f_max_hz: float) -> float | None:
    """First frequency [Hz] below ``f_max_hz`` where the linear closed loop's gain falls to -3 dB (None: none)."""
    from scipy.optimize import brentq

    grid = np.geomspace(1e-3, f_max_hz, 400)
    mag = np.abs(linear_gain(sys, grid))
    below = np.flatnonzero(mag <= MINUS_3DB)
    if not below.size or below[0] == 0:
        return None
    i = below[0]
    return float(brentq(lambda f: abs(linear_gain(sys, f)[0]) - MINUS_3DB, grid[i - 1], grid[i], xtol=1e-9))


def static_compliance(p) -> float:
    """Road-wheel angle per aligning moment [rad/(N m)] at rest with the steering column held.

    The static equilibrium of the plant's path from the column to the road wheel (torsion bar and
    hydraulic assist on the worm, linkage, bushing K_SL, wheel self-centring K_fw) linearised at rest:
    the rows of the plant's Jacobian that set the linkage and wheel accelerations and the three
    pressure rates to zero, solved for the linkage travel, wheel angle and pressures under a unit moment.
    """
    a, b = plant_jacobian(p)
    b_m = b[:, 1]
    rows = [P.X_LINKAGE_VEL, P.X_ROAD_WHEEL_RATE, P.X_SUPPLY_PRESSURE, P.X_LEFT_PRESSURE, P.X_RIGHT_PRESSURE]
    cols = [P.X_LINKAGE_POS, P.X_ROAD_WHEEL_ANGLE, P.X_SUPPLY_PRESSURE, P.X_LEFT_PRESSURE, P.X_RIGHT_PRESSURE]
    scale = np.array([1e-3, 1e-3, 1e5, 1e5, 1e5])  # unknowns in mm, mrad and bar: a well-scaled solve
    sol = np.linalg.solve(a[np.ix_(rows, cols)] * scale, -b_m[rows]) * scale
    return float(sol[1])


def moment_deflection(moment_nm: np.ndarray, k_al: float, p, c, n_substeps: int,
                      relaxation_s: float = 0.0) -> tuple[float, np.ndarray]:
    """(peak |road-wheel angle| [rad], angle per tick) under ``moment_nm`` per tick with zero command.

    ``relaxation_s``: the tyres' relaxation time (sigma / u), by which the wheel's own aligning moment
    ``-K_al * delta`` lags the wheel (0: the quasi-static spring of the step responses).
    """
    moment = np.asarray(moment_nm, dtype=float)
    wheel, _ = _run(np.zeros(moment.size), moment, k_al, p, c, n_substeps, relaxation_s)
    return float(np.max(np.abs(wheel))), wheel


def piston_travel_per_wheel_rad(p) -> float:
    """Piston travel per road-wheel radian, r_p = l_p G N_M [m/rad] (``p``: plant parameters or their numeric form)."""
    return p.piston_lever_m_per_rad * p.worm_rad_per_linkage_m * p.linkage_ratio_m_per_rad


def pump_flow_slew_bound(p) -> float:
    """Road-wheel rate at which the piston's displacement flow equals the pump flow, Q_s / (A_p r_p) [rad/s].

    With ``piston_flow_in_chambers`` the assist cannot move the piston faster (the closed form of the
    pump-flow limit); without it the model has no such limit and this is only the figure it ignores.
    """
    return p.pump_flow_m3_s / (p.piston_area_m2 * piston_travel_per_wheel_rad(p))


@dataclass(frozen=True)
class Capability:
    """The actuator's figures (SI); :meth:`as_dict` is what ``actuator.json`` holds."""

    aligning_stiffness_nm_per_rad: float
    sample_time_s: float
    substeps_per_tick: int
    voltage_limit_v: float
    steps: tuple[StepFigures, ...]
    steps_unloaded: tuple[StepFigures, ...]
    slew_step_rad: float
    slew_window_s: float
    slew_rate_loaded_rad_s: float
    slew_rate_unloaded_rad_s: float
    slew_reached_loaded_rad: float
    pump_flow_slew_bound_rad_s: float
    pump_flow_limit_modelled: bool
    sine_amplitude_rad: float
    frequency_response: tuple[FrequencyPoint, ...]
    bandwidth_minus_3db_hz: float | None
    bandwidth_minus_3db_linear_hz: float | None
    static_compliance_rad_per_nm: float
    relaxation_time_s: float
    shot_moment_peak_nm: float | None
    shot_deflection_rad: float | None
    shot_deflection_static_rad: float | None

    def as_dict(self) -> dict:
        return asdict(self)


def actuator_capability(p, c, k_al: float, n_substeps: int, angle_limit_rad: float = 0.0,
                        shot_moment_nm: np.ndarray | None = None, relaxation_s: float = 0.0) -> Capability:
    """Every figure of the module for plant ``p`` and cascade ``c`` (numeric forms) against ``k_al``.

    ``n_substeps``: RK4 sub-steps per cascade tick; ``angle_limit_rad`` raises the slew step when it is
    larger than :data:`SLEW_STEP_RAD`; ``shot_moment_nm``: the shot's aligning moment per cascade tick
    with the road wheel held straight (None: no shot figures). The shot deflection is that moment run
    through the loaded actuator with zero command (the loop closed, the wheel's own moment lagged by
    ``relaxation_s``, :func:`moment_deflection`); ``shot_deflection_static_rad`` is the static
    compliance times its peak (the column held, no loop, no tyre share).
    """
    steps = tuple(step_figures(s, k_al, p, c, n_substeps) for s in STEP_SIZES_RAD)
    steps_free = tuple(step_figures(s, 0.0, p, c, n_substeps) for s in STEP_SIZES_RAD)
    big = max(SLEW_STEP_RAD, float(angle_limit_rad))
    rate_loaded, reached = slew(big, k_al, p, c, n_substeps)
    rate_free, _ = slew(big, 0.0, p, c, n_substeps)
    sys = linear_closed_loop(p, c, k_al)
    freqs = np.array(SINE_FREQUENCIES_HZ)
    lin = linear_gain(sys, freqs)
    points = []
    for f, g_lin in zip(freqs, lin, strict=True):
        g = sine_response(float(f), SINE_AMPLITUDE_RAD, k_al, p, c, n_substeps)
        points.append(FrequencyPoint(float(f), abs(g), float(np.angle(g)), float(abs(g_lin)), float(np.angle(g_lin))))
    compliance = static_compliance(p)
    shot_peak = shot_defl = shot_static = None
    if shot_moment_nm is not None:
        shot_peak = float(np.max(np.abs(shot_moment_nm)))
        shot_defl, _ = moment_deflection(shot_moment_nm, k_al, p, c, n_substeps, relaxation_s)
        shot_static = compliance * shot_peak
    return Capability(
        aligning_stiffness_nm_per_rad=float(k_al),
        sample_time_s=float(c.sample_time_s),
        substeps_per_tick=int(n_substeps),
        voltage_limit_v=float(c.voltage_limit_v),
        steps=steps,
        steps_unloaded=steps_free,
        slew_step_rad=big,
        slew_window_s=SLEW_WINDOW_S,
        slew_rate_loaded_rad_s=rate_loaded,
        slew_rate_unloaded_rad_s=rate_free,
        slew_reached_loaded_rad=reached,
        pump_flow_slew_bound_rad_s=pump_flow_slew_bound(p),
        pump_flow_limit_modelled=bool(p.piston_flow_in_chambers > 0.5),
        sine_amplitude_rad=SINE_AMPLITUDE_RAD,
        frequency_response=tuple(points),
        bandwidth_minus_3db_hz=minus_3db_from_points(freqs, [pt.gain for pt in points]),
        bandwidth_minus_3db_linear_hz=minus_3db_linear(sys, 0.5 / c.sample_time_s),
        static_compliance_rad_per_nm=compliance,
        relaxation_time_s=float(relaxation_s),
        shot_moment_peak_nm=shot_peak,
        shot_deflection_rad=shot_defl,
        shot_deflection_static_rad=shot_static,
    )
