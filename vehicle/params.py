"""Vehicle parameters: frozen pydantic models, preset files, and the numeric tuple for numba.

Every preset is a YAML file in ``vehicle/presets`` whose values carry their source; it is read with
:func:`scenarios.core.parameters.load_sourced_yaml`. The Magic Formula coefficient set is a separate file
in ``vehicle/presets/tyres`` named by the preset (``tyre.coefficients: <set name>``).

Coordinates: x forward, y left, z up (ISO 8855), origin at the vehicle CG on the ground-plane
projection for heights (all heights are above ground). Axle positions ``x_m`` are signed distances
from the CG, positive forward, front axle first.
"""

from __future__ import annotations

import difflib
import functools
import math
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from pydantic import Field, ValidationError, model_validator

from scenarios.core.parameters import (
    FrozenParams,
    ParameterError,
    Range,
    check_ranges,
    load_sourced_yaml,
    mutable_dump,
    set_dotted,
    validate_model,
)
from vehicle import tyre as _tyre

PRESET_DIR = Path(__file__).resolve().parent / "presets"
TYRE_DIR = PRESET_DIR / "tyres"

#: Standard gravity (m/s^2), CGPM 1901 conventional value.
GRAVITY_M_S2 = 9.80665

#: Relative tolerance between an axle's linear cornering stiffness and the Magic Formula slope at
#: its static load, checked when the Magic Formula tyre is selected: the linear model used for
#: control design must describe the nonlinear plant near straight running (1 % is below the
#: spread of tyre data and above the 4-digit rounding of preset values).
STIFFNESS_CONSISTENCY_RTOL = 0.01

MAX_AXLES = 5

#: Plausibility ranges of a wheeled vehicle (a value outside is a unit or typing error), with their sources.
VEHICLE_RANGES: dict[str, Range] = {
    "mass_kg": (1_000.0, 100_000.0, "light 4x4s weigh about 2.4 t, the Boxer-like 8x8 36.8 t (DESIGN.md "
                "section 4); the heaviest wheeled vehicles stay under 100 t"),
    "yaw_inertia_kgm2": (500.0, 2.0e6, "the Boxer-like 8x8 has 2.16e5 kg m^2 (DESIGN.md section 4); the bounds "
                         "follow from the mass range and a yaw radius of gyration of 0.7-4.5 m"),
    "cg_height_m": (0.3, 3.0, "the Boxer-like 8x8's CG is about 1.5 m high (DESIGN.md section 4); a wheeled "
                    "vehicle's CG lies between its axle height and its roof"),
}
#: yaw radius of gyration sqrt(I_z/m) [m]: a uniform hull of length L has L/sqrt(12), 1.2 m for a 4 m 4x4,
#: 3.5 m for a 12 m vehicle; the Boxer-like 8x8 has 2.4 m (DESIGN.md section 4)
YAW_GYRATION_RANGE_M: Range = (0.7, 4.5, "a uniform hull of 2.5-15 m length; the Boxer-like 8x8 has 2.4 m "
                                         "(DESIGN.md section 4)")
TYRE_RANGES: dict[str, Range] = {
    "relaxation_length_m": (0.05, 3.0, "of the order of the tyre radius to twice it (DESIGN.md section 4): "
                            "0.5-1 m for the 0.5 m heavy tyre"),
    "nominal_load_scale": (0.2, 5.0, "PAC2002 LFZO scales the fit's 21.7 kN nominal load (DESIGN.md section 4) "
                           "to wheel loads of about 4-110 kN"),
    "cornering_stiffness_scale": (0.5, 2.0, "PAC2002 LKY: tyre-to-tyre, wear and pressure spread of a heavy "
                                  "tyre's cornering stiffness is some tens of percent, a factor two is a "
                                  "different tyre"),
}
ROLL_RANGES: dict[str, Range] = {
    "sprung_roll_inertia_kgm2": (100.0, 1.0e6, "the presets' 7.4e3-3.4e4 kg m^2 for 11-33 t sprung masses, "
                                 "scaled over the vehicle mass range"),
    "sprung_cg_height_m": (0.3, 3.0, "as the vehicle's CG height"),
    "roll_centre_height_m": (0.0, 2.5, "at or above the ground, below the sprung CG (presets 0.5-0.6 m)"),
}
AXLE_RANGES: dict[str, Range] = {
    "x_m": (-10.0, 10.0, "wheeled vehicles are at most about 12 m long (the Stryker is 6.95 m, DESIGN.md "
            "section 4)"),
    "cornering_stiffness_n_per_rad": (1.0e4, 5.0e6, "two heavy tyres give about 386 kN/rad at 21.7 kN "
                                      "(DESIGN.md section 4), two car tyres about 100 kN/rad"),
    "track_m": (1.0, 4.0, "the Boxer-like 8x8's track is 2.58 m (DESIGN.md section 4); road vehicles are at "
                "most 2.55-3 m wide"),
    "roll_stiffness_nm_per_rad": (0.0, 1.0e8, "the presets' 0.6-1.0 MN m/rad per axle, a hundred times more"),
    "roll_damping_nms_per_rad": (0.0, 1.0e7, "the presets' 53-100 kN m s/rad per axle, a hundred times more"),
}


class MagicFormulaCoefficients(FrozenParams):
    """PAC2002 lateral and aligning coefficients of one tyre (dimensionless unless a unit is named).

    The camber coefficients are part of the published set and kept for completeness; at zero
    camber they do not enter the model.
    """

    fnomin_n: float = Field(gt=0)
    unloaded_radius_m: float = Field(gt=0)
    fz_min_n: float = Field(gt=0)
    fz_max_n: float = Field(gt=0)
    pcy1: float = Field(gt=0)
    pdy1: float
    pdy2: float
    pey1: float
    pey2: float
    pey3: float
    pky1: float
    pky2: float = Field(gt=0)
    pky3: float
    phy1: float
    phy2: float
    pvy1: float
    pvy2: float
    qbz1: float
    qbz2: float
    qbz3: float
    qbz4: float
    qbz5: float
    qbz9: float
    qbz10: float
    qcz1: float = Field(gt=0)
    qdz1: float
    qdz2: float
    qdz3: float
    qdz4: float
    qdz6: float
    qdz7: float
    qdz8: float
    qdz9: float
    qez1: float
    qez2: float
    qez3: float
    qez4: float
    qez5: float
    qhz1: float
    qhz2: float
    qhz3: float
    qhz4: float

    @model_validator(mode="after")
    def _check(self) -> MagicFormulaCoefficients:
        if self.fz_min_n >= self.fz_max_n:
            raise ValueError("fz_min_n must be below fz_max_n")
        if self.pdy1 == 0.0 or self.pky1 == 0.0:
            raise ValueError("pdy1 and pky1 must be non-zero")
        return self


@functools.cache
def load_tyre_coefficients(name: str) -> tuple[MagicFormulaCoefficients, dict[str, str]]:
    """Load the coefficient set ``vehicle/presets/tyres/<name>.yaml`` (cached; frozen result)."""
    path = TYRE_DIR / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in TYRE_DIR.glob("*.yaml"))
        raise ParameterError(f"tyre coefficient set {name!r}: unknown; available: {', '.join(known)}")
    return load_sourced_yaml(path, MagicFormulaCoefficients)


class TyreParams(FrozenParams):
    """Tyre model selection and the values shared by all tyres of the vehicle."""

    model: Literal["linear", "magic_formula"]
    coefficient_set: str = Field(description="file stem in vehicle/presets/tyres")
    coefficients: MagicFormulaCoefficients
    nominal_load_scale: float = Field(gt=0, description="PAC2002 LFZO: FNOMIN is scaled by it")
    road_friction_scale: float = Field(gt=0, le=2.0, description="PAC2002 LMUY (1 = dry road of the fit)")
    relaxation_length_m: float = Field(gt=0)
    relaxation_enabled: bool
    cornering_stiffness_scale: float = Field(
        default=1.0, gt=0, description="PAC2002 LKY: the Magic Formula's cornering stiffness K_y is scaled by it"
    )

    @model_validator(mode="after")
    def _plausible(self) -> TyreParams:
        check_ranges(self, TYRE_RANGES)
        return self

    @model_validator(mode="before")
    @classmethod
    def _resolve_set(cls, data: Any) -> Any:
        if isinstance(data, dict) and "coefficients" not in data and isinstance(data.get("coefficient_set"), str):
            return {**data, "coefficients": load_tyre_coefficients(data["coefficient_set"])[0]}
        return data

    def coefficient_array(self) -> np.ndarray:
        """The coefficients as the flat float64 array of layout ``vehicle.tyre.MF_*``."""
        c = self.coefficients
        values = {name: getattr(c, name) for name in _tyre.MF_COEFF_NAMES if name != "lfzo"}
        values["lfzo"] = self.nominal_load_scale
        values["pky1"] = c.pky1 * self.cornering_stiffness_scale  # K_y is proportional to PKY1: LKY
        return np.array([float(values[name]) for name in _tyre.MF_COEFF_NAMES], dtype=np.float64)


class RollParams(FrozenParams):
    """Roll degree of freedom of the sprung mass about a horizontal roll axis."""

    enabled: bool
    sprung_mass_kg: float = Field(gt=0)
    sprung_roll_inertia_kgm2: float = Field(gt=0, description="about the sprung-mass CG, x axis")
    sprung_cg_height_m: float = Field(gt=0)
    roll_centre_height_m: float = Field(ge=0)

    @model_validator(mode="after")
    def _check(self) -> RollParams:
        check_ranges(self, ROLL_RANGES)
        if self.roll_centre_height_m >= self.sprung_cg_height_m:
            raise ValueError("roll_centre_height_m must be below sprung_cg_height_m")
        return self


class AxleParams(FrozenParams):
    """One axle (two tyres). ``steer_ratio`` is road-wheel angle per actuator road-wheel angle."""

    x_m: float
    cornering_stiffness_n_per_rad: float = Field(gt=0, description="whole axle, linear tyre")
    steer_ratio: float = Field(ge=-1.5, le=1.5)
    track_m: float = Field(gt=0)
    roll_stiffness_nm_per_rad: float = Field(ge=0)
    roll_damping_nms_per_rad: float = Field(ge=0)

    @model_validator(mode="after")
    def _plausible(self) -> AxleParams:
        check_ranges(self, AXLE_RANGES)
        return self


class VehicleParams(FrozenParams):
    """A multi-axle yaw-plane vehicle (2 to 5 axles, front first).

    In a preset an axle gives either ``steer_ratio`` explicitly or ``ackermann: true``; the latter
    sets ``steer_ratio = (x_i - x_c)/(x_1 - x_c)`` from ``ackermann_turn_centre_x_m`` (x_c, from the
    CG), so that all steered wheels point at one turn centre on the line x = x_c.
    """

    name: str
    mass_kg: float = Field(gt=0)
    yaw_inertia_kgm2: float = Field(gt=0)
    cg_height_m: float = Field(gt=0)
    ackermann_turn_centre_x_m: float | None = None
    axles: tuple[AxleParams, ...]
    tyre: TyreParams
    roll: RollParams

    @model_validator(mode="before")
    @classmethod
    def _ackermann(cls, data: Any) -> Any:
        if not isinstance(data, dict) or not isinstance(data.get("axles"), (list, tuple)):
            return data
        axles = [dict(a) if isinstance(a, dict) else a for a in data["axles"]]
        x_c = data.get("ackermann_turn_centre_x_m")
        for i, axle in enumerate(axles):
            if not isinstance(axle, dict) or "ackermann" not in axle:
                continue
            flag = axle.pop("ackermann")
            if flag is not True:
                raise ValueError(f"axles.{i}.ackermann: must be true (or give steer_ratio instead)")
            if "steer_ratio" in axle:
                raise ValueError(f"axles.{i}: give either steer_ratio or ackermann, not both")
            if x_c is None:
                raise ValueError(f"axles.{i}.ackermann: needs ackermann_turn_centre_x_m")
            x1, xi = axles[0].get("x_m"), axle.get("x_m")
            if not all(isinstance(v, (int, float)) for v in (x1, xi, x_c)) or x1 == x_c:
                raise ValueError(f"axles.{i}.ackermann: needs numeric x_m and x_m(axle 0) != turn centre")
            axle["steer_ratio"] = (xi - x_c) / (x1 - x_c)
        return {**data, "axles": axles}

    @model_validator(mode="after")
    def _check(self) -> VehicleParams:
        check_ranges(self, VEHICLE_RANGES)
        gyration = math.sqrt(self.yaw_inertia_kgm2 / self.mass_kg)
        low, high, why = YAW_GYRATION_RANGE_M
        if not low <= gyration <= high:
            raise ValueError(f"yaw_inertia_kgm2: radius of gyration sqrt(I_z/m) = {gyration:.3g} m is outside the "
                             f"plausible range {low:g} to {high:g} m ({why})")
        n = len(self.axles)
        if not 2 <= n <= MAX_AXLES:
            raise ValueError(f"axles: 2 to {MAX_AXLES} axles supported, got {n}")
        xs = [a.x_m for a in self.axles]
        if any(b >= a for a, b in zip(xs, xs[1:], strict=False)):
            raise ValueError("axles: x_m must decrease strictly from the front axle to the rear")
        if not any(a.steer_ratio == 1.0 for a in self.axles):
            raise ValueError("axles: one axle must be the actuated axle (steer_ratio 1)")
        if not xs[0] > 0.0 > xs[-1]:
            raise ValueError("axles: the CG must lie between the front and the rear axle")
        if self.roll.sprung_mass_kg >= self.mass_kg:
            raise ValueError("roll.sprung_mass_kg: must be below mass_kg")
        loads = static_axle_loads(self)
        for i, load in enumerate(loads):
            if load <= 0.0:
                raise ValueError(f"axles.{i}: static load {load:.0f} N is not positive")
        if self.roll.enabled:
            k_total = sum(a.roll_stiffness_nm_per_rad for a in self.axles)
            h = self.roll.sprung_cg_height_m - self.roll.roll_centre_height_m
            if k_total <= self.roll.sprung_mass_kg * GRAVITY_M_S2 * h:
                raise ValueError("axles: total roll stiffness must exceed m_s*g*h (roll-unstable)")
        if self.tyre.model == "magic_formula":
            c = _tyre.symmetrised(self.tyre.coefficient_array())
            for i, (axle, load) in enumerate(zip(self.axles, loads, strict=True)):
                mf_c, _ = _tyre.axle_slopes(load, c, self.tyre.road_friction_scale)
                lin = axle.cornering_stiffness_n_per_rad
                if abs(lin - mf_c) > STIFFNESS_CONSISTENCY_RTOL * mf_c:
                    raise ValueError(
                        f"axles.{i}.cornering_stiffness_n_per_rad: {lin:.5g} differs from the Magic "
                        f"Formula slope {mf_c:.5g} at the static load {load:.5g} N by more than "
                        f"{STIFFNESS_CONSISTENCY_RTOL:.0%} (scale the tyre by tyre.cornering_stiffness_scale "
                        "instead; a mass or axle override re-derives the stiffness)"
                    )
        return self

    def numeric(self) -> VehicleNumeric:
        """The parameters as the numba-compatible :class:`VehicleNumeric` (build once per run)."""
        return to_numeric(self)


def static_axle_loads(params: VehicleParams) -> np.ndarray:
    """Static vertical load of each axle (N, both tyres).

    Two axles: exact statics. More axles are statically indeterminate; the loads follow from the
    assumption of equal vertical axle stiffness and a rigid hull, which makes the load linear in
    x: ``F_i = a + b*x_i`` with ``sum F_i = m*g`` and ``sum F_i*x_i = 0``.
    """
    return axle_loads_n(params.mass_kg, np.array([a.x_m for a in params.axles], dtype=np.float64))


def axle_loads_n(mass_kg: float, axle_x_m: np.ndarray) -> np.ndarray:
    """:func:`static_axle_loads` of a vehicle of ``mass_kg`` with axles at ``axle_x_m`` (from the CG, m)."""
    x = np.asarray(axle_x_m, dtype=np.float64)
    n = x.size
    weight = mass_kg * GRAVITY_M_S2
    a, b = np.linalg.solve(np.array([[n, x.sum()], [x.sum(), (x * x).sum()]]), np.array([weight, 0.0]))
    return a + b * x


class VehicleNumeric(NamedTuple):
    """Flat parameters for the compiled model (floats and 1-D float64 arrays, one entry per axle).

    Flags are floats (1.0 on, 0.0 off): ``tyre_model`` 0 linear, 1 Magic Formula.
    """

    mass_kg: float
    yaw_inertia_kgm2: float
    cg_height_m: float
    gravity_m_s2: float
    tyre_model: float
    relaxation_enabled: float
    roll_enabled: float
    road_friction_scale: float
    relaxation_length_m: float
    sprung_mass_kg: float
    roll_inertia_about_axis_kgm2: float
    sprung_cg_above_roll_axis_m: float
    roll_centre_height_m: float
    wheels_on_actuated_axle: float
    axle_x_m: np.ndarray
    axle_steer_ratio: np.ndarray
    axle_cornering_stiffness_n_per_rad: np.ndarray
    axle_aligning_stiffness_nm_per_rad: np.ndarray
    axle_static_load_n: np.ndarray
    axle_track_m: np.ndarray
    axle_roll_stiffness_nm_per_rad: np.ndarray
    axle_roll_damping_nms_per_rad: np.ndarray
    mf_coefficients: np.ndarray


def to_numeric(params: VehicleParams) -> VehicleNumeric:
    """Build the :class:`VehicleNumeric` of ``params``.

    The vehicle uses the symmetrised coefficient set (:func:`vehicle.tyre.symmetrised`: no
    ply-steer/conicity offsets). The linear tyre's aligning stiffness of each axle is the Magic
    Formula slope at the static load, so both tyre models give the same aligning moment near
    straight running.
    """
    loads = static_axle_loads(params)
    c = _tyre.symmetrised(params.tyre.coefficient_array())
    mu = params.tyre.road_friction_scale
    aligning = np.array([_tyre.axle_slopes(load, c, mu)[1] for load in loads], dtype=np.float64)
    r = params.roll
    h = r.sprung_cg_height_m - r.roll_centre_height_m
    arr = lambda name: np.array([getattr(a, name) for a in params.axles], dtype=np.float64)  # noqa: E731
    return VehicleNumeric(
        mass_kg=float(params.mass_kg),
        yaw_inertia_kgm2=float(params.yaw_inertia_kgm2),
        cg_height_m=float(params.cg_height_m),
        gravity_m_s2=GRAVITY_M_S2,
        tyre_model=1.0 if params.tyre.model == "magic_formula" else 0.0,
        relaxation_enabled=1.0 if params.tyre.relaxation_enabled else 0.0,
        roll_enabled=1.0 if r.enabled else 0.0,
        road_friction_scale=float(mu),
        relaxation_length_m=float(params.tyre.relaxation_length_m),
        sprung_mass_kg=float(r.sprung_mass_kg),
        roll_inertia_about_axis_kgm2=float(r.sprung_roll_inertia_kgm2 + r.sprung_mass_kg * h * h),
        sprung_cg_above_roll_axis_m=float(h),
        roll_centre_height_m=float(r.roll_centre_height_m),
        wheels_on_actuated_axle=2.0,
        axle_x_m=arr("x_m"),
        axle_steer_ratio=arr("steer_ratio"),
        axle_cornering_stiffness_n_per_rad=arr("cornering_stiffness_n_per_rad"),
        axle_aligning_stiffness_nm_per_rad=aligning,
        axle_static_load_n=np.asarray(loads, dtype=np.float64),
        axle_track_m=arr("track_m"),
        axle_roll_stiffness_nm_per_rad=arr("roll_stiffness_nm_per_rad"),
        axle_roll_damping_nms_per_rad=arr("roll_damping_nms_per_rad"),
        mf_coefficients=c,
    )


def list_presets() -> list[str]:
    """Names of the vehicle presets shipped in ``vehicle/presets``."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def preset_path(name: str) -> Path:
    """Path of preset ``name``; :class:`ParameterError` (with a close match) if unknown."""
    known = list_presets()
    if name not in known:
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParameterError(f"vehicle preset {name!r}: unknown{hint}; available: {', '.join(known)}")
    return PRESET_DIR / f"{name}.yaml"


def load_preset_with_sources(name: str) -> tuple[VehicleParams, dict[str, str]]:
    """Load preset ``name``; returns (frozen parameters, source of every value by field path)."""
    params, sources = load_sourced_yaml(preset_path(name), VehicleParams)
    _, tyre_sources = load_tyre_coefficients(params.tyre.coefficient_set)
    sources.update({f"tyre.coefficients.{k}": v for k, v in tyre_sources.items()})
    return params, sources


def load_preset(name: str) -> VehicleParams:
    """Load preset ``name`` as frozen :class:`VehicleParams`; errors are :class:`ParameterError`."""
    return load_preset_with_sources(name)[0]


def with_options(params: VehicleParams, **changes: Any) -> VehicleParams:
    """A re-validated copy with top-level or dotted fields changed.

    Example: ``with_options(p, **{"tyre.model": "linear", "roll.enabled": True})``.
    Unknown fields and bad values raise :class:`ParameterError` naming the field.
    """
    data = mutable_dump(params)
    for dotted, value in changes.items():
        set_dotted(data, dotted, value, whole_groups=True)
    return validate_model(VehicleParams, data, params.name)


#: override keys after which the linear axle stiffnesses no longer match the Magic Formula tyre
_STIFFNESS_INPUTS = ("mass_kg", "tyre.nominal_load_scale", "tyre.cornering_stiffness_scale")


def _changes_stiffness_inputs(key: str) -> bool:
    return key in _STIFFNESS_INPUTS or key.startswith("tyre.coefficients.") or (
        key.startswith("axles.") and key.endswith(".x_m"))


def consistent_overrides(params: VehicleParams, overrides: dict[str, Any]) -> dict[str, Any]:
    """``overrides`` (dotted field: value) plus the values that follow from them, so the result is one vehicle.

    - ``mass_kg`` scales the sprung mass and its roll inertia by the same factor (the unsprung mass is
      a fixed share of the vehicle), unless the override names them;
    - with the Magic Formula tyre, a new mass, axle position or tyre (coefficients, ``nominal_load_scale``,
      ``cornering_stiffness_scale``; an override does not re-read ``tyre.coefficient_set``) sets each
      axle's linear cornering stiffness to the tyre's slope at the new static load
      (:func:`vehicle.tyre.axle_slopes`), unless the override names that axle's stiffness, so the linear
      model the controllers are designed on describes the plant near straight running.
    Keys are not checked here (:func:`with_options` and the scenario's override path name unknown ones).
    """
    out = dict(overrides)
    mass = out.get("mass_kg", params.mass_kg)
    low, high, _ = VEHICLE_RANGES["mass_kg"]
    if not (isinstance(mass, (int, float)) and low <= mass <= high):
        return out  # the implausible mass is what the overrides' validation reports
    if "mass_kg" in out:
        ratio = float(mass) / params.mass_kg
        out.setdefault("roll.sprung_mass_kg", params.roll.sprung_mass_kg * ratio)
        out.setdefault("roll.sprung_roll_inertia_kgm2", params.roll.sprung_roll_inertia_kgm2 * ratio)
    if params.tyre.model != "magic_formula" and out.get("tyre.model", params.tyre.model) != "magic_formula":
        return out
    if not any(_changes_stiffness_inputs(k) for k in overrides):
        return out
    tyre_changes = {k[len("tyre."):]: v for k, v in out.items() if k.startswith("tyre.")}
    try:
        data = mutable_dump(params.tyre)
        for dotted, value in tyre_changes.items():
            set_dotted(data, dotted, value)
        tyre = TyreParams.model_validate(data)
        x = np.array([float(out.get(f"axles.{i}.x_m", a.x_m)) for i, a in enumerate(params.axles)])
        loads = axle_loads_n(float(mass), x)
    except (ParameterError, ValidationError, TypeError, ValueError):
        return out  # the bad value is reported when the overrides are applied
    c = _tyre.symmetrised(tyre.coefficient_array())
    for i, load in enumerate(loads):
        if load > 0.0:
            out.setdefault(f"axles.{i}.cornering_stiffness_n_per_rad",
                           _tyre.axle_slopes(float(load), c, tyre.road_friction_scale)[0])
    return out

