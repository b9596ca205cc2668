"""Models of the SIL actuator (steering plant + SILS cascade) under its load, identified before time zero.

The SIL actuator is nonlinear (voltage limit, friction, hydraulic valve) and its speed depends on the
load: the tyres' aligning moment acts on the road wheel like a spring of the vehicle's aligning
stiffness ``K_al``, in series with the linkage compliance. Two identifications run the closed
tracking loop (the same compiled plant, integrator and cascade as the co-simulation,
:func:`steering.capability.loaded_response`) against ``-K_al * delta + M_ext``:

- :func:`identify_time_constant`: ``1/(tau s + 1)`` fitted to one loaded step (the first-order model);
- :func:`identify_loaded_actuator`: a linear model of order 2-4 with two inputs, the commanded
  road-wheel angle and the external aligning moment ``M_ext`` (the compliance: the wheel's deflection
  under a moment the spring does not explain, e.g. the shot's), fitted by least squares to command
  steps and rate-limited ramps at several amplitudes and a moment step (:class:`LoadedActuatorModel`).

The second model's poles are a complex pair and ``order - 2`` real poles; for given poles the output is
linear in the residues of both inputs (variable projection): the residues come from linear least
squares and the poles from :func:`scipy.optimize.least_squares` on the remaining misfit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares, minimize_scalar

from steering import plant as P
from steering.capability import loaded_response

#: bounds of the identified poles [1/s] (real rates, natural frequency) and of the pair's damping ratio:
#: the loop's slowest creep (about 1 s) to the FOMA tick's Nyquist rate (2 pi 100 Hz)
POLE_RATE_BOUNDS_PER_S = (0.2, 600.0)
DAMPING_BOUNDS = (0.05, 2.0)
#: the fit compares every FIT_STRIDE-th tick (5 ms at the 1 ms cascade: the fastest fitted pole, about
#: 80 1/s, spans 2.5 samples of its time constant); the reported errors use every tick
FIT_STRIDE = 5


def loaded_step_response(step_rad, aligning_stiffness_nm_per_rad, n_ticks, p, c, x0, n_substeps):
    """Road-wheel angle [rad] per tick for a wheel-angle step at tick 0 against ``-K_al * delta``.

    Exact sensors, no dead time: :func:`steering.capability.loaded_response` with a constant command
    and no external moment.
    """
    n = int(n_ticks)
    wheel, _ = loaded_response(np.full(n, float(step_rad)), np.zeros(n), float(aligning_stiffness_nm_per_rad),
                               p, c, x0, n_substeps)
    return wheel


@dataclass(frozen=True)
class ActuatorIdentification:
    """Fitted time constant, the load it was fitted under, and the response's key figures."""

    time_constant_s: float
    aligning_stiffness_nm_per_rad: float
    step_rad: float
    rise_63_s: float
    overshoot: float
    rms_fit_error: float


@functools.lru_cache(maxsize=16)
def identify_time_constant(plant, cascade, aligning_stiffness_nm_per_rad: float, step_rad: float,
                           window_s: float, n_substeps: int) -> ActuatorIdentification:
    """Fit ``1 - exp(-t/tau)`` to the normalised loaded step response over ``window_s``.

    Pure in its (hashable, frozen) arguments, so the last identifications are kept per process
    (a sweep varying only the shot reuses it).
    """
    dt = cascade.sample_time_s
    n = int(round(window_s / dt))
    resp = loaded_step_response(float(step_rad), float(aligning_stiffness_nm_per_rad), n, plant, cascade,
                                P.neutral_state(plant), int(n_substeps)) / step_rad
    t = np.arange(n) * dt

    def cost(tau: float) -> float:
        return float(np.mean((resp - (1.0 - np.exp(-t / tau))) ** 2))

    best = minimize_scalar(cost, bounds=(dt, window_s), method="bounded", options={"xatol": 1e-6})
    above = np.nonzero(resp >= 1.0 - np.exp(-1.0))[0]
    return ActuatorIdentification(
        time_constant_s=float(best.x),
        aligning_stiffness_nm_per_rad=float(aligning_stiffness_nm_per_rad),
        step_rad=float(step_rad),
        rise_63_s=float(t[above[0]]) if above.size else float("nan"),
        overshoot=float(max(resp.max() - 1.0, 0.0)),
        rms_fit_error=float(np.sqrt(best.fun)),
    )


@dataclass(frozen=True)
class LoadedActuatorModel:
    """Linear loaded actuator ``x' = A x + B [delta_cmd, M_ext]``, ``delta = C x`` (SI: rad, N m).

    Identified against ``-K_al * delta + M_ext`` (``aligning_stiffness_nm_per_rad``): in a vehicle model
    whose aligning moment is ``M_al``, the external moment is ``M_ext = M_al + K_al * delta``.
    ``experiments``: per fitted response its kind (``step``, ``ramp``, ``moment``), amplitude (rad of
    command, or N m) and RMS error [rad]; ``rms_error_rad``: over all of them.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    order: int
    aligning_stiffness_nm_per_rad: float
    poles_per_s: tuple[complex, ...]
    experiments: tuple[tuple[str, float, float], ...]
    rms_error_rad: float
    sample_time_s: float
    window_s: float

    @property
    def command_dc_gain(self) -> float:
        """Steady road-wheel angle per commanded angle."""
        return float(-self.c @ np.linalg.solve(self.a, self.b[:, 0]))

    @property
    def compliance_rad_per_nm(self) -> float:
        """Steady road-wheel angle per external moment, against the spring ``K_al``."""
        return float(-self.c @ np.linalg.solve(self.a, self.b[:, 1]))

    def summary(self) -> dict:
        """JSON-ready figures (``summary.json``, ``design.actuator_model``)."""
        return {
            "method": "identified_loaded",
            "order": self.order,
            "inputs": ["wheel_angle_cmd_rad", "external_aligning_moment_nm"],
            "aligning_stiffness_nm_per_rad": self.aligning_stiffness_nm_per_rad,
            "poles_per_s": [[float(p.real), float(p.imag)] for p in self.poles_per_s],
            "command_dc_gain": self.command_dc_gain,
            "compliance_rad_per_nm": self.compliance_rad_per_nm,
            "rms_error_rad": self.rms_error_rad,
            "experiments": [{"kind": k, "amplitude": a, "rms_error_rad": e} for k, a, e in self.experiments],
            "sample_time_s": self.sample_time_s,
            "window_s": self.window_s,
        }


def identification_inputs(amplitudes_rad, rate_rad_s: float, moment_nm: float, n: int, dt: float):
    """The fitted experiments: (kind, amplitude, command [rad] per tick, external moment [N m] per tick).

    A step and a ramp at ``rate_rad_s`` (the FOMA's rate limit) to each amplitude, and a moment step.
    """
    t = np.arange(n) * dt
    out = []
    for amp in amplitudes_rad:
        out.append(("step", float(amp), np.full(n, float(amp)), np.zeros(n)))
        out.append(("ramp", float(amp), np.minimum(t * rate_rad_s, amp), np.zeros(n)))
    out.append(("moment", float(moment_nm), np.zeros(n), np.full(n, float(moment_nm))))
    return out


def _pole_blocks(theta: np.ndarray, order: int) -> tuple[list[float], float, float]:
    """(real rates [1/s], natural frequency [rad/s], damping ratio) from the search variables."""
    rates = [math.exp(v) for v in theta[: order - 2]]
    return rates, math.exp(theta[order - 2]), float(theta[order - 1])


def _basis_step_responses(theta: np.ndarray, order: int, t: np.ndarray) -> list[np.ndarray]:
    """Unit-step responses at times ``t`` of each basis: ``1/(s + p)`` per real pole, ``1/D`` and ``s/D``
    for the pair ``D = (s - l1)(s - l2) = s^2 + 2 zeta w s + w^2`` (closed forms; distinct roots)."""
    rates, w, zeta = _pole_blocks(theta, order)
    if abs(zeta - 1.0) < 1e-6:  # a double root: nudge it apart (far below any fitted difference)
        zeta = 1.0 + 1e-6
    out = [(1.0 - np.exp(-r * t)) / r for r in rates]
    root = np.sqrt(complex(zeta * zeta - 1.0))
    l1, l2 = w * (-zeta + root), w * (-zeta - root)
    e1, e2 = np.exp(l1 * t), np.exp(l2 * t)
    out.append((1.0 / (l1 * l2) + e1 / (l1 * (l1 - l2)) + e2 / (l2 * (l2 - l1))).real)
    out.append(((e1 - e2) / (l1 - l2)).real)
    return out


def _basis_responses(theta, order, experiments, dt) -> np.ndarray:
    """Regressor: rows = every tick of every experiment, columns = basis x input (command, moment).

    An input held over each tick is a sum of steps at the ticks: its response is the convolution of
    the input's increments with the basis's unit-step response."""
    n = experiments[0][2].shape[0]
    cols = []
    for step in _basis_step_responses(theta, order, np.arange(n) * dt):
        for channel in (2, 3):
            parts = []
            for ex in experiments:
                du = np.diff(ex[channel], prepend=0.0)
                nz = np.nonzero(du)[0]
                parts.append(np.convolve(du[: nz[-1] + 1], step)[:n] if nz.size else np.zeros(n))
            cols.append(np.concatenate(parts))
    return np.column_stack(cols)


def _realise(theta, order, residues) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State space of the fitted model: one state per real pole, the pair in companion form."""
    rates, w, zeta = _pole_blocks(theta, order)
    n = order
    a = np.zeros((n, n))
    b = np.zeros((n, 2))
    c = np.zeros(n)
    res = np.asarray(residues).reshape(order, 2)  # rows: basis, columns: input
    for i, r in enumerate(rates):
        a[i, i] = -r
        b[i] = res[i]
        c[i] = 1.0
    i = order - 2
    # x1' = x2, x2' = -w^2 x1 - 2 zeta w x2 + u; y = x1 gives 1/D, y = x2 gives s/D: y = x1 with the
    # input split so that the numerator is b0 + b1 s (x1' = x2 + b1 u, x2' = ... + (b0 - 2 zeta w b1) u)
    a[i, i + 1] = 1.0
    a[i + 1, i] = -w * w
    a[i + 1, i + 1] = -2.0 * zeta * w
    b0, b1 = res[order - 2], res[order - 1]
    b[i] = b1
    b[i + 1] = b0 - 2.0 * zeta * w * b1
    c[i] = 1.0
    return a, b, c


@functools.lru_cache(maxsize=16)
def identify_loaded_actuator(plant, cascade, aligning_stiffness_nm_per_rad: float, amplitudes_rad: tuple,
                             rate_rad_s: float, moment_nm: float, window_s: float, n_substeps: int,
                             order: int) -> LoadedActuatorModel:
    """Fit the linear loaded actuator of ``order`` (2-4) to the SIL loop's responses.

    Each experiment's residual is divided by its amplitude (the moment step's by ``moment_nm / K_al``,
    the angle the spring would build), so every response counts alike. Pure in its hashable arguments:
    kept per process.
    """
    if order not in (2, 3, 4):
        raise ValueError(f"order: 2, 3 or 4, got {order!r}")
    dt = cascade.sample_time_s
    n = int(round(window_s / dt))
    k_al = float(aligning_stiffness_nm_per_rad)
    experiments = identification_inputs(amplitudes_rad, rate_rad_s, moment_nm, n, dt)
    x0 = P.neutral_state(plant)
    measured = [loaded_response(ex[2], ex[3], k_al, plant, cascade, x0, int(n_substeps))[0] for ex in experiments]
    scale = np.concatenate([np.full(n, ex[1] if ex[0] != "moment" else ex[1] / k_al) for ex in experiments])
    y = np.concatenate(measured) / scale
    fitted = slice(None, None, FIT_STRIDE)

    def residues(theta):
        phi = _basis_responses(theta, order, experiments, dt)[fitted] / scale[fitted, None]
        coef, *_ = np.linalg.lstsq(phi, y[fitted], rcond=None)
        return coef, phi @ coef - y[fitted]

    lo_r, hi_r = (math.log(v) for v in POLE_RATE_BOUNDS_PER_S)
    lower = [lo_r] * (order - 1) + [DAMPING_BOUNDS[0]]
    upper = [hi_r] * (order - 1) + [DAMPING_BOUNDS[1]]
    # start: the pair at the rise (about 10 Hz), the real poles spread over the creep
    start = [math.log(v) for v in np.geomspace(1.0, 30.0, order - 2)] + [math.log(60.0), 0.7]
    # converged to the round-off floor: the minimum is flat, and a looser stop lands wherever the math
    # backend's last bits put it (poles 1e-3 apart between libm and libmvec at 1e-8; 1e-6 here)
    theta = least_squares(lambda th: residues(th)[1], start, bounds=(lower, upper), method="trf",
                          xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=400).x
    coef, _ = residues(theta)
    a, b, c = _realise(theta, order, coef)
    phi = _basis_responses(theta, order, experiments, dt)
    model_y = (phi @ coef).reshape(len(experiments), n)
    errs = tuple((ex[0], ex[1], float(np.sqrt(np.mean((model_y[i] - measured[i]) ** 2))))
                 for i, ex in enumerate(experiments))
    total = float(np.sqrt(np.mean(np.square(model_y - np.vstack(measured)))))
    return LoadedActuatorModel(a=a, b=b, c=c, order=order, aligning_stiffness_nm_per_rad=k_al,
                               poles_per_s=tuple(complex(p) for p in np.linalg.eigvals(a)), experiments=errs,
                               rms_error_rad=total, sample_time_s=dt, window_s=float(window_s))


def simulate_loaded_actuator(model: LoadedActuatorModel, command_rad: np.ndarray, moment_nm: np.ndarray) -> np.ndarray:
    """Road-wheel angle [rad] per tick of the linear model (zero-order hold at its sample time, from rest)."""
    import control

    sys_d = control.c2d(control.ss(model.a, model.b, model.c.reshape(1, -1), np.zeros((1, 2))),
                        model.sample_time_s, method="zoh")
    resp = control.forced_response(sys_d, inputs=np.vstack([command_rad, moment_nm]))
    return np.asarray(resp.outputs).ravel()
