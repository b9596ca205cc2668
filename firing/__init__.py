"""Gun recoil loads, turret kinematics and the load path to the vehicle CG.

Public API: the catalogue (:func:`list_guns`, :func:`load_gun`, :class:`GunParams`), recoil
sources (:func:`pulse_recoil`, :func:`mechanism_recoil`, :func:`load_measured_recoil`,
:func:`table_recoil`, :func:`burst_times`), turret modes (:func:`fixed_turret`,
:func:`scheduled_turret`, :func:`stabilised_turret`, :func:`geometry`) and the compiled
:func:`recoil_force`, :func:`turret_angles`, :func:`cg_loads`, :func:`firing_loads`.
"""

from firing.catalogue import (
    GunParams,
    RecoilMechanismParams,
    list_guns,
    load_gun,
    load_gun_with_sources,
)
from firing.loadpath import LOAD_NAMES, cg_loads, firing_loads
from firing.recoil import (
    MechanismResult,
    RecoilNumeric,
    burst_times,
    gas_force,
    load_measured_recoil,
    mechanism_recoil,
    pulse_recoil,
    recoil_force,
    solve_mechanism,
    table_recoil,
)
from firing.turret import (
    TurretGeometry,
    TurretNumeric,
    fixed_turret,
    geometry,
    scheduled_turret,
    stabilised_turret,
    trunnion_position,
    turret_angles,
)

__all__ = [
    "LOAD_NAMES", "GunParams", "MechanismResult", "RecoilMechanismParams", "RecoilNumeric",
    "TurretGeometry", "TurretNumeric", "burst_times", "cg_loads", "firing_loads", "fixed_turret",
    "gas_force", "geometry", "list_guns", "load_gun", "load_gun_with_sources",
    "load_measured_recoil", "mechanism_recoil", "pulse_recoil", "recoil_force",
    "scheduled_turret", "solve_mechanism", "stabilised_turret", "table_recoil",
    "trunnion_position", "turret_angles",
]
