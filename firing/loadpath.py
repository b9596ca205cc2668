"""Load path: recoil force at the trunnion to forces and moments at the vehicle CG (DESIGN.md §5).

Rigid-body statics, hull axes (x forward, y left, z up), recoil force ``F_r`` >= 0 rearward along
the bore::

    F_x = -F_r cos(el) cos(az),  F_y = -F_r cos(el) sin(az),  F_z = -F_r sin(el)
    M = P x F  with P = (x_t, y_t, z_t) the trunnion from the CG

The result array is ordered as :data:`LOAD_NAMES`.
"""

from __future__ import annotations

import math

import numpy as np

from firing.recoil import recoil_force
from firing.turret import trunnion_position, turret_angles
from scenarios.core.jit import kernel, njit

FX = 0
FY = 1
FZ = 2
MX = 3
MY = 4
MZ = 5
LOAD_NAMES = ("fx_n", "fy_n", "fz_n", "mx_nm", "my_nm", "mz_nm")


@kernel
def cg_loads_into(recoil_n, azimuth_rad, elevation_rad, px_m, py_m, pz_m, out):
    """Write the forces (N) and moments (N*m) at the CG from the recoil force at trunnion P into
    ``out`` (6 entries, :data:`LOAD_NAMES`); no allocation, for per-tick use in compiled loops."""
    horizontal = recoil_n * math.cos(elevation_rad)
    fx = -horizontal * math.cos(azimuth_rad)
    fy = -horizontal * math.sin(azimuth_rad)
    fz = -recoil_n * math.sin(elevation_rad)
    out[FX] = fx
    out[FY] = fy
    out[FZ] = fz
    out[MX] = py_m * fz - pz_m * fy
    out[MY] = pz_m * fx - px_m * fz
    out[MZ] = px_m * fy - py_m * fx


@njit
def cg_loads(recoil_n, azimuth_rad, elevation_rad, px_m, py_m, pz_m):
    """Forces (N) and moments (N*m) at the CG from the recoil force at trunnion P."""
    out = np.empty(6)
    cg_loads_into(recoil_n, azimuth_rad, elevation_rad, px_m, py_m, pz_m, out)
    return out


@njit
def firing_loads(t, heading_rad, recoil, turret):
    """CG loads at time ``t`` from a :class:`firing.recoil.RecoilNumeric` shot train and a
    :class:`firing.turret.TurretNumeric` (hull heading needed by a stabilised turret)."""
    out = np.empty(6)
    firing_loads_into(t, heading_rad, recoil, turret, out)
    return out


@kernel
def firing_loads_into(t, heading_rad, recoil, turret, out):
    """:func:`firing_loads` written into ``out``; returns the recoil force (N) at ``t``.

    Between shots (force exactly 0) every load is 0 and the turret is not evaluated.
    """
    force = recoil_force(t, recoil)
    if force == 0.0:
        out[:] = 0.0
        return 0.0
    az, el = turret_angles(t, heading_rad, turret)
    px, py, pz = trunnion_position(az, turret)
    cg_loads_into(force, az, el, px, py, pz, out)
    return force
