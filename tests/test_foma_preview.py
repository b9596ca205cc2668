"""The receding-horizon FOMA (:mod:`foma_control.preview`) against independent mathematics, and the
identified loaded actuator (:func:`foma_control.actuator_model.identify_loaded_actuator`) against the SIL loop."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from foma_control import design as D
from foma_control.actuator_model import identification_inputs, simulate_loaded_actuator
from foma_control.preview import (
    BIAS_STATE,
    MOMENT_INPUT,
    augmented,
    preview_design,
    preview_terms,
    prior_terms,
    state_weight,
    with_moment_bias,
)
from foma_control.runtime import ControllerNumeric, PreviewNumeric, no_preview, preview_shift, preview_step
from scenarios.runtime.compose import aligning_stiffness, loaded_actuator
from scenarios.runtime.resolve import resolve
from scenarios.runtime.schema import load_scenario
from steering import plant as SP
from steering.capability import loaded_response

FLAGSHIP = "broadside_105mm_8x8"
PERIOD_S = 0.005
STD = np.array([0.005, 1.7e-4, 1.7e-4, 0.01, 2e-4])


@pytest.fixture(scope="module")
def res():
    sc, path = load_scenario(FLAGSHIP)
    return resolve(sc, path)


@pytest.fixture(scope="module")
def design(res):
    """The law on the first-order actuator model with relaxation and roll (the mathematics does not
    depend on which actuator model the design carries; no identification needed)."""
    model = D.nominal_model(res.vehicle, res.speed_m_s, 0.2, relaxation=True, roll=True)
    return preview_design(model, PERIOD_S, res.foma.preview, wheel_measured=True, measurement_std=STD)


def _matrix_sqrt(m: np.ndarray) -> np.ndarray:
    w, v = np.linalg.eigh(0.5 * (m + m.T))
    return (v * np.sqrt(np.clip(w, 0.0, None))) @ v.T


def _augmented_cost(res, design):
    """The law's augmented model ``[z; u_prev]`` (Phi, Gam, E) and its cost: the state weight Q and the
    step weight r, from the preset's scales."""
    n = design.a.shape[0]
    phi, gam, e = augmented(design.a, design.b)
    q = np.zeros((n + 1, n + 1))
    q[:n, :n] = state_weight(design.c, res.foma.preview)
    q[n, n] = 1.0 / res.foma.preview.correction_scale_rad ** 2
    return phi, gam, e, q, 1.0 / res.foma.preview.correction_step_scale_rad ** 2


def test_the_explicit_law_is_the_finite_horizon_least_squares_minimiser(res, design):
    """With the disturbance zero beyond N ticks, the infinite-horizon cost is the N-tick cost plus the
    Riccati cost-to-go x_N' P x_N: the batch least squares over v_0..v_{N-1} (numpy lstsq, formed from the
    augmented model alone) must give the law's first move and, in closed loop, every move. Tolerance 1e-7
    of the largest move: the batch matrix's condition number is about 1e6 (Riccati weights of heading
    and lateral offset span 10 decades)."""
    rng = np.random.default_rng(3)
    n = design.a.shape[0]
    phi, gam, e, q, r = _augmented_cost(res, design)
    horizon = 80
    x0 = np.concatenate([rng.standard_normal(n) * 1e-3, [1e-3]])
    d = np.zeros((horizon, n))
    d[10:30] = rng.standard_normal((20, n)) * 1e-4
    # x_k = Phi^k x0 + sum_i Phi^(k-1-i) (Gam v_i + E d_i): affine in v
    free = np.zeros((horizon + 1, n + 1))
    forced = np.zeros((horizon + 1, n + 1, horizon))
    free[0] = x0
    for k in range(horizon):
        free[k + 1] = phi @ free[k] + e @ d[k]
        forced[k + 1] = phi @ forced[k]
        forced[k + 1][:, k] += gam
    qs, ps = _matrix_sqrt(q), _matrix_sqrt(design.riccati)
    rows = [qs @ forced[k] for k in range(horizon)] + [ps @ forced[horizon], math.sqrt(r) * np.eye(horizon)]
    rhs = [-qs @ free[k] for k in range(horizon)] + [-ps @ free[horizon], np.zeros(horizon)]
    v_batch = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]

    terms = preview_terms(design, d)
    x = x0.copy()
    v_law = np.zeros(horizon)
    for k in range(horizon):
        v_law[k] = -design.gain @ x - terms[k]
        x = phi @ x + gam * v_law[k] + e @ d[k]
    scale = np.abs(v_batch).max()
    assert abs(v_law[0] - v_batch[0]) <= 1e-7 * scale
    np.testing.assert_allclose(v_law, v_batch, rtol=0, atol=1e-7 * scale)


def test_the_prior_terms_minimise_the_expected_cost_over_the_fire_times(res, design):
    """A round on time (tick 30, probability 1 - p) or 1 or 2 ticks late (p/2 each), revealed at its fired
    tick, each outcome controlled optimally once revealed: the batch least squares over the moves of every
    information state (moves shared by the outcomes not yet told apart; the weights the square roots of
    the probabilities; the Riccati cost-to-go at the end) against the law with :func:`prior_terms` before
    the announced tick. Same tolerance as the single-outcome batch (1e-7 of the largest move)."""
    rng = np.random.default_rng(4)
    n = design.a.shape[0]
    phi, gam, e, q, r = _augmented_cost(res, design)
    horizon, shot, late_share = 80, 30, 0.3
    shot_d = rng.standard_normal((12, n)) * 1e-4
    outcomes = [(shot, 1.0 - late_share), (shot + 1, late_share / 2), (shot + 2, late_share / 2)]
    x0 = np.concatenate([rng.standard_normal(n) * 1e-3, [1e-3]])
    columns: dict[tuple, int] = {}

    def column(k: int, fired: int) -> int:
        told = fired if fired <= k else tuple(f for f, _ in outcomes if f > k)  # what the controller knows at k
        return columns.setdefault((k, told), len(columns))

    index = [[column(k, f) for k in range(horizon)] for f, _ in outcomes]
    qs, ps = _matrix_sqrt(q), _matrix_sqrt(design.riccati)
    rows, rhs = [], []
    for (f, prob), cols in zip(outcomes, index, strict=True):
        d = np.zeros((horizon, n))
        d[f:f + len(shot_d)] = shot_d
        free, forced = x0.copy(), np.zeros((n + 1, len(columns)))
        w = math.sqrt(prob)
        for k in range(horizon):
            rows.append(w * qs @ forced)
            rhs.append(-w * qs @ free)
            step = np.zeros(len(columns))
            step[cols[k]] = math.sqrt(r) * w
            rows.append(step.reshape(1, -1))
            rhs.append(np.zeros(1))
            forced = phi @ forced
            forced[:, cols[k]] += gam
            free = phi @ free + e @ d[k]
        rows.append(w * ps @ forced)
        rhs.append(-w * ps @ free)
    v_batch = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]

    d_on = np.zeros((horizon, n))
    d_on[shot:shot + len(shot_d)] = shot_d
    terms = prior_terms(design, d_on, late_share, 2)
    x = x0.copy()
    v_law = np.zeros(shot)
    for k in range(shot):
        v_law[k] = -design.gain @ x - terms[k]
        x = phi @ x + gam * v_law[k]
    shared = v_batch[[index[0][k] for k in range(shot)]]
    np.testing.assert_allclose(v_law, shared, rtol=0, atol=1e-7 * np.abs(v_batch).max())


def test_the_prior_terms_are_the_mean_of_the_delayed_rounds_terms(design):
    """``h`` is linear in the increments and the recursion is time-invariant: a round ``s`` ticks late has
    the on-time terms ``s`` ticks later, so where those are defined (from ``s`` on) the prior's terms are
    the mean of the shifted on-time terms (to round-off of the two summation orders)."""
    rng = np.random.default_rng(6)
    n_t, n, shot, window, share = 200, design.a.shape[0], 60, 20, 0.25
    d = np.zeros((n_t, n))
    d[shot:shot + 15] = rng.standard_normal((15, n)) * 1e-4
    on_time = preview_terms(design, d)
    expected = (1.0 - share) * on_time[window:]
    for s in range(1, window + 1):
        expected += share / window * on_time[window - s:n_t - s]
    got = prior_terms(design, d, share, window)
    np.testing.assert_allclose(got[window:], expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_array_equal(prior_terms(design, d, 0.0, window), on_time)


def test_the_moment_bias_is_the_model_driven_by_a_decaying_moment(res):
    """The biased model from a bias ``m0`` alone against python-control's interconnection of the model with
    a separate exponential generator (``g' = -g/tau``, ``g(0) = m0``) on its moment input: the same outputs
    (both exact matrix exponentials; 1e-9 of the peak for the two discretisations), and the law and the
    observer on the biased model stable."""
    model = D.nominal_model(res.vehicle, res.speed_m_s, 0.2, relaxation=True, roll=True)
    tau, m0 = 2.0, 5e3
    biased = with_moment_bias(model, tau)
    assert list(biased.state_labels)[-1] == BIAS_STATE and biased.ninputs == model.ninputs
    t = np.linspace(0.0, 3.0, 301)
    x0 = np.zeros(biased.nstates)
    x0[-1] = m0
    got = np.asarray(control.initial_response(biased, t, x0).outputs)
    plant = control.ss(model.A, model.B, model.C, model.D, inputs=list(model.input_labels),
                       outputs=list(model.output_labels), name="plant")
    generator = control.ss(-1.0 / tau, np.zeros((1, 1)), 1.0, 0.0, inputs=["unused"], outputs=[MOMENT_INPUT],
                           name="generator")
    others = [u for u in model.input_labels if u != MOMENT_INPUT]
    closed = control.interconnect([plant, generator], inplist=others + ["unused"],
                                  outlist=list(model.output_labels))
    g0 = np.zeros(closed.nstates)
    g0[-1] = m0
    expected = np.asarray(control.initial_response(closed, t, g0).outputs)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
    design = preview_design(biased, PERIOD_S, res.foma.preview, wheel_measured=True, measurement_std=STD)
    assert design.spectral_radius < 1.0
    # the bias splits off the law's closed loop: its poles are the law's without it and the bias's own decay
    # (eigenvalues of a block-triangular matrix; 1e-9, an eigenvalue solver's round-off on 15 states)
    law_only = np.linalg.eigvals(design.closed_loop[np.ix_([*range(model.nstates), -1], [*range(model.nstates), -1])])
    expected_poles = np.append(law_only, np.exp(-PERIOD_S / tau))
    poles = np.linalg.eigvals(design.closed_loop)
    assert poles.shape == expected_poles.shape
    assert np.abs(poles[:, None] - expected_poles[None, :]).min(axis=0).max() < 1e-9
    assert design.law_spectral_radius == pytest.approx(np.abs(law_only).max(), abs=1e-12)
    assert design.law_spectral_radius < 1.0


def test_a_moment_bias_without_noise_leaves_the_compiled_law_as_it_was(res):
    """With no process noise on the bias (the observer never moves it) the compiled law on the biased model
    makes the moves of the law on the model alone, on the same error sequence: the bias is uncontrollable
    and stable, so the Riccati blocks of the other states are the same. Tolerance 1e-8 of the largest move:
    the observer's 1e-14 covariance regularisation still gives the bias a tiny gain (1.5e-10 measured)."""
    model = D.nominal_model(res.vehicle, res.speed_m_s, 0.2, relaxation=True, roll=True)
    weights = res.foma.preview.model_copy(update={"moment_bias_noise_nm": 0.0})
    rng = np.random.default_rng(7)
    n_t = 300
    errors = rng.standard_normal((n_t, D.N_ERRORS)) * STD * 5.0
    moves = []
    for m in (model, with_moment_bias(model, 5.0)):
        des = preview_design(m, PERIOD_S, weights, wheel_measured=True, measurement_std=STD)
        n = des.a.shape[0]
        pn = PreviewNumeric(1, des.a, des.b, des.c, des.observer_gain, des.gain, np.zeros(n_t), np.zeros(n_t),
                            np.zeros((n_t, n)), np.zeros((n_t, n)), -1, 1, 1.0, np.zeros(n_t))
        cn = _controller(pn, n_t)
        xc, scratch, previous, out = np.zeros(n), np.zeros(n), 0.0, []
        for j in range(n_t):
            previous, _ = preview_step(xc, errors[j], j, previous, cn, scratch)
            out.append(previous)
        moves.append(np.array(out))
    np.testing.assert_allclose(moves[1], moves[0], rtol=0, atol=1e-8 * np.abs(moves[0]).max())


def _controller(pn: PreviewNumeric, n_t: int, limit_rad: float = 10.0, arm: int = -1, fired: int = -1,
                confirm: int = 0) -> ControllerNumeric:
    return ControllerNumeric(a=np.zeros((0, 0)), b=np.zeros((0, D.N_ERRORS)), c=np.zeros(0), d=np.zeros(D.N_ERRORS),
                             applied_b=np.zeros(0),
                             feedforward_rad=np.zeros(n_t), withdrawal_rad=np.zeros(n_t), arm_tick=arm,
                             fired_tick=fired, confirm_ticks=confirm, angle_limit_rad=limit_rad,
                             rate_limit_rad_s=limit_rad / PERIOD_S, period_s=PERIOD_S, wheel_error_used=1.0,
                             preview=pn)


def test_the_compiled_law_with_its_observer_on_the_linear_model_is_python_controls_closed_loop(design):
    """The compiled tick (observer + law, limits far away) on the design model against python-control's
    simulation of the closed loop written as one discrete state space: plant z, observer prior, previous
    correction; inputs the preview term and the disturbance increments. Agreement to 1e-9 of the peak
    correction (round-off of two summation orders over 300 ticks)."""
    rng = np.random.default_rng(5)
    n = design.a.shape[0]
    n_t = 300
    d = np.zeros((n_t, n))
    d[50:70] = rng.standard_normal((20, n)) * 1e-4
    terms = preview_terms(design, d)
    pn = PreviewNumeric(1, design.a, design.b, design.c, design.observer_gain, design.gain, np.zeros(n_t), terms,
                        np.zeros((n_t, n)), d, -1, 1, 1.0, terms)
    cn = _controller(pn, n_t)
    z = rng.standard_normal(n) * 1e-3
    xc, scratch = np.zeros(n), np.zeros(n)
    u_loop = np.zeros(n_t)
    previous = 0.0
    z_k = z.copy()
    for j in range(n_t):
        previous, _ = preview_step(xc, design.c @ z_k, j, previous, cn, scratch)
        u_loop[j] = previous
        z_k = design.a @ z_k + design.b * previous + d[j]

    a, b, c, lgain = design.a, design.b.reshape(-1, 1), design.c, design.observer_gain
    kz, ku = design.gain[:n].reshape(1, -1), design.gain[n]
    lc = lgain @ c
    eye = np.eye(n)
    # u = (1 - ku) u_prev - kz (LC z + (I - LC) xhat) - p
    u_row = np.hstack([-kz @ lc, -kz @ (eye - lc), [[1.0 - ku]]])
    u_in = np.hstack([[[-1.0]], np.zeros((1, n))])
    post = np.hstack([lc, eye - lc, np.zeros((n, 1))])  # corrected estimate
    big_a = np.vstack([np.hstack([a, np.zeros((n, n)), np.zeros((n, 1))]) + b @ u_row,
                       a @ post + b @ u_row, u_row])
    big_b = np.vstack([np.hstack([np.zeros((n, 1)), eye]) + b @ u_in, np.hstack([np.zeros((n, 1)), eye]) + b @ u_in,
                       u_in])
    sys = control.ss(big_a, big_b, u_row, u_in, PERIOD_S)
    resp = control.forced_response(sys, timepts=np.arange(n_t) * PERIOD_S, inputs=np.vstack([terms, d.T]),
                                   initial_state=np.concatenate([z, np.zeros(n), [0.0]]))
    u_pc = np.asarray(resp.outputs).ravel()
    np.testing.assert_allclose(u_loop, u_pc, rtol=0, atol=1e-9 * np.abs(u_pc).max())


def test_preview_shift_arms_moves_and_removes_the_first_event():
    pn = no_preview(40)._replace(enabled=1, announce_tick=4, waiting_imminent=1)

    def shifts(arm, fired, confirm, imminent=1):
        cn = _controller(pn._replace(waiting_imminent=imminent), 40, arm=arm, fired=fired, confirm=confirm)
        return [preview_shift(cn, j) for j in range(20)]

    on_time = shifts(10, 10, 3)
    assert on_time[:4] == [(0, 0)] * 4 and on_time[4:] == [(1, 0)] * 16
    early = shifts(10, 8, 3)
    assert early[4:8] == [(1, 0)] * 4 and early[8:] == [(1, -2)] * 12
    late = shifts(10, 12, 3)  # waiting one tick ahead at 10 and 11, then at the fired tick
    assert late[10:12] == [(1, 1), (1, 2)] and late[12:] == [(1, 2)] * 8
    assert shifts(10, 12, 3, imminent=0)[10:12] == [(0, 0), (0, 0)]
    misfire = shifts(10, -1, 3)
    assert misfire[10:13] == [(1, 1), (1, 2), (1, 3)] and misfire[13:] == [(0, 0)] * 7
    hang = shifts(10, 15, 3)  # after the window: removed, also once it fires
    assert hang[13:] == [(0, 0)] * 7


def test_the_law_reads_the_prior_terms_until_the_announced_tick_or_the_fired_signal():
    """A law without states (its move is minus the preview term): before the announced tick and with nothing
    fired, the prior's terms; after the fired signal the on-time terms from the fired tick (an early round's
    past the schedule's end: none); a late round waiting withdrawn, none."""
    n_t, arm = 30, 12
    terms, prior = np.arange(1.0, n_t + 1.0), -np.arange(1.0, n_t + 1.0)
    pn = no_preview(n_t)._replace(enabled=1, announce_tick=2, waiting_imminent=0, term_first=terms,
                                  term_first_prior=prior)

    def moves(fired):
        cn = _controller(pn, n_t, limit_rad=1e3, arm=arm, fired=fired, confirm=5)
        return [preview_step(np.zeros(0), np.zeros(D.N_ERRORS), j, 0.0, cn, np.zeros(0))[1] for j in range(n_t)]

    before = [0.0] * 2 + [-prior[j] for j in range(2, arm)]
    assert moves(arm) == before + [-terms[j] for j in range(arm, n_t)]
    assert moves(arm + 3) == before + [0.0] * 3 + [-terms[j - 3] for j in range(arm + 3, n_t)]
    assert moves(arm - 4) == before[:arm - 4] + [-terms[j + 4] if j + 4 < n_t else 0.0 for j in range(arm - 4, n_t)]


def test_the_identified_loaded_actuator_reproduces_the_sil_loop(res):
    """Order 3 fitted to 0.5/1.5/2.5 deg steps and rate-limited ramps and a moment step: each fitted
    response within 10 % of its amplitude RMS (the 2.5 deg step saturates the drive's voltage, which a
    linear model cannot follow: 6.6 % measured), and a response it was not fitted to (a 2 deg ramp at
    the rate limit, python-control's simulation of the model) within the same bound."""
    model = loaded_actuator(res, {})
    assert model.order == res.foma.actuator_model.loaded_model_order
    k_al = aligning_stiffness(res)
    for kind, amplitude, rms in model.experiments:
        scale = amplitude if kind != "moment" else amplitude / k_al
        assert rms <= 0.10 * scale, (kind, amplitude, rms)
    assert 0.9 < model.command_dc_gain < 1.1
    n = int(round(model.window_s / model.sample_time_s))
    (_, amp, cmd, moment), = [ex for ex in identification_inputs((math.radians(2.0),), res.foma.limits.rate_rad_s,
                                                                 0.0, n, model.sample_time_s) if ex[0] == "ramp"]
    plant, cascade = res.plant.numeric(), res.cascade.numeric(res.plant)
    sil = loaded_response(cmd, moment, k_al, plant, cascade, SP.neutral_state(plant),
                          res.scenario.actuator.substeps * res.cascade_ticks)[0]
    linear = simulate_loaded_actuator(model, cmd, moment)
    assert np.sqrt(np.mean((sil - linear) ** 2)) <= 0.10 * amp


def test_the_loaded_design_model_closes_the_moment_input_on_the_vehicle(res):
    """Without relaxation the vehicle's aligning moment is ``-K_al delta + C_m x``: the actuator block of
    the coupled model is the identified one (the spring is already inside it), in wheel-first
    coordinates with the same poles."""
    act = loaded_actuator(res, {})
    model = D.loaded_nominal_model(res.vehicle, res.speed_m_s, act, "aligning_moment_nm", relaxation=False, roll=False)
    n_act = act.order
    block = np.asarray(model.A)[-n_act:, -n_act:]
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(block)), np.sort_complex(np.linalg.eigvals(act.a)),
                               rtol=1e-9)
    # the wheel angle is the first actuator state and the command's DC gain is the model's
    wheel = list(model.state_labels).index("actuator_angle_rad")
    static = np.linalg.solve(block, np.asarray(model.B)[-n_act:, 0])
    assert abs(-static[wheel - (model.nstates - n_act)] - act.command_dc_gain) < 1e-9


def _flagship(variant: str = "foma_mpc", overrides: dict | None = None, **event):
    from scenarios.apps.run import run_resolved

    sc, path = load_scenario(FLAGSHIP)
    ev = sc.firing.events[0].model_copy(update=event)
    update = {"firing": sc.firing.model_copy(update={"events": [ev]}), "variants": ["driver_only", variant]}
    if overrides:
        update["controllers"] = sc.controllers.model_copy(update={"overrides": {**sc.controllers.overrides,
                                                                                  **overrides}})
    run = run_resolved(resolve(sc.model_copy(update=update), path)).by_name()
    return {name: v.metrics["peak_heading_dev_rad"] for name, v in run.items()}


@pytest.fixture(scope="module")
def mpc_on_time():
    return _flagship()


def _reduction(run) -> float:
    return 1.0 - run["foma_mpc"] / run["driver_only"]


def test_foma_mpc_on_time_early_late_and_misfire(mpc_on_time):
    """Flagship, default weights (measured: on time 90.3 %, 50 ms early 89.7 %, 50 ms late 78.7 %,
    misfire 73 % of the shot's driver-only heading). Bounds: on time 88 % (the target 90 % less a
    margin for the platform's round-off), early within the 5-point target, late within 15 points
    (the round meets a plan that unwound for 50 ms from the rate limit), a misfire below
    80 % of the shot's effect (the pre-shot turn stays: the misfire weight trades it)."""
    on_time = _reduction(mpc_on_time)
    assert on_time >= 0.88
    assert _reduction(_flagship(fire_offset_s=-0.05)) >= on_time - 0.05
    assert _reduction(_flagship(fire_offset_s=0.05)) >= on_time - 0.15
    assert _flagship(misfire=True)["foma_mpc"] <= 0.80 * mpc_on_time["driver_only"]


def test_the_misfire_weight_hedges_the_unconfirmed_preview(mpc_on_time):
    """Misfire weight 1, waiting withdrawn (measured: on time 85.8 %, late 85.2 %, misfire 24.8 %): the
    misfire costs at most 30 % of the shot's effect and the late round at most 5 points."""
    hedged = {"preview.misfire_weight": 1.0, "preview.waiting": "withdrawn",
              "preview.heading_scale_rad": 0.002, "preview.correction_step_scale_rad": 0.002}
    on_time = _reduction(_flagship(overrides=hedged))
    assert _flagship(overrides=hedged, misfire=True)["foma_mpc"] <= 0.30 * mpc_on_time["driver_only"]
    assert _reduction(_flagship(overrides=hedged, fire_offset_s=0.05)) >= on_time - 0.05
