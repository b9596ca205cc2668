"""Plant and rig parameters fitted to rig logs (``foma identify``): output-error least squares.

The model (:func:`steering.measured.simulate_log`, the compiled tracking loop that ``foma validate
--measured`` runs) is simulated on each log's input and its wheel angle, and where the log has them
column angle, motor current and voltage, are compared with the log's. Residuals are divided by each
channel's scale (its residual RMS, re-estimated once at the optimum: maximum likelihood with an unknown
noise level per channel). An encoder channel of a rig is compared with the model's angle minus half a
count (the mean of the floor reading's error).

The continuous parameters are fitted in z = ln(value / start) with ``scipy.optimize.least_squares``
from several starts (the preset's values and seeded draws); its Jacobian is a forward difference of
:data:`DIFF_STEP` in z, wider than the small-scale roughness of a friction rig's response (stick-slip
and encoder counts make the response jump at parameter changes of 1 %, which a fine difference would
read as slope). The actuation dead time is whole controller ticks in the simulation: it is profiled
(every tick refitted, warm-started) and its interval is the ticks whose residual stays within the
F-test bound of the best.

Confidence intervals (95 %) come from the Jacobian at the optimum (central differences): a sandwich
covariance with the residuals' autocorrelation (Newey-West, Bartlett weights), because encoder and
stick-slip residuals are correlated over many samples and the plain ``s^2 (J^T J)^-1`` would be too
narrow. A parameter is **not identifiable** from the logs when its relative half-width exceeds
:data:`MAX_RELATIVE_CI`, its correlation with another exceeds :data:`MAX_CORRELATION` in magnitude, it
lies in a direction of the scaled Jacobian whose singular value is below :data:`MIN_SINGULAR_RATIO` of
the largest, or it ends at a bound; such parameters are refitted fixed at the preset's value and
reported with their interval only, never as a fitted value.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from scenarios.core.parameters import ParameterError
from steering.experiments import ModeSetup
from steering.measured import measured_metrics, simulate_log
from steering.parameters import STEERING_RANGES, SteeringParams

DEAD_TIME = "actuation_dead_time_s"
#: parameters that ``foma identify`` can fit: (lower, upper bound, why) in SI; each inside STEERING_RANGES
FREE_PARAMETERS: dict[str, tuple[float, float, str]] = {
    "link_coulomb_friction_n": (50.0, 2.0e4, "a rig's Pitman-arm link friction, 0.4-180 N m at the column "
                                "(G = 112 rad/m); the paper's rig reading is 1700 N"),
    "link_static_friction_n": (10.0, 2.0e4, "break-away excess over Coulomb, up to the same range"),
    "linkage_stiffness_nm_per_rad": (1.0e3, 2.0e5, "K_SL of a steering linkage: 15.5 kN m/rad (paper) to the "
                                     "sized 8x8's stiffer linkages"),
    "wheel_coulomb_friction_nm": (0.1, 500.0, "kingpin friction, 8 N m assumed for one unladen heavy wheel"),
    "wheel_damping_nm_s_per_rad": (5.0, 5.0e3, "kingpin and scrub damping, 150 N m s/rad assumed"),
    "backlash_rad": (1.0e-4, 0.05, "half gap of the motor gear, 0.01 rad on the paper's rig reading"),
    "column_coulomb_friction_nm": (0.01, 50.0, "column bearing and seal friction, 0.3 N m assumed"),
    DEAD_TIME: (0.0, 0.06, "actuation dead time of a DAQ, amplifier and scheduler chain: 1-20 ms on the "
                "bundled rigs, 60 ms three times the paper rig's"),
}
#: default free set on a rig: its link friction, the linkage stiffness and the actuation dead time
DEFAULT_FREE_RIG = ("link_coulomb_friction_n", "linkage_stiffness_nm_per_rad", DEAD_TIME)
#: default free set on the model alone (no rig preset): kingpin friction, linkage stiffness, wheel damping
DEFAULT_FREE_PLANT = ("wheel_coulomb_friction_nm", "linkage_stiffness_nm_per_rad", "wheel_damping_nm_s_per_rad")
#: channels fitted when the log has them. A log's motor current and voltage are read but not fitted: the
#: ECU's voltage jumps with every encoder count, so on the paper rig (example log, README) fitting them
#: moved the linkage stiffness 28 % off the truth, the angles alone 1 %
CHANNELS = ("wheel_angle_rad", "column_angle_rad")
#: forward-difference step of the fit's Jacobian in z = ln(value/start): 3 % of the value, above the 1 %
#: scale on which stick-slip and encoder counts make a friction rig's response rough
DIFF_STEP = 0.03
MAX_RELATIVE_CI = 0.5
MAX_CORRELATION = 0.95
MIN_SINGULAR_RATIO = 1.0e-3
CONFIDENCE = 0.95
#: fit iterations (residual evaluations) per start and per profiled dead-time tick
MAX_EVALUATIONS_START = 40
MAX_EVALUATIONS_PROFILE = 12
#: residual autocorrelation below which the Newey-West window ends (and the window at most a fifth of a log)
AUTOCORRELATION_CUTOFF = 0.05

Step = Callable[[str], AbstractContextManager[None]]


def _no_step(name: str) -> AbstractContextManager[None]:
    return nullcontext()


def parameter_bounds(name: str) -> tuple[float, float]:
    """Fit bounds of ``name``: :data:`FREE_PARAMETERS`'s range within the plant's plausibility range."""
    low, high, _ = FREE_PARAMETERS[name]
    if name in STEERING_RANGES:
        low, high = max(low, STEERING_RANGES[name][0]), min(high, STEERING_RANGES[name][1])
    return low, high


def check_free(names: Sequence[str], rig: bool) -> tuple[str, ...]:
    """The free set (``--free``), checked; the default when empty."""
    if not names:
        return DEFAULT_FREE_RIG if rig else DEFAULT_FREE_PLANT
    for name in names:
        if name not in FREE_PARAMETERS:
            raise ParameterError(f"--free: {name!r} is not an identifiable parameter (expected one of "
                                 f"{', '.join(FREE_PARAMETERS)})")
        if name == DEAD_TIME and not rig:
            raise ParameterError(f"--free: {DEAD_TIME} needs --rig-preset (the model alone has no dead time)")
    if len(set(names)) != len(names):
        raise ParameterError("--free: a parameter is named twice")
    return tuple(names)


def current_value(setup: ModeSetup, name: str) -> float:
    """The value of ``name`` in ``setup`` (the dead time from its sensors' ticks)."""
    if name == DEAD_TIME:
        return setup.sensors.dead_ticks * setup.control.sample_time_s
    return float(getattr(setup.plant, name))


def with_values(setup: ModeSetup, values: dict[str, float]) -> ModeSetup:
    """``setup`` with parameter values replaced (the dead time rounded to whole controller ticks)."""
    plant_values = {k: float(v) for k, v in values.items() if k != DEAD_TIME}
    plant = setup.plant.model_copy(update=plant_values) if plant_values else setup.plant
    sensors = setup.sensors
    if DEAD_TIME in values:
        sensors = sensors._replace(dead_ticks=int(round(values[DEAD_TIME] / setup.control.sample_time_s)))
    return ModeSetup(plant, setup.control, setup.compensate, sensors)


def encoder_offsets(setup: ModeSetup) -> dict[str, float]:
    """Mean error of a floor encoder reading per angle channel: half a count (0 for exact sensors)."""
    s = setup.sensors
    return {"wheel_angle_rad": math.pi / s.wheel_counts_per_rev if s.wheel_counts_per_rev > 0 else 0.0,
            "column_angle_rad": math.pi / s.column_counts_per_rev if s.column_counts_per_rev > 0 else 0.0}


@dataclass
class Problem:
    """Logs, the preset set-up, the continuous free parameters and the channel scales of one fit."""

    logs: list[dict]
    base: ModeSetup
    free: tuple[str, ...]
    scales: list[dict[str, float]] = field(default_factory=list)
    evaluations: int = 0

    def channels(self, log: dict) -> list[str]:
        closed = log["input_kind"] != "steering_wheel_angle"
        return [c for c in CHANNELS if c in log and (closed or c in ("wheel_angle_rad", "column_angle_rad"))]

    def n_residuals(self) -> int:
        return sum(len(self.channels(log)) * log["time_s"].size for log in self.logs)

    def values(self, z: np.ndarray, start: dict[str, float]) -> dict[str, float]:
        return {name: start[name] * math.exp(float(zi)) for name, zi in zip(self.free, z, strict=True)}

    def channel_errors(self, setup: ModeSetup) -> list[dict[str, np.ndarray]]:
        """Model minus measurement per log and channel (SI)."""
        self.evaluations += len(self.logs)
        offsets = encoder_offsets(self.base)
        out = []
        for log in self.logs:
            model = simulate_log(log, setup)
            out.append({c: model[c] - offsets.get(c, 0.0) - log[c] for c in self.channels(log)})
        return out

    def residual(self, setup: ModeSetup) -> np.ndarray:
        errors = self.channel_errors(setup)
        return np.concatenate([e[c] / s[c] for e, s in zip(errors, self.scales, strict=True) for c in e])

    def set_scales(self, setup: ModeSetup) -> None:
        """Channel scales: the residual RMS of each channel at ``setup``, floored at a resolution."""
        floors = {"wheel_angle_rad": 1e-6, "column_angle_rad": 1e-6}
        self.scales = [{c: max(float(np.sqrt(np.mean(v**2))), floors[c]) for c, v in e.items()}
                       for e in self.channel_errors(setup)]


def _fit(problem: Problem, setup: ModeSetup, start: dict[str, float], z0: np.ndarray, max_nfev: int):
    """least_squares over z for the continuous free parameters at ``setup``'s dead time."""
    bounds = np.array([[math.log(parameter_bounds(n)[0] / start[n]), math.log(parameter_bounds(n)[1] / start[n])]
                       for n in problem.free])

    def fun(z):
        return problem.residual(with_values(setup, problem.values(z, start)))

    def jac(z):
        r0 = fun(z)
        cols = []
        for i in range(z.size):
            zi = z.copy()
            step = DIFF_STEP if zi[i] + DIFF_STEP <= bounds[i, 1] else -DIFF_STEP
            zi[i] += step
            cols.append((fun(zi) - r0) / step)
        return np.column_stack(cols)

    z0 = np.clip(z0, bounds[:, 0] + 1e-9, bounds[:, 1] - 1e-9)
    return least_squares(fun, z0, jac=jac, bounds=(bounds[:, 0], bounds[:, 1]), x_scale=1.0, max_nfev=max_nfev,
                         xtol=1e-3, ftol=1e-4, gtol=1e-6)


def start_points(problem: Problem, n_starts: int, seed: int) -> list[np.ndarray]:
    """The preset's values (z = 0) and ``n_starts - 1`` seeded draws, log-uniform within a factor 2 (in bounds)."""
    rng = np.random.default_rng(seed)
    points = [np.zeros(len(problem.free))]
    for _ in range(n_starts - 1):
        points.append(rng.uniform(-math.log(2.0), math.log(2.0), len(problem.free)))
    return points


def newey_west(jacobians: list[np.ndarray], residuals: list[np.ndarray], n_channels: list[int]) -> tuple:
    """Sandwich covariance of z: (J^T J)^-1 Omega (J^T J)^-1, Omega with Bartlett weights over the lags.

    Per log, the rows are channel-major (channel c, sample t); the scores g_t = sum_c J_ct r_ct are
    summed over channels at each instant. Returns (covariance, largest window in samples).
    """
    p = jacobians[0].shape[1]
    bread = sum(j.T @ j for j in jacobians)
    omega = np.zeros((p, p))
    window = 0
    for jac, res, k in zip(jacobians, residuals, n_channels, strict=True):
        n = res.size // k
        r = res.reshape(k, n)
        scores = (jac.reshape(k, n, p) * r[:, :, None]).sum(axis=0)
        lags = _window(r)
        window = max(window, lags)
        omega += scores.T @ scores
        for lag in range(1, lags + 1):
            gamma = scores[lag:].T @ scores[:-lag]
            omega += (1.0 - lag / (lags + 1.0)) * (gamma + gamma.T)
    inv = np.linalg.pinv(bread)
    return inv @ omega @ inv, window


def _window(r: np.ndarray) -> int:
    """Newey-West window: first lag where the channels' mean residual autocorrelation falls below the cutoff."""
    n = r.shape[1]
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.rfft(r - r.mean(axis=1, keepdims=True), size, axis=1)
    acf = np.fft.irfft(np.abs(spectrum) ** 2, size, axis=1)[:, :n]
    acf = (acf / np.maximum(acf[:, :1], 1e-300)).mean(axis=0)
    below = np.flatnonzero(acf < AUTOCORRELATION_CUTOFF)
    return int(min(below[0] if below.size else n, n // 5))


def _correlated_inflation(residuals: list[np.ndarray], n_channels: list[int]) -> float:
    """Variance inflation of a sum of the residuals by their autocorrelation (Bartlett-weighted, >= 1)."""
    num = den = 0.0
    for res, k in zip(residuals, n_channels, strict=True):
        r = res.reshape(k, -1)
        lags = _window(r)
        total = float(np.sum(r * r))
        acc = total
        for lag in range(1, lags + 1):
            acc += 2.0 * (1.0 - lag / (lags + 1.0)) * float(np.sum(r[:, lag:] * r[:, :-lag]))
        num += acc
        den += total
    return max(num / den, 1.0) if den > 0 else 1.0


@dataclass
class Fit:
    """One least-squares optimum: continuous values, dead time, cost (half the squared residual sum)."""

    values: dict[str, float]
    cost: float
    z: np.ndarray


def _fit_starts(problem: Problem, setup: ModeSetup, start: dict[str, float], n_starts: int, seed: int,
                step: Step) -> Fit:
    """The best of the fits from :func:`start_points`; then the channel scales re-estimated there and refitted."""
    best = None
    for i, z0 in enumerate(start_points(problem, n_starts, seed)):
        with step(f"fit from start {i + 1}/{n_starts}"):
            res = _fit(problem, setup, start, z0, MAX_EVALUATIONS_START)
        if best is None or res.cost < best.cost:
            best = res
    problem.set_scales(with_values(setup, problem.values(best.x, start)))
    res = _fit(problem, setup, start, best.x, MAX_EVALUATIONS_PROFILE)
    return Fit(problem.values(res.x, start), float(res.cost), res.x)


def _cost(problem: Problem, setup: ModeSetup) -> float:
    return 0.5 * float(np.sum(problem.residual(setup) ** 2))


def _scan_dead_time(problem: Problem, base: ModeSetup, start: dict[str, float], tick_range: tuple[int, int],
                    step: Step) -> int:
    """The dead-time tick of least cost over the range (every other tick) at the start values."""
    dt = base.control.sample_time_s
    stride = max(1, (tick_range[1] - tick_range[0]) // 30)
    with step("dead-time scan"):
        costs = {k: _cost(problem, with_values(base, {**start, DEAD_TIME: k * dt}))
                 for k in range(tick_range[0], tick_range[1] + 1, stride)}
    return min(costs, key=costs.get)


def _profile_dead_time(problem: Problem, base: ModeSetup, start: dict[str, float], fit: Fit, ticks: int,
                       tick_range: tuple[int, int], inflation: float, step: Step) -> tuple[dict[int, Fit], int, float]:
    """Refit at neighbouring dead-time ticks (warm-started) down to a local minimum of the profile, then on
    both sides until the cost leaves the F-test bound. Returns (fit per tick, best tick, cost bound)."""
    dt = base.control.sample_time_s
    profile = {ticks: fit}

    def refit(k: int) -> Fit:
        setup = with_values(base, {DEAD_TIME: k * dt})
        if not problem.free:
            return Fit({}, _cost(problem, setup), np.zeros(0))
        nearest = min(profile, key=lambda j: abs(j - k))
        res = _fit(problem, setup, start, profile[nearest].z, MAX_EVALUATIONS_PROFILE)
        return Fit(problem.values(res.x, start), float(res.cost), res.x)

    with step("dead-time profile"):
        best, moved = ticks, True
        while moved:
            moved = False
            for k in (best - 1, best + 1):
                if tick_range[0] <= k <= tick_range[1] and k not in profile:
                    profile[k] = refit(k)
                if k in profile and profile[k].cost < profile[best].cost:
                    best, moved = k, True
        bound = profile_bound(profile[best].cost, problem.n_residuals(), len(problem.free) + 1, inflation)
        for direction in (-1, 1):
            k = best
            while tick_range[0] <= k + direction <= tick_range[1]:
                k += direction
                if k not in profile:
                    profile[k] = refit(k)
                if profile[k].cost > bound:
                    break
    return profile, best, bound


def profile_bound(cost: float, n_residuals: int, n_parameters: int, inflation: float) -> float:
    """Cost up to which a profiled value stays in the interval: cost (1 + F(1, n - p) / (n - p)), n the
    residual count divided by the autocorrelation's variance inflation (the effective sample count)."""
    n_eff = max(n_residuals / inflation, n_parameters + 2.0)
    return cost * (1.0 + stats.f.ppf(CONFIDENCE, 1, n_eff - n_parameters) / (n_eff - n_parameters))


def _jacobian(problem: Problem, setup: ModeSetup, start: dict[str, float], z: np.ndarray) -> list[np.ndarray]:
    """Central-difference Jacobian of the residuals in z at ``z`` (step :data:`DIFF_STEP`), split per log."""
    sizes = [len(problem.channels(log)) * log["time_s"].size for log in problem.logs]
    cols = []
    for i in range(z.size):
        up, down = z.copy(), z.copy()
        up[i] += DIFF_STEP
        down[i] -= DIFF_STEP
        r_up = problem.residual(with_values(setup, problem.values(up, start)))
        r_down = problem.residual(with_values(setup, problem.values(down, start)))
        cols.append((r_up - r_down) / (2.0 * DIFF_STEP))
    jac = np.column_stack(cols) if cols else np.zeros((sum(sizes), 0))
    return np.split(jac, np.cumsum(sizes)[:-1])


def _continuous_estimates(problem: Problem, setup: ModeSetup, start: dict[str, float], fit: Fit,
                          step: Step) -> tuple[dict[str, dict], list[list[float]], list[float], float]:
    """Estimates with intervals, correlation matrix, normalised singular values, variance inflation."""
    names = problem.free
    residuals = np.split(problem.residual(with_values(setup, fit.values)),
                         np.cumsum([len(problem.channels(g)) * g["time_s"].size for g in problem.logs])[:-1])
    n_channels = [len(problem.channels(log)) for log in problem.logs]
    inflation = _correlated_inflation(residuals, n_channels)
    if not names:
        return {}, [], [], inflation
    with step("confidence intervals"):
        jacobians = _jacobian(problem, setup, start, fit.z)
    cov, window = newey_west(jacobians, residuals, n_channels)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    corr = cov / np.maximum(np.outer(sd, sd), 1e-300)
    jac = np.vstack(jacobians)
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    ratio = sv / sv[0] if sv[0] > 0 else np.zeros_like(sv)
    z_crit = stats.norm.ppf(0.5 + CONFIDENCE / 2.0)
    out = {}
    for i, name in enumerate(names):
        value = fit.values[name]
        low, high = value * math.exp(-z_crit * sd[i]), value * math.exp(z_crit * sd[i])
        rel = (high - low) / (2.0 * value)
        reasons = []
        if rel > MAX_RELATIVE_CI:
            reasons.append(f"95 % interval +-{100 * rel:.0f} % of the value (over {100 * MAX_RELATIVE_CI:.0f} %)")
        for j, other in enumerate(names):
            if j != i and abs(corr[i, j]) > MAX_CORRELATION:
                reasons.append(f"correlation {corr[i, j]:+.3f} with {other}")
        weak = [k for k in range(len(ratio)) if ratio[k] < MIN_SINGULAR_RATIO and abs(vt[k, i]) > 0.5]
        if weak:
            reasons.append(f"in the Jacobian's direction of singular value {ratio[weak[0]]:.1e} of the largest")
        lo_b, hi_b = parameter_bounds(name)
        if value <= lo_b * 1.001 or value >= hi_b * 0.999:
            reasons.append(f"at its bound [{lo_b:g}, {hi_b:g}]")
        out[name] = {"value": value, "ci_low": low, "ci_high": high, "relative_half_width": rel,
                     "identifiable": not reasons, "reasons": reasons, "start": start[name],
                     "bounds": [lo_b, hi_b], "newey_west_window_samples": window}
    return out, corr.tolist(), ratio.tolist(), inflation


def _dead_time_estimate(profile: dict[int, Fit], best: int, bound: float, tick_range: tuple[int, int],
                        dt: float, preset_value: float) -> dict:
    inside = [k for k in profile if profile[k].cost <= bound]
    low, high = min(inside), max(inside)
    value = best * dt
    rel = (high - low) * dt / (2.0 * value) if value > 0 else (0.0 if high == low else math.inf)
    reasons = []
    if rel > MAX_RELATIVE_CI:
        reasons.append(f"95 % interval +-{100 * rel:.0f} % of the value (over {100 * MAX_RELATIVE_CI:.0f} %)")
    if (low == tick_range[0] and tick_range[0] > 0) or high == tick_range[1]:
        reasons.append(f"interval reaches the bound [{tick_range[0] * dt:g}, {tick_range[1] * dt:g}] s")
    return {"value": value, "ci_low": low * dt, "ci_high": high * dt, "relative_half_width": rel,
            "identifiable": not reasons, "reasons": reasons, "start": preset_value,
            "bounds": list(parameter_bounds(DEAD_TIME)), "resolution_s": dt,
            "profile_cost": {str(k * dt): profile[k].cost for k in sorted(profile)}, "profile_bound": bound}


def _identify_once(logs: list[dict], base: ModeSetup, free: tuple[str, ...], n_starts: int, seed: int,
                   step: Step) -> dict:
    continuous = tuple(n for n in free if n != DEAD_TIME)
    start = {n: min(max(current_value(base, n), parameter_bounds(n)[0]), parameter_bounds(n)[1]) for n in continuous}
    problem = Problem(logs, base, continuous)
    problem.set_scales(with_values(base, start))
    dt = base.control.sample_time_s
    setup = base
    tick_range = (0, 0)
    if DEAD_TIME in free:
        lo, hi = parameter_bounds(DEAD_TIME)
        tick_range = (int(math.ceil(lo / dt - 1e-9)), int(math.floor(hi / dt + 1e-9)))
        setup = with_values(base, {DEAD_TIME: _scan_dead_time(problem, base, start, tick_range, step) * dt})
    if continuous:
        fit = _fit_starts(problem, setup, start, n_starts, seed, step)
    else:
        fit = Fit({}, _cost(problem, setup), np.zeros(0))
    estimates, corr, singular, inflation = _continuous_estimates(problem, setup, start, fit, step)
    if DEAD_TIME in free:
        ticks = setup.sensors.dead_ticks
        profile, best, bound = _profile_dead_time(problem, base, start, fit, ticks, tick_range, inflation, step)
        if best != ticks:  # the intervals belong to the best tick
            setup, fit = with_values(base, {DEAD_TIME: best * dt}), profile[best]
            estimates, corr, singular, inflation = _continuous_estimates(problem, setup, start, fit, step)
        estimates[DEAD_TIME] = _dead_time_estimate(profile, best, bound, tick_range, dt, current_value(base, DEAD_TIME))
    return {"estimates": estimates, "correlation": {"parameters": list(continuous), "matrix": corr},
            "singular_value_ratios": singular, "variance_inflation": inflation,
            "setup": with_values(setup, fit.values), "scales": problem.scales, "cost": fit.cost,
            "evaluations": problem.evaluations, "n_residuals": problem.n_residuals()}


def identify(logs: list[dict], base: ModeSetup, free: Sequence[str], n_starts: int = 3, seed: int = 0,
             step: Step = _no_step) -> dict:
    """Fit ``free`` to ``logs`` (from :func:`steering.measured.read_measured_csv`) on the model ``base``.

    Parameters found not identifiable are fixed at ``base``'s value and the rest refitted (once); the
    result holds every parameter's estimate (``identifiable`` false: the interval only, ``value`` None),
    the correlations and singular values of the final fit, the Table 2 metrics of each log before and
    after, and ``setup`` (the identified :class:`~steering.experiments.ModeSetup`).
    """
    t0 = time.perf_counter()
    free = tuple(free)
    result = _identify_once(logs, base, free, n_starts, seed, step)
    evaluations = result["evaluations"]
    dropped = {n: e for n, e in result["estimates"].items() if not e["identifiable"]}
    if dropped and len(dropped) < len(free):
        result = _identify_once(logs, base, tuple(n for n in free if n not in dropped), n_starts, seed, step)
        evaluations += result["evaluations"]
    for name, est in dropped.items():
        result["estimates"][name] = {**est, "value": None, "first_pass_value": est["value"],
                                     "kept": current_value(base, name)}
    if len(dropped) == len(free):
        result["setup"] = base
    with step("Table 2 metrics before and after"):
        result["metrics"] = [{"before": measured_metrics(log, simulate_log(log, base)["wheel_angle_rad"]),
                              "after": measured_metrics(log, simulate_log(log, result["setup"])["wheel_angle_rad"])}
                             for log in logs]
    result["fit_rms"] = [dict(s) for s in result["scales"]]
    result["evaluations"] = evaluations
    result["wall_time_s"] = time.perf_counter() - t0
    result["free"] = list(free)
    return result


def identified_values(result: dict) -> dict[str, float]:
    """The fitted values of the identifiable parameters."""
    return {n: e["value"] for n, e in result["estimates"].items() if e["value"] is not None}


def plant_field(name: str) -> bool:
    """True when ``name`` is a plant parameter (the dead time belongs to the rig's imperfections)."""
    return name in SteeringParams.model_fields
