"""Recoil force at the trunnion: parametric pulse, physical recoil mechanism, or measured table.

Every source becomes a :class:`RecoilNumeric` (a numba-compatible tuple) evaluated by
:func:`recoil_force`, which sums the single-round history over the round times of a burst.
Positive force = rearward along the bore (on the vehicle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from firing.catalogue import GunParams
from scenarios.core.jit import kernel
from scenarios.core.parameters import ParameterError, read_csv_rows

KIND_HALF_SINE = 0.0
KIND_TRAPEZOID = 1.0
KIND_TABLE = 2.0


class RecoilNumeric(NamedTuple):
    """One round's force history and the round times (s) of the shot train.

    ``kind``: 0 half-sine, 1 trapezoid (area ``impulse_ns`` over ``duration_s``, ramps
    ``rise_s``), 2 table (linear interpolation of ``table_force_n`` over ``table_time_s``, zero
    outside the table). Unused fields of a kind are zero / empty arrays.
    """

    kind: float
    impulse_ns: float
    duration_s: float
    rise_s: float
    table_time_s: np.ndarray
    table_force_n: np.ndarray
    shot_times_s: np.ndarray


@kernel
def single_round_force(tau, r):
    """Force (N) of one round at ``tau`` seconds after its firing time (0 before and after)."""
    if r.kind == KIND_TABLE:
        tt = r.table_time_s
        n = tt.shape[0]
        if tau < tt[0] or tau > tt[n - 1]:
            return 0.0
        j = np.searchsorted(tt, tau, side="right") - 1
        if j >= n - 1:
            return r.table_force_n[n - 1]
        w = (tau - tt[j]) / (tt[j + 1] - tt[j])
        return (1.0 - w) * r.table_force_n[j] + w * r.table_force_n[j + 1]
    if tau < 0.0 or tau > r.duration_s:
        return 0.0
    if r.kind == KIND_HALF_SINE:
        return r.impulse_ns * math.pi / (2.0 * r.duration_s) * math.sin(math.pi * tau / r.duration_s)
    peak = r.impulse_ns / (r.duration_s - r.rise_s)
    if tau < r.rise_s:
        return peak * tau / r.rise_s
    if tau > r.duration_s - r.rise_s:
        return peak * (r.duration_s - tau) / r.rise_s
    return peak


@kernel
def recoil_force(t, r):
    """Trunnion recoil force (N, rearward along the bore) at time ``t`` summed over all rounds."""
    total = 0.0
    for k in range(r.shot_times_s.shape[0]):
        total += single_round_force(t - r.shot_times_s[k], r)
    return total


def burst_times(first_shot_s: float, rounds: int, rate_rounds_per_min: float) -> np.ndarray:
    """Firing times (s) of a burst: ``rounds`` rounds from ``first_shot_s`` at the rate of fire."""
    if rounds < 1 or int(rounds) != rounds:
        raise ParameterError(f"rounds: must be a positive integer, got {rounds!r}")
    if not rate_rounds_per_min > 0.0:
        raise ParameterError(f"rate_rounds_per_min: must be > 0, got {rate_rounds_per_min!r}")
    return float(first_shot_s) + np.arange(int(rounds)) * (60.0 / rate_rounds_per_min)


def _times(shot_times_s) -> np.ndarray:
    times = np.atleast_1d(np.asarray(shot_times_s, dtype=np.float64))
    if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
        raise ParameterError("shot_times_s: expected a non-empty, non-decreasing sequence of finite times")
    return times


_EMPTY = np.zeros(0)


def pulse_recoil(gun: GunParams, shot_times_s=(0.0,), shape: str | None = None,
                 duration_s: float | None = None) -> RecoilNumeric:
    """Parametric pulse whose area is the gun's transmitted impulse (shape/duration from the gun
    unless given here)."""
    shape = gun.pulse_shape if shape is None else shape
    duration = gun.pulse_duration_s if duration_s is None else float(duration_s)
    if shape not in ("half_sine", "trapezoid"):
        raise ParameterError(f"shape: expected 'half_sine' or 'trapezoid', got {shape!r}")
    if not duration > 0.0:
        raise ParameterError(f"duration_s: must be > 0, got {duration!r}")
    rise = gun.pulse_rise_time_s if shape == "trapezoid" else 0.0
    if shape == "trapezoid" and not 0.0 < rise <= 0.5 * duration:
        raise ParameterError("duration_s: must be at least twice the gun's pulse_rise_time_s")
    kind = KIND_HALF_SINE if shape == "half_sine" else KIND_TRAPEZOID
    return RecoilNumeric(kind, gun.transmitted_impulse_ns, duration, rise, _EMPTY, _EMPTY, _times(shot_times_s))


def table_recoil(time_s, force_n, shot_times_s=(0.0,)) -> RecoilNumeric:
    """Single-round table (times from the round's firing, strictly increasing) as a shot train."""
    t = np.asarray(time_s, dtype=np.float64)
    f = np.asarray(force_n, dtype=np.float64)
    if t.ndim != 1 or t.shape != f.shape or t.size < 2:
        raise ParameterError("recoil table: time and force must be 1-D of equal length >= 2")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(f))):
        raise ParameterError("recoil table: non-finite value")
    if np.any(np.diff(t) <= 0.0):
        raise ParameterError("recoil table: time must increase strictly")
    return RecoilNumeric(KIND_TABLE, float(np.trapezoid(f, t)), float(t[-1] - t[0]), 0.0, t, f, _times(shot_times_s))


_TIME_UNITS = {"time_s": 1.0, "time_ms": 1e-3}
_FORCE_UNITS = {"force_n": 1.0, "force_kn": 1e3}


def load_measured_recoil(path: Path | str, shot_times_s=(0.0,)) -> RecoilNumeric:
    """Measured single-round force history from a CSV file with units in the header.

    Header: one time column (``time_s`` or ``time_ms``) and one force column (``force_n`` or
    ``force_kn``), in any order; other columns are rejected. Values are converted to SI here.
    """
    path = Path(path)
    rows = [r for r in read_csv_rows(path) if r and any(c.strip() for c in r)]
    if not rows:
        raise ParameterError(f"{path}: empty file")
    header = [h.strip().lower() for h in rows[0]]
    unknown = [h for h in header if h not in _TIME_UNITS and h not in _FORCE_UNITS]
    if unknown:
        raise ParameterError(f"{path}: unknown column(s) {unknown}; expected one of "
                             f"{sorted(_TIME_UNITS)} and one of {sorted(_FORCE_UNITS)}")
    t_cols = [i for i, h in enumerate(header) if h in _TIME_UNITS]
    f_cols = [i for i, h in enumerate(header) if h in _FORCE_UNITS]
    if len(t_cols) != 1 or len(f_cols) != 1:
        raise ParameterError(f"{path}: need exactly one time column and one force column, got {header}")
    ti, fi = t_cols[0], f_cols[0]
    t_vals, f_vals = [], []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ParameterError(f"{path}: line {line}: expected {len(header)} values, got {len(row)}")
        try:
            t_vals.append(float(row[ti]) * _TIME_UNITS[header[ti]])
            f_vals.append(float(row[fi]) * _FORCE_UNITS[header[fi]])
        except ValueError:
            raise ParameterError(f"{path}: line {line}: not a number in {row}") from None
    try:
        return table_recoil(t_vals, f_vals, shot_times_s)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None


# --- physical recoil mechanism ------------------------------------------------------------------

@dataclass(frozen=True)
class MechanismResult:
    """Solution of the recoil-mechanism ODE for one round (SI units, s = displacement rearward).

    Energies (J) are exact integrals carried as extra ODE states. ``recoil_energy_j`` is the work
    of the gas force until maximum recoil; it equals ``brake_energy_recoil_j + recuperator_energy_j
    + stop_energy_recoil_j`` (energy balance) because the recoiling mass is at rest at both ends.
    """

    time_s: np.ndarray
    force_n: np.ndarray
    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    gas_impulse_ns: float
    transmitted_impulse_ns: float
    max_recoil_m: float
    time_of_max_recoil_s: float
    final_displacement_m: float
    final_velocity_m_s: float
    battery_displacement_m: float
    recoil_energy_j: float
    brake_energy_recoil_j: float
    recuperator_energy_j: float
    stop_energy_recoil_j: float
    peak_force_n: float


def gas_force(t: float, gun: GunParams) -> float:
    """Propellant-gas force on the recoiling parts (N): half-sine in bore, exponential after-effect.

    In-bore area: ``gun.in_bore_impulse_ns``; after-effect area: the rest of the free-recoil
    impulse less the muzzle-brake share (negative area = net forward brake thrust).
    """
    mech = gun.mechanism
    tb = mech.in_bore_time_s
    if t < 0.0:
        return 0.0
    if t <= tb:
        return gun.in_bore_impulse_ns * math.pi / (2.0 * tb) * math.sin(math.pi * t / tb)
    after = gun.transmitted_impulse_ns - gun.in_bore_impulse_ns
    tau = mech.after_effect_time_constant_s
    return after / tau * math.exp(-(t - tb) / tau)


def _brake_coefficient(s: float, gun: GunParams) -> float:
    """Orifice coefficient K_b(s) (N s^2/m^2) of the recoil brake, designed for constant resistance."""
    mech = gun.mechanism
    w0 = gun.free_recoil_velocity_m_s
    length = mech.brake_design_stroke_m
    resistance = 0.5 * gun.recoiling_mass_kg * w0 * w0 / length
    brake = resistance - mech.recuperator_preload_n - mech.recuperator_stiffness_n_per_m * max(s, 0.0)
    ideal_w2 = w0 * w0 * max(1.0 - max(s, 0.0) / length, 0.0)
    return max(brake, 0.0) / (ideal_w2 + mech.brake_bleed_velocity_m_s ** 2)


def _mechanism_forces(s: float, w: float, gun: GunParams) -> tuple[float, float, float, float]:
    """(brake+buffer, recuperator, stop) forces the recoiling mass exerts on the cradle, rearward +."""
    mech = gun.mechanism
    if w > 0.0:
        hydraulic = _brake_coefficient(s, gun) * w * w
    else:
        hydraulic = -mech.counter_recoil_brake_n_s2_per_m2 * w * w
        if s < mech.buffer_length_m:
            hydraulic += mech.buffer_damping_n_s_per_m * w
    spring = mech.recuperator_preload_n + mech.recuperator_stiffness_n_per_m * s
    stop = 0.0
    if s < 0.0:
        stop = -max(mech.stop_stiffness_n_per_m * (-s) - mech.stop_damping_n_s_per_m * w, 0.0)
    elif s > gun.recoil_stroke_m:
        stop = max(mech.stop_stiffness_n_per_m * (s - gun.recoil_stroke_m) + mech.stop_damping_n_s_per_m * w, 0.0)
    return hydraulic, spring, stop, hydraulic + spring + stop


def solve_mechanism(gun: GunParams, t_end_s: float = 1.5, sample_step_s: float = 5e-5) -> MechanismResult:
    """Integrate the recoil mechanism for one round (scipy Radau, rtol 1e-9) from rest in battery.

    Model: ``m_r*dw/dt = F_gas(t) - F_trunnion(s, w)`` with ``F_trunnion`` = brake (``K_b(s)*w^2``
    in recoil, ``-K_cr*w^2`` plus a linear buffer near battery in counter-recoil) + recuperator
    (``F_0 + k*s``) + stiff stops at battery (s = 0) and end of stroke. Initial state: at rest
    against the battery stop, which carries the recuperator preload (so the trunnion force is zero).
    The force history is sampled on a uniform grid of ``sample_step_s`` for interpolation.
    """
    mech = gun.mechanism
    mass = gun.recoiling_mass_kg
    s_battery = -mech.recuperator_preload_n / mech.stop_stiffness_n_per_m

    def rhs(t, y):
        s, w = y[0], y[1]
        hydraulic, spring, stop, total = _mechanism_forces(s, w, gun)
        fg = gas_force(t, gun)
        brake_power = hydraulic * w
        spring_power = spring * w
        stop_power = stop * w
        return [w, (fg - total) / mass, fg, total, fg * w, brake_power, spring_power, stop_power]

    def max_recoil(t, y):
        return y[1]

    max_recoil.direction = -1.0
    y0 = [s_battery, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    tb = mech.in_bore_time_s
    opts = dict(method="Radau", rtol=1e-9, atol=[1e-10, 1e-8, 1e-6, 1e-6, 1e-4, 1e-4, 1e-4, 1e-4], dense_output=True)
    seg1 = solve_ivp(rhs, (0.0, tb), y0, max_step=tb / 20.0, **opts)
    seg2 = solve_ivp(rhs, (tb, t_end_s), seg1.y[:, -1], events=max_recoil, max_step=2e-3, **opts)
    if seg1.status != 0 or seg2.status != 0 or not len(seg2.t_events[0]):
        raise RuntimeError("recoil mechanism integration failed or never reached maximum recoil")
    t_max = float(seg2.t_events[0][0])
    y_max = seg2.y_events[0][0]
    y_end = seg2.y[:, -1]
    n = int(round(t_end_s / sample_step_s))
    grid = np.arange(n + 1) * sample_step_s
    states = np.where(grid <= tb, seg1.sol(np.minimum(grid, tb)), seg2.sol(np.maximum(grid, tb)))
    force = np.array([_mechanism_forces(s, w, gun)[3] for s, w in zip(states[0], states[1], strict=True)])
    force -= _mechanism_forces(s_battery, 0.0, gun)[3]  # exactly zero at rest (removes round-off)
    return MechanismResult(
        time_s=grid,
        force_n=force,
        displacement_m=states[0] - s_battery,
        velocity_m_s=states[1],
        gas_impulse_ns=float(y_end[2]),
        transmitted_impulse_ns=float(y_end[3]),
        max_recoil_m=float(y_max[0] - s_battery),
        time_of_max_recoil_s=t_max,
        final_displacement_m=float(y_end[0] - s_battery),
        final_velocity_m_s=float(y_end[1]),
        battery_displacement_m=float(s_battery),
        recoil_energy_j=float(y_max[4]),
        brake_energy_recoil_j=float(y_max[5]),
        recuperator_energy_j=float(y_max[6]),
        stop_energy_recoil_j=float(y_max[7]),
        peak_force_n=float(force.max()),
    )


def mechanism_recoil(gun: GunParams, shot_times_s=(0.0,), t_end_s: float = 1.5,
                     sample_step_s: float = 5e-5) -> tuple[RecoilNumeric, MechanismResult]:
    """Recoil-mechanism force history as a shot train (tabulated once, interpolated in the loop)."""
    result = solve_mechanism(gun, t_end_s, sample_step_s)
    table = table_recoil(result.time_s, result.force_n, shot_times_s)
    return table, result
