"""The composition root: the one function that builds a closed loop from a resolved scenario.

:func:`build_closed_loop` wires, for one variant, the driver model, the reference model, the FOMA
controller (feedback design, feedforward plan, limits), the actuator (``sil``: steering plant +
SILS cascade; ``ideal``: commanded angle applied at once), the vehicle (one parameter set per road-
friction segment) and the firing loads, into the named arguments of :func:`scenarios.runtime.loop.run_loop`
(:class:`scenarios.runtime.loop.LoopArgs`).
It checks the wiring (shapes, finiteness, periods) before time zero. SIL and HIL differ
only in the actuator built here: ``actuator="rig"`` (``foma hil``) wires the same loop with the
road-wheel angle coming from the rig over CAN (:data:`scenarios.runtime.loop.ACTUATOR_RIG`); the FOMA's
design model of the actuator is then the SIL plant's (the rig emulates the same steering).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import control
import numpy as np

import vehicle
from firing.loadpath import FX, FY, MX, MZ, firing_loads_into
from foma_control import design as D
from foma_control import feedforward as FF
from foma_control.actuator_model import identify_loaded_actuator, identify_time_constant
from foma_control.driver import MODE_OPEN_LOOP, MODE_PATH, DriverNumeric
from foma_control.feedforward import _closed_loop, plan_feedforward, tick_at_or_after, withdrawal_profile
from foma_control.output_feedback import observer_lqr_design
from foma_control.preview import disturbance_increments, preview_design, preview_terms, prior_terms, with_moment_bias
from foma_control.runtime import (
    ControllerNumeric,
    PreviewNumeric,
    ReferenceNumeric,
    no_preview,
    reference_state0,
    tick_cost_s,
)
from scenarios.core.jit import njit
from scenarios.core.parameters import ParameterError
from scenarios.runtime import loop as L
from scenarios.runtime.columns import N_COLUMNS
from scenarios.runtime.manoeuvres import build_path, path_heading_at
from scenarios.runtime.resolve import Resolved, VariantDef
from scenarios.runtime.vehicle_steps import fine_ticks, vehicle_steps
from steering import plant as SP
from steering.numerics import aligning_output, aligning_stiffness_of
from vehicle import model as VM

#: extra path beyond the distance the vehicle covers (m): preview distance plus margin
PATH_MARGIN_M = 60.0
#: SIL: largest curvature term [N m] of the aligning moment's extrapolation over a coarse vehicle step
#: (:func:`scenarios.runtime.loop.aligning_curvature_nm`); above it the step runs as single ticks. Measured
#: against Radau (scenarios/NOTES.md): with 0.3 the flagship's error is within 1.6x of the single-rate
#: loop's, a chattering FOMA's (double lane change, foma_lqr at the motor rail) within 6x; without it 12-170x
ALIGNING_TOLERANCE_NM = 0.3


class WiringError(ParameterError):
    """The closed loop cannot be built consistently from the scenario (checked before time zero)."""


@dataclass
class ClosedLoop:
    """Everything one variant's run needs, plus what the designs report for ``summary.json``."""

    variant: VariantDef
    loop: L.LoopArgs
    design: dict[str, Any] = field(default_factory=dict)

    @property
    def n_ticks(self) -> int:
        return int(self.loop.n_ticks)


@njit
def loads_on_grid(times, headings, recoil, turret):
    """(F_y, M_z, M_x, F_x) at the CG for each time/heading pair (for the feedforward plan)."""
    out = np.zeros((times.shape[0], 4))
    loads = np.zeros(6)
    for i in range(times.shape[0]):
        firing_loads_into(times[i], headings[i], recoil, turret, loads)
        out[i, 0] = loads[FY]
        out[i, 1] = loads[MZ]
        out[i, 2] = loads[MX]
        out[i, 3] = loads[FX]
    return out


def aligning_stiffness(res: Resolved, design: bool = False) -> float:
    """Aligning stiffness (N m/rad, > 0) the actuator sees at straight running, as configured: of the plant
    vehicle, or with ``design`` of the vehicle the controllers are designed on."""
    veh = res.design_vehicle if design else res.vehicle
    return aligning_stiffness_of(veh, res.speed_m_s, res.scenario.actuator.aligning_moment)


def actuator_time_constant(res: Resolved, kind: str, cache: dict) -> tuple[float, dict[str, Any]]:
    """Design-model time constant of the actuator kind (0 for ideal) and how it was obtained."""
    if kind == "ideal":
        return 0.0, {"method": "ideal", "time_constant_s": 0.0}
    am = res.foma.actuator_model
    if am.sil_method == "fixed":
        return am.sil_time_constant_s, {"method": "fixed", "time_constant_s": am.sil_time_constant_s}
    key = "sil_identification"
    if key not in cache:
        plant, cascade = res.plant.numeric(), res.cascade.numeric(res.plant)
        ident = identify_time_constant(
            plant,
            cascade,
            aligning_stiffness(res, design=True),
            am.identification_step_rad,
            am.identification_window_s,
            res.scenario.actuator.substeps,
        )
        cache[key] = ident
    ident = cache[key]
    return ident.time_constant_s, {"method": "identified", **vars(ident)}


def loaded_actuator(res: Resolved, cache: dict):
    """The SIL actuator's identified loaded model (:func:`foma_control.actuator_model.identify_loaded_actuator`),
    once per scenario (``cache``) and per process."""
    key = "sil_loaded_identification"
    if key not in cache:
        am = res.foma.actuator_model
        k_al = aligning_stiffness(res, design=True)
        cache[key] = identify_loaded_actuator(
            res.plant.numeric(), res.cascade.numeric(res.plant), k_al, tuple(am.identification_amplitudes_rad),
            res.foma.limits.rate_rad_s, k_al * am.identification_step_rad, am.identification_window_s,
            res.scenario.actuator.substeps * res.cascade_ticks, am.loaded_model_order)
    return cache[key]


def design_model(res: Resolved, variant: VariantDef, cache: dict) -> tuple[control.StateSpace, dict[str, Any]]:
    """The nominal model a variant is designed on (with the vehicle's relaxation and roll), and how its
    actuator model was obtained. On the SIL actuator the receding-horizon FOMA, the feedforward plan and the
    LQR use the loaded model with the aligning-moment input (identified once per scenario); the PID the
    first-order one. The vehicle is the design vehicle
    (``controllers.design_vehicle``, default the plant's)."""
    veh = res.design_vehicle
    options = {"relaxation": veh.tyre.relaxation_enabled, "roll": veh.roll.enabled}
    if variant.actuator == "sil" and (variant.feedback == "preview" or variant.feedforward or variant.lqr_observer):
        act = loaded_actuator(res, cache)
        model = D.loaded_nominal_model(veh, res.speed_m_s, act, aligning_output(res.scenario.actuator.aligning_moment),
                                       **options)
        return model, act.summary()
    tau, tau_info = actuator_time_constant(res, variant.actuator, cache)
    return D.nominal_model(veh, res.speed_m_s, tau, **options), tau_info


def _driver(res: Resolved) -> tuple[DriverNumeric, Any]:
    d = res.driver
    sc = res.scenario
    length = res.speed_m_s * res.duration_s + PATH_MARGIN_M + d.preview_time_s * res.speed_m_s
    path = build_path(sc.manoeuvre, length)
    corner = vehicle.steady_cornering(res.vehicle, res.speed_m_s)
    empty = np.zeros(2)
    if path is None:
        mode = MODE_OPEN_LOOP
        px = py = ps = empty + np.array([0.0, 1.0])
        man = res.manoeuvre_si
        prof_t = np.array([man["time_s"]])
        prof_a = np.array([man["wheel_angle_rad"]])
    else:
        mode = MODE_PATH
        px, py, ps = (np.ascontiguousarray(a, dtype=np.float64) for a in path)
        prof_t = np.zeros(1)
        prof_a = np.zeros(1)
    dn = DriverNumeric(
        mode=mode,
        preview_time_s=d.preview_time_s,
        min_preview_distance_m=d.min_preview_distance_m,
        gain=d.gain,
        effective_wheelbase_m=corner.effective_wheelbase_m,
        understeer_rad_per_m_s2=corner.understeer_gradient_rad_per_m_s2,
        max_wheel_angle_rad=d.max_wheel_angle_rad,
        delay_ticks=int(res.reaction_delay_driver_ticks),
        lag_coefficient=math.exp(-d.period_s / d.neuromuscular_time_constant_s),
        path_x_m=px,
        path_y_m=py,
        path_s_m=ps,
        profile_time_s=prof_t,
        profile_angle_rad=prof_a,
    )
    return dn, path


def _predicted_heading(res: Resolved, path, model: control.StateSpace, times: np.ndarray) -> np.ndarray:
    """Heading the fire-control computer expects at each time (for a stabilised turret's azimuth)."""
    if path is not None:
        return path_heading_at(path, res.speed_m_s * times)
    man = res.manoeuvre_si
    steer = np.where(times >= man["time_s"], man["wheel_angle_rad"], 0.0)
    resp = control.forced_response(model[:, 0], timepts=times, inputs=steer)
    return np.asarray(resp.outputs)[list(model.output_labels).index("heading_rad")]


def recoil_inputs(res: Resolved, path, model: control.StateSpace, times: np.ndarray) -> np.ndarray:
    """The announced rounds' recoil loads at the CG at ``times`` [s] as the disturbance inputs of a linear
    vehicle model: columns F_y [N], M_z [N m] (and M_x [N m] with roll), with the heading the fire-control
    computer expects (a stabilised turret's azimuth follows it)."""
    heading = _predicted_heading(res, path, model, times)
    grid = loads_on_grid(times, np.ascontiguousarray(heading), res.planned_recoil, res.turret)
    cols = [grid[:, 0], grid[:, 1]] + ([grid[:, 2]] if res.design_vehicle.roll.enabled else [])
    return np.column_stack(cols)


def _check(name: str, arr) -> None:
    a = np.asarray(arr, dtype=float)
    if not np.all(np.isfinite(a)):
        raise WiringError(f"{name}: non-finite values in the built closed loop")


def _actuator_kind(variant: VariantDef, actuator: str | None) -> int:
    """The loop's actuator kind of ``variant``, or of the replacing ``actuator`` (``"rig"`` for the HIL host)."""
    if actuator is not None:
        if actuator not in ("sil", "ideal", "rig"):
            raise WiringError(f"variant {variant.name}: unknown actuator {actuator!r} (sil, ideal or rig)")
        if actuator == "rig" and variant.actuator != "sil":
            raise WiringError(
                f"variant {variant.name}: actuator {variant.actuator!r} cannot run on the rig "
                "(only sil variants have a steering actuator to put on it)"
            )
    if actuator == "rig":
        return L.ACTUATOR_RIG
    return L.ACTUATOR_SIL if variant.actuator == "sil" else L.ACTUATOR_IDEAL


def common_period_ticks(res: Resolved) -> int:
    """The largest number of base ticks that divides the driver's and the FOMA's periods."""
    return math.gcd(int(res.driver_ticks), int(res.foma_ticks))


def reference_step_ticks(res: Resolved) -> int:
    """Base ticks of the reference model's step: the driver's period when the FOMA's divides it, else
    :func:`common_period_ticks` (the driver's angle is constant over a step, its FOMA ticks read the
    step's dense output)."""
    driver, foma = int(res.driver_ticks), int(res.foma_ticks)
    return driver if driver % foma == 0 else common_period_ticks(res)


def vehicle_step_ticks(res: Resolved, kind: int) -> int:
    """Base ticks of the vehicle's coarse RK4 step: :func:`common_period_ticks` with ``vehicle_integration:
    multirate`` (SIL and ideal actuator; every driver and FOMA tick a step start), 1 with ``every_tick`` and on
    the rig (its angle arrives tick by tick)."""
    if kind == L.ACTUATOR_RIG or res.scenario.vehicle_integration == "every_tick":
        return 1
    return common_period_ticks(res)


def vehicle_schedule(res: Resolved, coarse_ticks: int) -> np.ndarray:
    """The vehicle's step per tick (:func:`scenarios.runtime.vehicle_steps.vehicle_steps`) with coarse steps
    of ``coarse_ticks``, single ticks before friction changes and over the recoil pulses of the rounds
    announced and of those that leave: the shot-free twin (no rounds leave, the same announced)
    steps as its run does, so the run-minus-twin figures carry no difference of schedule."""
    fine = fine_ticks(res.n_ticks, res.base_step_s, (res.planned_recoil, res.recoil), res.friction_ticks)
    return vehicle_steps(fine, coarse_ticks)


def reference_model(res: Resolved, tau_s: float, ticks: int | None = None) -> ReferenceNumeric:
    """The driver's intended motion: the scenario's vehicle model without loads behind the first-order
    actuator model ``1/(tau_s s + 1)`` of the variant's actuator (none for the ideal actuator, ``tau_s`` 0; the
    same for every variant on one actuator, the receding-horizon FOMA's included), sampled with a zero-order
    hold at half the reference step of ``ticks`` base ticks (default :func:`reference_step_ticks`; a divisor
    of the driver's period)."""
    ticks = reference_step_ticks(res) if ticks is None else int(ticks)
    step = ticks * res.base_step_s
    m = 1 if tau_s > 0.0 else 0
    a, b, c = np.zeros((m, m)), np.zeros(m), np.ones(m)
    rate_a, rate_b = np.zeros((m, m)), np.zeros(m)
    if m:
        continuous = control.ss([[-1.0 / tau_s]], [[1.0 / tau_s]], [[1.0]], [[0.0]])
        half = control.c2d(continuous, 0.5 * step, method="zoh")
        a, b = np.asarray(half.A, dtype=float).reshape(1, 1), np.asarray(half.B, dtype=float).reshape(1)
        rate_a = np.asarray(continuous.A, dtype=float).reshape(1, 1)
        rate_b = np.asarray(continuous.B, dtype=float).reshape(1)
    return ReferenceNumeric(
        x0=reference_state0(res.speed_m_s, m),
        actuator_a=np.ascontiguousarray(a),
        actuator_b=np.ascontiguousarray(b),
        actuator_c=np.ascontiguousarray(c),
        actuator_d=0.0 if m else 1.0,
        actuator_rate_a=np.ascontiguousarray(rate_a),
        actuator_rate_b=np.ascontiguousarray(rate_b),
        step_s=step,
        ticks=ticks,
    )


def measurement_std(res: Resolved) -> np.ndarray:
    """Standard deviation of each measured error [SI] (the scenario's sensor noise, the wheel encoder's)."""
    sd = res.sensor_noise_si
    return np.array([sd["lateral_velocity_m_s"], sd["yaw_rate_rad_s"], sd["heading_rad"], sd["position_m"],
                     res.foma.preview.wheel_encoder_std_rad])


def _feedback(res: Resolved, variant: VariantDef, model: control.StateSpace, tau: float,
              info: dict[str, Any]) -> tuple[control.StateSpace, np.ndarray]:
    """The variant's discrete feedback controller on the FOMA errors and its observer input of the applied
    correction (zero without an observer, :class:`foma_control.runtime.ControllerNumeric`); its design
    figures go into ``info``. The LQR with ``variant.lqr_observer`` (on the SIL actuator) is the compensator
    with an observer on the variant's design ``model`` (:mod:`foma_control.output_feedback`; with
    ``variant.lqr_step_weight``, the feedback-only LQR, on the weights ``lqr_feedback_only``, its cost
    weighs the correction's step), else the static gain on the yaw-plane model with the first-order
    actuator of time constant ``tau`` (:func:`foma_control.design.lqr_design`: the ideal actuator's,
    ``tau`` 0; ``foma_control/MODEL_NOTES.md``). The PID's wheel term acts where the wheel angle is measured: on the SIL
    actuator, and on the rig a SIL variant is run on (not on the ideal actuator)."""
    foma = res.foma
    period = foma.period_s
    if variant.feedback in ("none", "preview"):
        ctrl = D.no_controller(period)
        return ctrl, np.zeros(ctrl.nstates)
    if variant.feedback == "pid":
        gains = foma.pid if variant.actuator == "sil" else foma.pid.model_copy(update={"wheel_gain": 0.0})
        info["pid"] = gains.model_dump()
        ctrl = D.pid_controller(gains, period)
        return ctrl, np.zeros(ctrl.nstates)
    if variant.feedback == "lqr":
        if not variant.lqr_observer:
            static = D.lqr_design(res.design_vehicle, res.speed_m_s, tau, foma.lqr, period)
            info["lqr"] = {
                "weights": "lqr",
                "gain": static.gain.tolist(),
                "design_states": list(static.design_states),
                "closed_loop_pole_radius_max": float(np.abs(static.closed_loop_poles).max()),
            }
            return static.controller, np.zeros(static.controller.nstates)
        group = variant.lqr_weights_group
        weights = getattr(foma, group)
        step = weights.max_correction_step_rad if variant.lqr_step_weight else None
        lq = observer_lqr_design(model, period, weights, foma.preview, wheel_measured=variant.actuator == "sil",
                                 measurement_std=measurement_std(res), max_step_rad=step)
        info["lqr"] = {
            "weights": group,
            "gain": lq.gain.tolist(),
            "design_states": list(lq.design_states),
            "closed_loop_pole_radius_max": float(np.abs(lq.closed_loop_poles).max()),
            "observer_pole_radius_max": float(np.abs(lq.observer_poles).max()),
        }
        return lq.controller, lq.applied_b
    raise WiringError(f"variant {variant.name}: unknown feedback {variant.feedback!r}")  # pragma: no cover


class FireControl(NamedTuple):
    """The feedforward as the loop plays it (:func:`foma_control.runtime.feedforward_value`)."""

    profile_rad: np.ndarray      # the plan, one value per FOMA tick
    withdrawal_rad: np.ndarray   # what is played instead when the announced shot does not come
    arm_tick: int                # FOMA tick of the announced first round (-1: no plan)
    fired_tick: int              # first FOMA tick at or after the first round's fired time (-1: misfire)
    confirm_ticks: int           # FOMA ticks the plan waits for the fired signal


def _fired_and_confirm(res: Resolved) -> tuple[int, int]:
    """The FOMA tick at or after the first round's fired time (-1: a misfire), and the ticks the fire control
    waits for it (``feedforward.confirm_window_s``)."""
    period = res.foma.period_s
    first = res.scenario.firing.events[0]
    fired = -1 if first.misfire else tick_at_or_after(float(res.shot_times_s[0]) + first.fire_offset_s, period)
    return fired, int(round(res.foma.feedforward.confirm_window_s / period))


def _fire_control(res: Resolved, plan, n_f: int) -> FireControl:
    """Arm at the announced first round, confirm by its fired signal, withdraw without one (first event)."""
    ff = np.zeros(n_f)
    ff[: min(n_f, plan.profile_rad.size)] = plan.profile_rad[:n_f]
    arm = plan.arm_tick
    fired, confirm = _fired_and_confirm(res)
    if fired == arm:
        withdrawal = np.zeros(n_f)
    else:
        withdrawal = withdrawal_profile(replace(plan, profile_rad=ff), arm,
                                        params=res.foma.feedforward, angle_limit_rad=res.foma.limits.angle_rad)
    return FireControl(ff, withdrawal, arm, fired, confirm)


def _no_fire_control(n_f: int) -> FireControl:
    return FireControl(np.zeros(n_f), np.zeros(n_f), -1, -1, 0)


def _feedforward(
    res: Resolved, path, full: control.StateSpace, ctrl, applied_b: np.ndarray, wheel_used: bool,
    info: dict[str, Any]
) -> FireControl:
    """The fire-control feedforward, one value per FOMA tick, with its arming and withdrawal."""
    n, h = res.n_ticks, res.base_step_s
    n_f = n // res.foma_ticks + 1
    times = np.arange(n + 1) * h
    plan = plan_feedforward(
        full,
        ctrl,
        h,
        res.foma_ticks,
        recoil_inputs(res, path, full, times),
        res.shot_times_s,
        params=res.foma.feedforward,
        angle_limit_rad=res.foma.limits.angle_rad,
        wheel_error_used=wheel_used,
        controller_applied_b=applied_b,
    )
    fc = _fire_control(res, plan, n_f)
    info["feedforward_plan"] = {
        "first_tick": plan.first_tick,
        "last_tick": plan.last_tick,
        "start_s": plan.first_tick * res.foma.period_s,
        "peak_profile_rad": float(np.abs(fc.profile_rad).max()),
        "predicted_peaks_feedback_only": plan.predicted_peak_without,
        "predicted_peaks_with_feedforward": plan.predicted_peak_with,
        "armed_tick": fc.arm_tick,
        "fired_tick": fc.fired_tick,
        "confirm_window_ticks": fc.confirm_ticks,
        "withdrawn": fc.fired_tick < 0 or fc.fired_tick > fc.arm_tick + fc.confirm_ticks,
    }
    return fc


def _event_loads(res: Resolved, loads: np.ndarray) -> tuple[np.ndarray, list[tuple[float, np.ndarray]]]:
    """The announced loads (rows: base ticks) split into the first event's and each later event's
    (announced time, loads): a later event's part starts at its announced time."""
    starts = [ev.time_s for ev in res.scenario.firing.events[1:]]
    ticks = [int(round(t / res.base_step_s)) for t in starts] + [loads.shape[0]]
    first = loads.copy()
    first[ticks[0]:] = 0.0
    rest = []
    for i, t in enumerate(starts):
        part = np.zeros_like(loads)
        part[ticks[i]:ticks[i + 1]] = loads[ticks[i]:ticks[i + 1]]
        rest.append((t, part))
    return first, rest


def _preview(res: Resolved, path, model: control.StateSpace, wheel_used: bool, shot_preview: bool,
             info: dict[str, Any]) -> tuple[PreviewNumeric, FireControl]:
    """The receding-horizon law (:mod:`foma_control.preview`) with the fire control's schedule as its preview."""
    foma = res.foma
    period = foma.period_s
    n, h, ticks = res.n_ticks, res.base_step_s, res.foma_ticks
    n_f = n // ticks + 1
    model = with_moment_bias(model, foma.preview.moment_bias_time_constant_s)
    design = preview_design(model, period, foma.preview, wheel_measured=wheel_used,
                            measurement_std=measurement_std(res))
    nz = design.a.shape[0]
    term_first, term_rest = np.zeros(n_f), np.zeros(n_f)
    dist_first, dist_rest = np.zeros((n_f, nz)), np.zeros((n_f, nz))
    fc = _no_fire_control(n_f)
    announce = -1
    if shot_preview:
        times = np.arange(n + 1) * h
        first, rest = _event_loads(res, recoil_inputs(res, path, model, times))
        dist_first = disturbance_increments(design, FF.disturbance_response(model, h, first)[::ticks][:n_f])
        term_first = preview_terms(design, dist_first)
        for t_event, part in rest:
            d = disturbance_increments(design, FF.disturbance_response(model, h, part)[::ticks][:n_f])
            dist_rest += d
            term = preview_terms(design, d)
            term[: max(tick_at_or_after(t_event - foma.feedforward.lead_s, period), 0)] = 0.0
            term_rest += term
        arm = tick_at_or_after(float(res.shot_times_s[0]), period)
        fc = FireControl(np.zeros(n_f), np.zeros(n_f), arm, *_fired_and_confirm(res))
        announce = max(tick_at_or_after(float(res.shot_times_s[0]) - foma.feedforward.lead_s, period), 0)
    term_prior = prior_terms(design, dist_first, foma.preview.late_share, fc.confirm_ticks)
    arrays = (design.a, design.b, design.c, design.observer_gain, design.gain, term_first, term_rest, dist_first,
              dist_rest)
    pn = PreviewNumeric(1, *(np.ascontiguousarray(x, dtype=float) for x in arrays), announce,
                        1 if foma.preview.waiting == "imminent" else 0, 1.0 / (1.0 + foma.preview.misfire_weight),
                        np.ascontiguousarray(term_prior, dtype=float))
    info["preview"] = {
        "design_states": list(design.state_labels),
        "gain": design.gain.tolist(),
        "spectral_radius": design.spectral_radius,
        "law_spectral_radius": design.law_spectral_radius,
        "announce_tick": announce,
        "armed_tick": fc.arm_tick,
        "fired_tick": fc.fired_tick,
        "confirm_window_ticks": fc.confirm_ticks,
        "waiting": foma.preview.waiting,
        "late_share": foma.preview.late_share,
        "peak_preview_term_rad": float(np.abs(term_first).max(initial=0.0) + np.abs(term_rest).max(initial=0.0)),
    }
    return pn, fc


def _linear_spectral_radius(res: Resolved, full: control.StateSpace, ctrl, wheel_used: bool) -> float:
    """Spectral radius of the linear closed loop of the design on the full nominal model at the FOMA period."""
    sampled = control.c2d(full[:, 0], res.foma.period_s, method="zoh")
    ce = np.asarray(full.C).copy()
    if not wheel_used:
        ce[D.E_WHEEL, :] = 0.0
    phi = _closed_loop(np.asarray(sampled.A), np.asarray(sampled.B), ce, ctrl)[0]
    return float(np.abs(np.linalg.eigvals(phi)).max())


def _controller_numeric(res: Resolved, ctrl, applied_b: np.ndarray, fc: FireControl, wheel_used: bool,
                        preview: PreviewNumeric) -> ControllerNumeric:
    """The feedback controller, feedforward profile and limits in compiled form (checked against the errors)."""
    foma = res.foma
    a_c = np.ascontiguousarray(np.atleast_2d(ctrl.A)) if ctrl.nstates else np.zeros((0, 0))
    b_c = np.ascontiguousarray(np.atleast_2d(ctrl.B)) if ctrl.nstates else np.zeros((0, D.N_ERRORS))
    c_c = np.ascontiguousarray(np.atleast_2d(ctrl.C)[0]) if ctrl.nstates else np.zeros(0)
    d_c = np.ascontiguousarray(np.atleast_2d(ctrl.D)[0])
    applied_b = np.ascontiguousarray(applied_b, dtype=float)
    if (d_c.shape != (D.N_ERRORS,) or b_c.shape[1:] != (D.N_ERRORS,) or a_c.shape[0] != c_c.shape[0]
            or applied_b.shape != c_c.shape):
        raise WiringError(f"controller matrices do not match the {D.N_ERRORS} errors")
    return ControllerNumeric(
        a=a_c,
        b=b_c,
        c=c_c,
        d=d_c,
        applied_b=applied_b,
        feedforward_rad=fc.profile_rad,
        withdrawal_rad=fc.withdrawal_rad,
        arm_tick=fc.arm_tick,
        fired_tick=fc.fired_tick,
        confirm_ticks=fc.confirm_ticks,
        angle_limit_rad=foma.limits.angle_rad,
        rate_limit_rad_s=foma.limits.rate_rad_s,
        period_s=foma.period_s,
        wheel_error_used=1.0 if wheel_used else 0.0,
        preview=preview,
    )


def _sensor_noise(res: Resolved) -> np.ndarray:
    """Seeded sensor noise, one draw per base tick and sensor (NOISE_* columns), the same for every variant."""
    rng = np.random.default_rng(res.scenario.seed)
    sd = res.sensor_noise_si
    std = np.array(
        [sd["yaw_rate_rad_s"], sd["heading_rad"], sd["lateral_velocity_m_s"], sd["position_m"], sd["position_m"]]
    )
    return rng.standard_normal((res.n_ticks + 1, L.N_NOISE)) * std


def _check_wiring(loop: L.LoopArgs) -> None:
    """Shapes, finiteness and periods of a built loop, before time zero."""
    for name, arr in (
        ("reference model", loop.reference.x0),
        ("controller", loop.controller.d),
        ("feedforward profile", loop.controller.feedforward_rad),
        ("feedforward withdrawal", loop.controller.withdrawal_rad),
        ("preview law", loop.controller.preview.gain),
        ("preview terms", loop.controller.preview.term_first),
        ("sensor noise", loop.noise),
        ("steering plant", loop.plant_state0),
    ):
        _check(name, arr)
    if not (loop.driver_ticks >= 1 and loop.foma_ticks >= 1 and loop.actuator_ticks >= 1):
        raise WiringError("periods must be at least one base step")
    steps = loop.vehicle_steps
    starts = np.nonzero(steps)[0]
    if (steps.shape != (loop.n_ticks + 1,) or steps[loop.n_ticks] != 1
            or not np.array_equal(starts[:-1] + steps[starts[:-1]], starts[1:])):
        raise WiringError("vehicle steps: must tile the run from tick 0 to its end")
    if loop.actuator_kind == L.ACTUATOR_RIG and steps.max() > 1:
        raise WiringError("vehicle steps: the rig's road-wheel angle arrives tick by tick (one step per tick)")
    for name, period in (("driver", loop.driver_ticks), ("FOMA", loop.foma_ticks), ("reference", loop.reference.ticks)):
        if not np.all(steps[::period] > 0):
            raise WiringError(f"vehicle steps: a {name} tick falls inside a vehicle step (its sensors need the state)")


def build_closed_loop(
    res: Resolved, variant: VariantDef, cache: dict | None = None, actuator: str | None = None,
    vehicle_ticks: int | None = None, aligning_tolerance_nm: float | None = None,
) -> ClosedLoop:
    """Build the closed loop of ``variant`` (``cache`` shares the actuator identification).

    ``actuator`` replaces the variant's actuator kind: ``"rig"`` for the HIL host (only for variants
    whose actuator is ``sil``: the ideal bound has nothing to put on a rig). ``vehicle_ticks`` replaces
    the vehicle's coarse step (:func:`vehicle_step_ticks`; a divisor of the reference step, for studies).
    """
    cache = {} if cache is None else cache
    kind = _actuator_kind(variant, actuator)
    veh = res.vehicle
    vps = tuple(
        vehicle.with_options(veh, **{"tyre.road_friction_scale": float(m)}).numeric() for m in res.friction_scales
    )
    sp = res.plant.numeric()
    aligning_index = VM.OUTPUT_NAMES.index(aligning_output(res.scenario.actuator.aligning_moment))
    dn, path = _driver(res)
    full, tau_info = design_model(res, variant, cache)
    rn = reference_model(res, actuator_time_constant(res, variant.actuator, cache)[0])
    info: dict[str, Any] = {
        "actuator": "rig" if kind == L.ACTUATOR_RIG else variant.actuator,
        "actuator_model": tau_info,
        "feedback": variant.feedback,
        "feedforward": variant.feedforward,
    }
    ctrl, applied_b = _feedback(res, variant, full, tau_info.get("time_constant_s", 0.0), info)
    wheel_used = variant.actuator == "sil"
    n_f = res.n_ticks // res.foma_ticks + 1
    preview = no_preview(n_f)
    if variant.feedback == "preview":
        preview, fc = _preview(res, path, full, wheel_used, variant.feedforward, info)
        info["linear_closed_loop_spectral_radius"] = info["preview"]["spectral_radius"]
    else:
        fc = (_feedforward(res, path, full, ctrl, applied_b, wheel_used, info) if variant.feedforward
              else _no_fire_control(n_f))
        info["linear_closed_loop_spectral_radius"] = _linear_spectral_radius(res, full, ctrl, wheel_used)
    try:
        loop = L.LoopArgs(
            n_ticks=res.n_ticks,
            step_s=res.base_step_s,
            driver_ticks=res.driver_ticks,
            foma_ticks=res.foma_ticks,
            actuator_ticks=res.cascade_ticks,
            substeps=res.scenario.actuator.substeps,
            vehicle_steps=vehicle_schedule(res, vehicle_step_ticks(res, kind) if vehicle_ticks is None
                                           else int(vehicle_ticks)),
            aligning_tolerance_nm=ALIGNING_TOLERANCE_NM if aligning_tolerance_nm is None else aligning_tolerance_nm,
            vehicle_params=vps,
            friction_ticks=res.friction_ticks,
            vehicle_state0=VM.initial_state(res.speed_m_s),
            actuator_kind=kind,
            plant=sp,
            cascade=res.cascade.numeric(res.plant),
            plant_state0=SP.neutral_state(sp),
            aligning_index=aligning_index,
            recoil=res.recoil,
            turret=res.turret,
            driver=dn,
            reference=rn,
            controller=_controller_numeric(res, ctrl, applied_b, fc, wheel_used, preview),
            noise=_sensor_noise(res),
        )
        _check_wiring(loop)
        if variant.feedback == "preview":
            info["preview"]["tick_cost_s"] = tick_cost_s(loop.controller)
    except WiringError as exc:
        raise WiringError(f"variant {variant.name}: {exc}") from None
    return ClosedLoop(variant=variant, loop=loop, design=info)


def simulate(closed: ClosedLoop) -> np.ndarray:
    """Run the closed loop; returns the traces (``n_ticks + 1`` rows, :data:`scenarios.runtime.columns.ALL_COLUMNS`)."""
    traces = np.empty((closed.n_ticks + 1, N_COLUMNS))
    L.run_loop(closed.loop, traces)
    return traces


def compile_loop(closed: ClosedLoop) -> None:
    """Compile (or load from the cache) the loop for ``closed``'s types: a run of zero ticks."""
    simulate(ClosedLoop(closed.variant, closed.loop._replace(n_ticks=0), closed.design))


def shimmy_check(res: Resolved) -> dict[str, Any]:
    """Linear stability of the road wheel on the linkage compliance under the relaxed aligning moment.

    With the linkage held, the plant's road wheel (J_fw, B_fw, K_SL + K_fw) carries the tyres'
    aligning moment ``C_al * alpha'``, where the relaxed slip follows ``-delta`` with the time constant
    ``sigma/u``: ``(J s^2 + B s + K)(tau s + 1) + C_al = 0``. A root in the right half plane is a
    shimmy mode: the steering loop then has to stabilise the wheel, which it cannot do once its
    voltage saturates (a limit cycle of tens of degrees). Reported before time zero.
    """
    p = res.plant
    c_al = aligning_stiffness(res)
    k = p.linkage_stiffness_nm_per_rad + p.wheel_stiffness_nm_per_rad
    tau = res.vehicle.tyre.relaxation_length_m / res.speed_m_s if res.vehicle.tyre.relaxation_enabled else 0.0
    poly = np.polyadd(np.polymul([p.wheel_inertia_kgm2, p.wheel_damping_nm_s_per_rad, k], [tau, 1.0]), [c_al])
    roots = np.roots(poly)
    osc = roots[np.argmax(np.abs(roots.imag))]
    growth = float(roots.real.max())
    stable = growth < 0.0
    msg = (
        f"road-wheel mode {abs(osc.imag) / (2 * np.pi):.1f} Hz, growth rate {growth:+.2f} 1/s: the wheel on the "
        f"linkage compliance K_SL = {p.linkage_stiffness_nm_per_rad:g} N m/rad shimmies under the aligning "
        f"stiffness {c_al:.0f} N m/rad with tyre relaxation; consider actuator.plant_overrides "
        f"wheel_damping_nm_s_per_rad (a steering damper)"
    )
    return {
        "stable": stable,
        "growth_rate_per_s": growth,
        "frequency_hz": float(abs(osc.imag) / (2 * np.pi)),
        "aligning_stiffness_nm_per_rad": c_al,
        "relaxation_time_constant_s": tau,
        "wheel_damping_nm_s_per_rad": p.wheel_damping_nm_s_per_rad,
        "message": msg,
    }
