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
read as slope). The actuation dead time is whole controller ticks in the simulation. When every log is
closed loop with column angle and voltage on the controller ticks, it is read from the voltage with the
cascade replayed on the logged readings (:mod:`steering.dead_time`: no plant in the loop, exact to the tick
on the example logs) and held there while the rest is fitted; otherwise it is scanned over its range, at
the start values and again at the fitted ones (then refitted), and joins the response surface below.

Estimates and 95 % intervals come from a **response surface** around that optimum: rounds of seeded
Latin-hypercube points (continuous z and dead-time ticks), a least-squares quadratic of the cost through
them, re-centred on its minimum and narrowed. The estimate is the quadratic's minimum (the rough
optimum's smoothed version); its covariance is the sum of the minimum's from the quadratic's coefficient
covariance (delta method), the roughness tolerance (the costs' scatter sigma_r about the quadratic: every
point whose smooth cost is within 1.96 sqrt(2) sigma_r of the minimum is as good, (2 Delta / 1.96^2) H^-1)
and the measurement noise's s^2 kappa H^-1, where H is the quadratic's Hessian (the Gauss-Newton J^T J
of the Jacobian) and kappa the residuals' autocorrelation inflation (Bartlett weights up to the lag where it falls below
:data:`AUTOCORRELATION_CUTOFF`: encoder residuals are correlated over many samples). A parameter is
**not identifiable** from the logs when its relative half-width exceeds :data:`MAX_RELATIVE_CI`, or
:data:`MAX_RELATIVE_CI_CORRELATED` while its correlation with another exceeds :data:`MAX_CORRELATION` in
magnitude (such pairs are listed as hardly told apart either way), it lies in a direction of H whose
singular value is below :data:`MIN_SINGULAR_RATIO` of the largest, the surface is not convex, or it ends
at a bound; such parameters are refitted fixed at the preset's value and reported with their interval
only, never as a fitted value.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from scenarios.core.parameters import ParameterError
from steering.dead_time import estimate_dead_time, replayable
from steering.experiments import ModeSetup, Step, no_step
from steering.measured import measured_metrics, simulate_log
from steering.parameters import STEERING_RANGES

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
#: channels of the output-error fit when the log has them. A log's motor current and voltage are not in it:
#: the ECU's voltage jumps with every encoder count, so on the paper rig (example log, README) fitting them
#: moved the linkage stiffness 28 % off the truth, the angles alone 1 %. The voltage gives the dead time
#: instead (:func:`dead_time_from_voltage`); the current is read and left unused
CHANNELS = ("wheel_angle_rad", "column_angle_rad")
#: forward-difference step of the fit's Jacobian in z = ln(value/start): 3 % of the value, above the 1 %
#: scale on which stick-slip and encoder counts make a friction rig's response rough
DIFF_STEP = 0.03
MAX_RELATIVE_CI = 0.5
MAX_CORRELATION = 0.95
#: a parameter correlated beyond MAX_CORRELATION is not identifiable when its interval is also wider than
#: this: the marginal interval already holds the correlation, and in a seeded trial (studies/identify_coverage.py,
#: seed 3) friction and stiffness correlated at 0.985 had +-1.7 % and +-1 % intervals that held the truth
MAX_RELATIVE_CI_CORRELATED = 0.1
MIN_SINGULAR_RATIO = 1.0e-3
CONFIDENCE = 0.95
#: fit iterations (residual evaluations) per start and per refit
MAX_EVALUATIONS_START = 40
MAX_EVALUATIONS_REFIT = 12
#: dead-time scans after the continuous fit (each at the fitted values, then a refit at its best tick)
DEAD_TIME_RESCANS = 2
#: response surface (the intervals): points per round, rounds, first half-widths (z: +-15 % of the value;
#: dead time: 3 ticks or a quarter of it), smallest half-widths (the roughness scale of :data:`DIFF_STEP`,
#: 2 ticks), and the next box in standard deviations of the minimum
SURFACE_POINTS = 30
SURFACE_ROUNDS = 3
SURFACE_HALF_WIDTH_Z = 0.15
SURFACE_HALF_WIDTH_TICKS = 4
MIN_HALF_WIDTH_Z = 0.05
MIN_HALF_WIDTH_TICKS = 3
SURFACE_WIDTH_SD = 3.0
#: residual autocorrelation below which the Newey-West window ends (and the window at most a fifth of a log)
AUTOCORRELATION_CUTOFF = 0.05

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
        return [c for c in CHANNELS if c in log]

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


def _window(r: np.ndarray) -> int:
    """Newey-West window: first lag where the channels' mean residual autocorrelation falls below the cutoff."""
    n = r.shape[1]
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.rfft(r - r.mean(axis=1, keepdims=True), size, axis=1)
    acf = np.fft.irfft(np.abs(spectrum) ** 2, size, axis=1)[:, :n]
    acf = (acf / np.maximum(acf[:, :1], 1e-300)).mean(axis=0)
    below = np.flatnonzero(acf < AUTOCORRELATION_CUTOFF)
    return int(min(below[0] if below.size else n, n // 5))


def correlated_inflation(residuals: list[np.ndarray], n_channels: list[int]) -> float:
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
    res = _fit(problem, setup, start, best.x, MAX_EVALUATIONS_REFIT)
    return Fit(problem.values(res.x, start), float(res.cost), res.x)


def _cost(problem: Problem, setup: ModeSetup) -> float:
    return 0.5 * float(np.sum(problem.residual(setup) ** 2))


def _scan_dead_time(problem: Problem, base: ModeSetup, start: dict[str, float], tick_range: tuple[int, int],
                    step: Step) -> int:
    """The dead-time tick of least cost over the range at the values ``start``."""
    dt = base.control.sample_time_s
    with step("dead-time scan"):
        costs = {k: _cost(problem, with_values(base, {**start, DEAD_TIME: k * dt}))
                 for k in range(tick_range[0], tick_range[1] + 1)}
    return min(costs, key=costs.get)


def _features(u: np.ndarray) -> np.ndarray:
    """Quadratic regressors of points ``u`` (M, p): 1, u_i, u_i u_j (i <= j)."""
    p = u.shape[1]
    cols = [np.ones(u.shape[0])] + [u[:, i] for i in range(p)]
    cols += [u[:, i] * u[:, j] for i in range(p) for j in range(i, p)]
    return np.column_stack(cols)


def _gradient_hessian(coef: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
    g = coef[1:p + 1]
    h = np.zeros((p, p))
    k = p + 1
    for i in range(p):
        for j in range(i, p):
            h[i, j] = h[j, i] = 2.0 * coef[k] if i == j else coef[k]
            k += 1
    return g, h


def _argmin(coef: np.ndarray, p: int) -> np.ndarray:
    g, h = _gradient_hessian(coef, p)
    return -np.linalg.solve(h, g)


@dataclass
class Surface:
    """Quadratic fit of the cost over a box: centre and half-widths (coordinates x: z per continuous
    parameter, ticks for the dead time), coefficients over u = (x - centre)/half-width, their covariance and
    the scatter of the costs about the quadratic (the response's roughness)."""

    center: np.ndarray
    half_width: np.ndarray
    coef: np.ndarray
    coef_cov: np.ndarray
    roughness: float
    best_x: np.ndarray
    best_cost: float

    @property
    def hessian_u(self) -> np.ndarray:
        return _gradient_hessian(self.coef, self.center.size)[1]

    def positive(self) -> bool:
        return bool(np.all(np.linalg.eigvalsh(self.hessian_u) > 0.0))

    def minimum_x(self) -> np.ndarray:
        return self.center + self.half_width * _argmin(self.coef, self.center.size)

    def rough_cov_x(self) -> np.ndarray:
        """Covariance of the quadratic's minimum from the coefficients' (delta method), in x."""
        p = self.center.size
        base = _argmin(self.coef, p)
        jac = np.zeros((p, self.coef.size))
        for k in range(self.coef.size):
            step = 1e-6 * max(1.0, abs(self.coef[k]))
            c = self.coef.copy()
            c[k] += step
            jac[:, k] = (_argmin(c, p) - base) / step
        scale = np.diag(self.half_width)
        return scale @ jac @ self.coef_cov @ jac.T @ scale


def _surface(points: list[tuple[np.ndarray, float]], center: np.ndarray, half_width: np.ndarray) -> Surface:
    """Least-squares quadratic through the evaluated points inside the box."""
    x = np.array([pt for pt, _ in points])
    y = np.array([c for _, c in points])
    u = (x - center) / half_width
    inside = np.all(np.abs(u) <= 1.0 + 1e-9, axis=1)
    u, y, x = u[inside], y[inside], x[inside]
    a = _features(u)
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    dof = max(y.size - coef.size, 1)
    roughness = math.sqrt(float(np.sum((a @ coef - y) ** 2)) / dof)
    coef_cov = roughness**2 * np.linalg.pinv(a.T @ a)
    k = int(np.argmin(y))
    return Surface(center, half_width, coef, coef_cov, roughness, x[k], float(y[k]))


def response_surface(problem: Problem, base: ModeSetup, start: dict[str, float], x0: np.ndarray, dead: bool,
                      tick_range: tuple[int, int], seed: int, step: Step) -> tuple[Surface, list]:
    """Rounds of :data:`SURFACE_POINTS` seeded Latin-hypercube points around the current estimate; each round
    re-centres on the quadratic's minimum and narrows the box to :data:`SURFACE_WIDTH_SD` of its standard
    deviations (at least the roughness scale). Returns the last round's surface and every point."""
    dt = base.control.sample_time_s
    n_cont = len(problem.free)
    bounds = [(math.log(parameter_bounds(n)[0] / start[n]), math.log(parameter_bounds(n)[1] / start[n]))
              for n in problem.free] + ([tick_range] if dead else [])
    center = x0.astype(float)
    half = np.array([SURFACE_HALF_WIDTH_Z] * n_cont + ([max(SURFACE_HALF_WIDTH_TICKS, 0.25 * x0[-1])] if dead
                                                       else []))
    floor = np.array([MIN_HALF_WIDTH_Z] * n_cont + ([MIN_HALF_WIDTH_TICKS] if dead else []))
    sampler = stats.qmc.LatinHypercube(d=center.size, seed=seed)
    points: list[tuple[np.ndarray, float]] = []

    def evaluate(x: np.ndarray) -> None:
        x = np.array([min(max(xi, lo), hi) for xi, (lo, hi) in zip(x, bounds, strict=True)])
        if dead:
            x[-1] = round(x[-1])
        values = problem.values(x[:n_cont], start)
        if dead:
            values[DEAD_TIME] = x[-1] * dt
        points.append((x, _cost(problem, with_values(base, values))))

    surface = None
    for r in range(SURFACE_ROUNDS):
        with step(f"response surface {r + 1}/{SURFACE_ROUNDS}"):
            evaluate(center)
            for u in sampler.random(SURFACE_POINTS):
                evaluate(center + half * (2.0 * u - 1.0))
            surface = _surface(points, center, half)
        if r == SURFACE_ROUNDS - 1:
            break
        x_min = surface.minimum_x() if surface.positive() else surface.best_x
        if not np.all(np.abs((x_min - center) / half) <= 1.0):
            x_min = surface.best_x
        sd = np.sqrt(np.maximum(np.diag(surface.rough_cov_x()), 0.0)) if surface.positive() else half
        center = x_min
        half = np.maximum(np.maximum(floor, 0.5 * half), np.minimum(half, SURFACE_WIDTH_SD * sd))
    return surface, points


def surface_estimates(problem: Problem, start: dict[str, float], surface: Surface, dead: bool, dt: float,
               tick_range: tuple[int, int], inflation: float, preset_dead_s: float) -> tuple[dict, dict, dict]:
    """Estimates with intervals from the surface: the minimum's covariance from the roughness (delta method)
    plus the noise's s^2 kappa H^-1 (H the cost's Hessian, kappa the residual autocorrelation's inflation)."""
    names = list(problem.free) + ([DEAD_TIME] if dead else [])
    p = len(names)
    positive = surface.positive()
    x_hat = surface.minimum_x() if positive else surface.best_x
    hess_x = surface.hessian_u / np.outer(surface.half_width, surface.half_width)
    n = problem.n_residuals()
    s2 = 2.0 * surface.best_cost / max(n - p, 1)
    zc = stats.norm.ppf(0.5 + CONFIDENCE / 2.0)
    # roughness tolerance: the rough part of two costs differs by up to zc sqrt(2) sigma_r, so every point
    # whose smooth cost is within that of the minimum is as good; as a covariance (2 Delta / zc^2) H^-1
    tolerance = 2.0 * math.sqrt(2.0) * surface.roughness / zc
    cov = surface.rough_cov_x() + (s2 * inflation + tolerance) * np.linalg.pinv(hess_x) if positive \
        else np.full((p, p), np.inf)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    rel_units = np.array([1.0] * len(problem.free) + ([max(x_hat[-1], 1.0)] if dead else []))
    eig, vec = np.linalg.eigh(hess_x * np.outer(rel_units, rel_units))
    ratio = np.sqrt(np.maximum(eig, 0.0) / eig.max()) if eig.max() > 0 else np.zeros(p)
    out = {}
    for i, name in enumerate(names):
        reasons = []
        if name == DEAD_TIME:
            ticks = int(round(min(max(x_hat[i], tick_range[0]), tick_range[1])))
            value = ticks * dt
            lo_t = max(tick_range[0], math.floor(x_hat[i] - zc * sd[i])) if math.isfinite(sd[i]) else tick_range[0]
            hi_t = min(tick_range[1], math.ceil(x_hat[i] + zc * sd[i])) if math.isfinite(sd[i]) else tick_range[1]
            low, high = lo_t * dt, hi_t * dt
            rel = (high - low) / (2.0 * value) if value > 0 else math.inf
            entry = {"resolution_s": dt, "start": preset_dead_s}
        else:
            value = start[name] * math.exp(float(x_hat[i]))
            low, high = value * math.exp(-zc * sd[i]), value * math.exp(zc * sd[i])
            rel = math.sinh(zc * sd[i]) if math.isfinite(sd[i]) else math.inf
            entry = {"start": start[name]}
        if not positive:
            reasons.append("the cost does not curve upwards around the optimum (indefinite response surface)")
        correlated = [f"{other} ({corr[i, j]:+.3f})" for j, other in enumerate(names)
                      if j != i and math.isfinite(corr[i, j]) and abs(corr[i, j]) > MAX_CORRELATION]
        entry["hardly_told_apart_from"] = correlated
        if correlated and rel > MAX_RELATIVE_CI_CORRELATED:
            reasons.append(f"correlated with {', '.join(correlated)} and its 95 % interval +-{100 * rel:.0f} %")
        weak = [k for k in range(p) if ratio[k] < MIN_SINGULAR_RATIO and abs(vec[i, k]) > 0.5]
        if weak:
            reasons.append(f"in the cost's direction of singular value {ratio[weak[0]]:.1e} of the largest")
        reasons += _reasons(name, value, rel)
        out[name] = {"value": value, "ci_low": low, "ci_high": high, "relative_half_width": rel,
                     "identifiable": not reasons, "reasons": reasons, "bounds": list(parameter_bounds(name)),
                     **entry}
    values = {n: e["value"] for n, e in out.items()}
    details = {"correlation": {"parameters": names, "matrix": corr.tolist()},
               "singular_value_ratios": sorted(ratio.tolist(), reverse=True),
               "response_surface": {"roughness_cost": surface.roughness, "best_cost": surface.best_cost,
                                    "half_widths": surface.half_width.tolist(), "noise_variance": s2}}
    return out, values, details


def _reasons(name: str, value: float, rel: float) -> list[str]:
    """Why an estimate is not identifiable by its interval's width and at a bound (empty: it is)."""
    reasons = []
    if rel > MAX_RELATIVE_CI:
        reasons.append(f"95 % interval +-{100 * rel:.0f} % of the value (over {100 * MAX_RELATIVE_CI:.0f} %)")
    lo_b, hi_b = parameter_bounds(name)
    if value <= lo_b * 1.001 + 1e-15 or value >= hi_b * 0.999:
        reasons.append(f"at its bound [{lo_b:g}, {hi_b:g}]")
    return reasons


def dead_time_from_voltage(logs: list[dict], base: ModeSetup,
                           tick_range: tuple[int, int]) -> tuple[dict | None, str | None]:
    """(the dead time's estimate entry read from the logs' voltage, None) by :mod:`steering.dead_time`, or
    (None, why not): a log that cannot be replayed, or a 95 % set of more than one tick (the replayed
    cascade does not explain the logged voltage). The entry's interval is the tick widened by half a tick
    each side (a rig's delay between whole ticks reads as the nearest one)."""
    dt = base.control.sample_time_s
    for i, log in enumerate(logs):
        why = replayable(log, dt, tick_range[1])
        if why is not None:
            return None, f"log {i + 1} cannot be replayed ({why})"
    est = estimate_dead_time(logs, base, tick_range, correlated_inflation)
    if est["high_ticks"] > est["low_ticks"]:
        return None, (f"the voltage read leaves {est['low_ticks'] * dt * 1e3:g}-{est['high_ticks'] * dt * 1e3:g} ms "
                      "(the replayed cascade does not explain the logged voltage: check --control-preset and "
                      "--compensate)")
    value = est["ticks"] * dt
    low = max(est["ticks"] - 0.5, tick_range[0]) * dt
    high = min(est["ticks"] + 0.5, tick_range[1]) * dt
    rel = (high - low) / (2.0 * max(value, dt))
    return {"value": value, "ci_low": low, "ci_high": high, "relative_half_width": rel, "identifiable": True,
            "reasons": [], "bounds": list(parameter_bounds(DEAD_TIME)),
            "resolution_s": dt, "start": current_value(base, DEAD_TIME), "hardly_told_apart_from": [],
            "method": "the cascade replayed on the logged readings against the logged voltage (steering/dead_time.py)",
            "noise_variance_v2": est["noise_variance"], "variance_inflation": est["variance_inflation"]}, None


def interval_estimates(problem: Problem, setup: ModeSetup, start: dict[str, float], z: np.ndarray, scanned: bool,
                       tick_range: tuple[int, int], seed: int, step: Step, inflation: float, preset_dead_s: float,
                       from_voltage: dict | None) -> tuple[dict, dict, dict, list]:
    """Estimates with intervals from the response surface around ``setup`` at ``z`` (and its dead time when
    ``scanned``), a dead time ``from_voltage`` (:func:`dead_time_from_voltage`) joining them as read:
    (estimates, values, correlation details, surface points)."""
    x0 = np.concatenate([z, [setup.sensors.dead_ticks] if scanned else []])
    estimates, values, points = {}, {}, []
    details = {"correlation": {"parameters": [], "matrix": []}, "singular_value_ratios": [], "response_surface": None}
    if x0.size:
        surface, points = response_surface(problem, setup, start, x0, scanned, tick_range, seed, step)
        estimates, values, details = surface_estimates(problem, start, surface, scanned, setup.control.sample_time_s,
                                                       tick_range, inflation, preset_dead_s)
    if from_voltage is not None:
        estimates[DEAD_TIME] = from_voltage
        values[DEAD_TIME] = from_voltage["value"]
    return estimates, values, details, points


def dead_time_ticks(dt_s: float) -> tuple[int, int]:
    """The dead time's range in whole controller ticks of ``dt_s``."""
    lo, hi = parameter_bounds(DEAD_TIME)
    return int(math.ceil(lo / dt_s - 1e-9)), int(math.floor(hi / dt_s + 1e-9))


def _identify_once(logs: list[dict], base: ModeSetup, free: tuple[str, ...], n_starts: int, seed: int,
                   step: Step) -> dict:
    continuous = tuple(n for n in free if n != DEAD_TIME)
    dead = DEAD_TIME in free
    start = {n: min(max(current_value(base, n), parameter_bounds(n)[0]), parameter_bounds(n)[1]) for n in continuous}
    problem = Problem(logs, base, continuous)
    problem.set_scales(with_values(base, start))
    dt = base.control.sample_time_s
    setup = base
    tick_range = dead_time_ticks(dt) if dead else (0, 0)
    from_voltage, why_scanned = None, None
    if dead:
        with step("dead time from the voltage"):
            from_voltage, why_scanned = dead_time_from_voltage(logs, base, tick_range)
    scanned = dead and from_voltage is None  # else the dead time is fixed at the voltage's estimate
    if from_voltage is not None:
        setup = with_values(base, {DEAD_TIME: from_voltage["value"]})
    elif dead:
        setup = with_values(base, {DEAD_TIME: _scan_dead_time(problem, base, start, tick_range, step) * dt})
    fit = _fit_starts(problem, setup, start, n_starts, seed, step) if continuous else Fit({}, 0.0, np.zeros(0))
    for _ in range(DEAD_TIME_RESCANS if scanned and continuous else 0):  # the first scan ran at the start values
        ticks = _scan_dead_time(problem, base, fit.values, tick_range, step)
        if ticks == setup.sensors.dead_ticks:
            break
        setup = with_values(base, {DEAD_TIME: ticks * dt})
        with step("refit at the rescanned dead time"):
            res = _fit(problem, setup, start, fit.z, MAX_EVALUATIONS_REFIT)
        fit = Fit(problem.values(res.x, start), float(res.cost), res.x)
    residuals = [problem.residual(with_values(setup, fit.values))]
    sizes = [len(problem.channels(g)) * g["time_s"].size for g in logs]
    inflation = correlated_inflation(np.split(residuals[0], np.cumsum(sizes)[:-1]),
                                     [len(problem.channels(g)) for g in logs])
    # the surface varies a scanned dead time itself; a voltage-read one stays at setup's
    estimates, values, details, points = interval_estimates(problem, setup, start, fit.z, scanned, tick_range, seed,
                                                            step, inflation, current_value(base, DEAD_TIME),
                                                            from_voltage)
    final = with_values(base, values)
    errors = problem.channel_errors(final)
    dead_time = None if not dead else {"method": "voltage" if from_voltage is not None else "scan",
                                       "why_scanned": why_scanned}
    return {"estimates": estimates, **details, "variance_inflation": inflation, "setup": final,
            "dead_time": dead_time,
            "fit_rms": [{c: float(np.sqrt(np.mean(v**2))) for c, v in e.items()} for e in errors],
            "evaluations": problem.evaluations, "n_residuals": problem.n_residuals(),
            "surface_points": len(points)}


def identify(logs: list[dict], base: ModeSetup, free: Sequence[str], n_starts: int = 3, seed: int = 0,
             step: Step = no_step) -> dict:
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
    result["evaluations"] = evaluations
    result["wall_time_s"] = time.perf_counter() - t0
    result["free"] = list(free)
    return result
