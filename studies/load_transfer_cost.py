"""Cost of the vehicle derivative with roll and Magic Formula tyres, and the load-transfer residual.

``python -m studies.load_transfer_cost [--calls N]`` times :func:`vehicle.model.derivatives_into`
(compiled, called from a compiled loop, best of five rounds) on the Boxer-like 8x8 in a steady
0.4 g left turn (the state of ``tests/test_vehicle_dynamics.py``'s load-transfer test), and prints
each axle's load-transfer fixed-point residual ``|dF - (dF_elastic + h_rc F_y(dF) / t)|`` against
the roll-centre term ``h_rc F_y / t``. A benchmark, not a test: the numbers depend on the machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import vehicle
from scenarios.core.jit import njit
from vehicle import model
from vehicle.tyre import mf_force

BOXER = "8x8_boxer_like"


@njit
def _loop(x, u, p, dx, y, calls):
    acc = 0.0
    for _ in range(calls):
        model.derivatives_into(0.0, x, u, p, dx, y)
        acc += dx[model.YAW_RATE]
    return acc


def turn_state(params, speed_mps: float = 12.0, lateral_g: float = 0.4):
    """A state of a steady-looking left turn at ``lateral_g`` (yaw rate a_y / u, roll at its static
    value, the front axles' slip from the single-track kinematics): a test point, not an equilibrium."""
    p = params.numeric()
    x = model.initial_state(speed_mps)
    ay = lateral_g * 9.80665
    x[model.YAW_RATE] = ay / speed_mps
    h, ms = p.sprung_cg_above_roll_axis_m, p.sprung_mass_kg
    x[model.ROLL_ANGLE] = ms * h * ay / (p.axle_roll_stiffness_nm_per_rad.sum() - ms * 9.80665 * h)
    u = np.zeros(model.N_INPUTS)
    u[model.ROAD_WHEEL_ANGLE] = 0.09
    return x, u, p


def residuals(params, x, u, p) -> list[tuple[float, float]]:
    """(fixed-point residual [N], roll-centre term [N]) per axle at the model's final loads."""
    y = model.outputs(0.0, x, u, p)
    out = []
    c = p.mf_coefficients
    for i, a in enumerate(params.axles):
        transfer = y[model.OUT_AXLE_TRANSFER_0 + i]
        elastic = (a.roll_stiffness_nm_per_rad * x[model.ROLL_ANGLE]) / a.track_m
        alpha = y[model.OUT_AXLE_SLIP_0 + i]
        half = 0.5 * p.axle_static_load_n[i]
        fy = mf_force(alpha, half - transfer, c, p.road_friction_scale) - mf_force(
            -alpha, half + transfer, c, p.road_friction_scale)
        roll_centre = p.roll_centre_height_m * fy / a.track_m
        out.append((abs(transfer - (elastic + roll_centre)), abs(roll_centre)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=200_000)
    args = parser.parse_args()
    params = vehicle.with_options(vehicle.load_preset(BOXER), **{"tyre.relaxation_enabled": False})
    x, u, p = turn_state(params)
    dx = np.zeros(model.N_STATES)
    y = np.zeros(model.N_OUTPUTS)
    _loop(x, u, p, dx, y, 10)
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        _loop(x, u, p, dx, y, args.calls)
        best = min(best, (time.perf_counter() - t0) / args.calls)
    print(f"vehicle derivative (8x8, roll and MF tyres on): {best * 1e9:.0f} ns per call, best of 5 x {args.calls}")
    for i, (res, rc) in enumerate(residuals(params, x, u, p)):
        print(f"axle {i + 1}: load-transfer residual {res:.3e} N, roll-centre term {rc:.1f} N, ratio {res / rc:.2e}")


if __name__ == "__main__":
    main()
