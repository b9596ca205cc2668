"""Firing-scenario YAML: the pydantic schema, loading with one-line errors, and unit conversion.

A scenario file is plain YAML (no sources: the presets it names carry them). Unknown keys are
rejected, numbers are strict (a quoted ``"40"`` is not a speed), and every error names the field
path, e.g. ``manoeuvre.lane_change.offset_m: Input should be a valid number``. Human units appear
only in field names that say so (``speed_km_h``, ``*_deg``, ``*_deg_s``); :mod:`scenarios.runtime.resolve`
converts them to SI once.
"""

from __future__ import annotations

import difflib
import typing
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from scenarios.core.parameters import ParameterError, read_yaml_mapping

SCHEMA_VERSION = 1
LIBRARY_DIR = Path(__file__).resolve().parents[1] / "library"

#: built-in variants: (feedback design, feedforward on, actuator or None = the scenario's).
#: Feedback None: the design named by the FOMA preset's ``feedforward.feedback``; ``preview``: the
#: receding-horizon FOMA (with feedforward: the fire control's schedule previewed).
BUILTIN_VARIANTS = {
    "driver_only": ("none", False, None),
    "foma_pid": ("pid", False, None),
    "foma_lqr": ("lqr", False, None),
    "foma_ff": (None, True, None),
    "foma_mpc": ("preview", True, None),
    "ideal_actuator": (None, True, "ideal"),
}
DEFAULT_VARIANTS = tuple(BUILTIN_VARIANTS)


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class VehicleSection(Strict):
    """The vehicle: a preset of ``vehicle/presets`` and values replaced by name."""

    preset: str = Field(description="vehicle preset name (vehicle/presets/NAME.yaml), e.g. 8x8_boxer_like")
    overrides: dict[str, float | int | bool | str] = Field(
        default_factory=dict, description="preset values replaced by name (each within its plausibility range)"
    )


class FrictionChange(Strict):
    """A step of the road's friction at a time."""

    time_s: float = Field(ge=0, description="when the friction changes [s]")
    friction_scale: float = Field(gt=0, le=2.0, description="road.friction_scale from then on")


class RoadSection(Strict):
    """The road's friction over time."""

    friction_scale: float | None = Field(
        default=None, gt=0, le=2.0, description="from t = 0; default: the vehicle preset's value"
    )
    changes: list[FrictionChange] = Field(default_factory=list, description="friction steps, time_s increasing")

    @model_validator(mode="after")
    def _increasing(self) -> RoadSection:
        times = [c.time_s for c in self.changes]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError("changes: time_s must increase strictly")
        return self


class Straight(Strict):
    """Manoeuvre: drive straight along the X axis."""

    kind: Literal["straight"] = Field(description="manoeuvre kind")


class LaneChange(Strict):
    """Manoeuvre: one lane change (a smooth lateral offset of the path)."""

    kind: Literal["lane_change"] = Field(description="manoeuvre kind")
    start_m: float = Field(ge=0, description="distance along the path where the change starts [m]")
    length_m: float = Field(gt=0, description="length of the change [m]")
    offset_m: float = Field(ge=-20, le=20, description="lateral offset, positive left [m]")


class DoubleLaneChange(Strict):
    """Manoeuvre: out to an offset, hold, and back."""

    kind: Literal["double_lane_change"] = Field(description="manoeuvre kind")
    start_m: float = Field(ge=0, description="distance along the path where the first change starts [m]")
    change_length_m: float = Field(gt=0, description="length of each change [m]")
    hold_length_m: float = Field(ge=0, description="length held at the offset [m]")
    offset_m: float = Field(ge=-20, le=20, description="lateral offset, positive left [m]")


class ConstantRadius(Strict):
    """Manoeuvre: a straight entry, then a circle."""

    kind: Literal["constant_radius"] = Field(description="manoeuvre kind")
    entry_length_m: float = Field(ge=0, description="straight before the turn [m]")
    radius_m: float = Field(ge=10, le=10000, description="turn radius [m]")
    direction: Literal["left", "right"] = Field(description="turn direction")


class SteerStep(Strict):
    """Manoeuvre: open loop, a step of the road-wheel angle (no path to follow)."""

    kind: Literal["steer_step"] = Field(description="manoeuvre kind")
    time_s: float = Field(ge=0, description="time of the step [s]")
    wheel_angle_deg: float = Field(ge=-30, le=30, description="road-wheel angle after the step, positive left [deg]")


Manoeuvre = Annotated[
    Straight | LaneChange | DoubleLaneChange | ConstantRadius | SteerStep, Field(discriminator="kind")
]


class TurretGeometrySection(Strict):
    """Where the recoil acts: the turret ring centre in the body frame and the trunnion on the turret."""

    ring_centre_x_m: float = Field(ge=-10, le=10, description="ring centre ahead of the centre of mass [m]")
    ring_centre_y_m: float = Field(ge=-5, le=5, description="ring centre to the left of the centre of mass [m]")
    ring_centre_z_m: float = Field(ge=-5, le=5, description="ring centre above the centre of mass [m]")
    trunnion_forward_m: float = Field(ge=-5, le=5, description="trunnion ahead of the ring centre along the gun [m]")
    trunnion_height_m: float = Field(ge=-5, le=5, description="trunnion above the ring centre [m]")


class FixedTurret(Strict):
    """Turret: held at one azimuth relative to the hull."""

    mode: Literal["fixed"] = Field(description="turret mode")
    geometry: TurretGeometrySection = Field(description="turret ring and trunnion")
    azimuth_deg: float = Field(ge=-360, le=360, description="gun azimuth from the hull's nose, positive left [deg]")
    elevation_deg: float = Field(default=0.0, ge=-20, le=85, description="gun elevation [deg]")


class StabilisedTurret(Strict):
    """Turret: stabilised on a world bearing while the hull turns under it."""

    mode: Literal["stabilised"] = Field(description="turret mode")
    geometry: TurretGeometrySection = Field(description="turret ring and trunnion")
    bearing_deg: float = Field(ge=-360, le=360, description="world bearing from the X axis, positive left [deg]")
    elevation_deg: float = Field(default=0.0, ge=-20, le=85, description="gun elevation [deg]")


class TurretCommand(Strict):
    """One point of a turret schedule: the commanded angles from a time on."""

    time_s: float = Field(ge=0, description="time of the command [s]")
    azimuth_deg: float = Field(ge=-360, le=360, description="commanded azimuth from the nose, positive left [deg]")
    elevation_deg: float = Field(ge=-20, le=85, description="commanded elevation [deg]")


class ScheduledTurret(Strict):
    """Turret: slews through a schedule of commands at bounded rates."""

    mode: Literal["scheduled"] = Field(description="turret mode")
    geometry: TurretGeometrySection = Field(description="turret ring and trunnion")
    schedule: list[TurretCommand] = Field(min_length=1, description="commands, in time order")
    azimuth_rate_deg_s: float = Field(gt=0, le=360, description="largest azimuth slew rate [deg/s]")
    elevation_rate_deg_s: float = Field(gt=0, le=360, description="largest elevation rate [deg/s]")


Turret = Annotated[FixedTurret | StabilisedTurret | ScheduledTurret, Field(discriminator="mode")]


class ShotEvent(Strict):
    """One shot or burst."""

    time_s: float = Field(ge=0, description="time of the first round [s]")
    rounds: int = Field(default=1, ge=1, le=1000, description="rounds in the burst")
    # 1 round/min: slower than any gun's sustained fire (the hand-loaded 105 mm class fires 8 a minute,
    # firing/guns/105mm_class.yaml); 10 000: above the fastest rotary cannons (about 6 000 a minute)
    rate_rounds_per_min: float | None = Field(
        default=None, ge=1, le=10000, description="burst rate; default: the gun's rate of fire"
    )
    # 0.5 s: a hang-fire beyond that is no longer the announced shot (the fire-control plan withdraws
    # after its confirmation window, foma_control/MODEL_NOTES.md)
    fire_offset_s: float = Field(
        default=0.0, ge=-0.5, le=0.5,
        description="the rounds leave this long after time_s, the time fire control announced (negative: early)",
    )
    misfire: bool = Field(default=False, description="announced but not fired: no round leaves")


class FiringSection(Strict):
    """The gun, its recoil model and the shots."""

    gun: str = Field(description="gun of firing/guns/NAME.yaml, e.g. 105mm_class")
    recoil_model: Literal["pulse", "mechanism", "table"] = Field(
        description="recoil force: a pulse, the recoil mechanism, or a measured table (table_file)"
    )
    table_file: str | None = Field(
        default=None, description="CSV (time_s|time_ms, force_n|force_kn), relative to the scenario"
    )
    events: list[ShotEvent] = Field(min_length=1, description="shots and bursts")

    @model_validator(mode="after")
    def _table(self) -> FiringSection:
        if (self.recoil_model == "table") != (self.table_file is not None):
            raise ValueError("table_file: required with recoil_model 'table' and only then")
        for i, ev in enumerate(self.events[1:], start=1):
            if ev.fire_offset_s != 0.0 or ev.misfire:
                raise ValueError(f"events.{i}: fire_offset_s and misfire are supported on the first event only "
                                 "(the fire-control plan is confirmed by its first round)")
        return self


class ActuatorSection(Strict):
    """The FOMA actuator: the simulated steering (plant and cascade) or an ideal one."""

    kind: Literal["sil", "ideal"] = Field(description="sil: the steering plant with its cascade; ideal: exact")
    plant_preset: str = Field(default="paper", description="steering plant preset (steering/presets/plant_NAME.yaml)")
    control_preset: str = Field(default="sils", description="cascade preset (steering/presets/control_NAME.yaml)")
    aligning_moment: Literal["whole_steering", "per_wheel"] = Field(
        default="whole_steering",
        description="the aligning moment that loads the steering: all steered wheels' or one wheel's",
    )
    substeps: int = Field(
        default=4, ge=2, le=1000,
        description="RK4 sub-steps of the steering plant per base step (even; checked against steering.numerics)",
    )
    plant_overrides: dict[str, float] = Field(
        default_factory=dict, description="steering plant parameters replaced by name"
    )
    control_overrides: dict[str, float | bool] = Field(
        default_factory=dict, description="cascade settings replaced by dotted path"
    )

    @field_validator("substeps")
    @classmethod
    def _even(cls, v: int) -> int:
        if v % 2:
            raise ValueError("must be even (the vehicle needs the road-wheel angle at mid-step)")
        return v


class PresetSection(Strict):
    """A driver or controller preset and values replaced by name."""

    preset: str = Field(
        default="default",
        description="a bundled preset's name, or a preset file (a name ending in "
        ".yaml/.yml) relative to the scenario file",
    )
    overrides: dict[str, float | int | bool | str] = Field(
        default_factory=dict, description="preset values replaced by (dotted) name"
    )


class ControllersSection(PresetSection):
    """The FOMA controllers' preset, and the vehicle they are designed on."""

    design_vehicle: VehicleSection | None = Field(
        default=None,
        description="the vehicle the controllers' design models (LQR, feedforward plan, intended motion, "
        "actuator load) describe; default: the plant vehicle as the scenario gives it",
    )


class SensorSection(Strict):
    """White measurement noise (standard deviations) on what the driver and the FOMA read."""

    yaw_rate_noise_deg_s: float = Field(default=0.0, ge=0, le=10, description="yaw-rate noise, std [deg/s]")
    heading_noise_deg: float = Field(default=0.0, ge=0, le=10, description="heading noise, std [deg]")
    lateral_velocity_noise_m_s: float = Field(default=0.0, ge=0, le=5,
                                              description="lateral velocity noise, std [m/s]")
    position_noise_m: float = Field(default=0.0, ge=0, le=10, description="position noise, std [m]")


class MetricsSection(Strict):
    """Settings of the metrics."""

    yaw_rate_settling_band_deg_s: float = Field(
        default=0.1, gt=0, le=10, description="band of the yaw-rate settling time after the shot [deg/s]"
    )


class VariantSpec(Strict):
    """A variant of one's own: feedback design, feedforward, actuator."""

    name: str = Field(pattern=r"^[A-Za-z0-9_\-]+$", description="variant name (table rows, trace files)")
    feedback: Literal["none", "pid", "lqr", "preview"] = Field(
        description="outer yaw-rejection feedback (preview: the receding-horizon FOMA)")
    feedforward: bool = Field(default=False, description="add the fire-control feedforward (preview: the "
                                                          "announced shots previewed)")
    actuator: Literal["sil", "ideal"] | None = Field(default=None, description="default: the scenario's")


class Scenario(Strict):
    """One firing scenario, as written in YAML."""

    schema_version: int = Field(description=f"scenario file format; this foma reads {SCHEMA_VERSION}",
                                json_schema_extra={"const": SCHEMA_VERSION})
    name: str = Field(pattern=r"^[A-Za-z0-9_\-]+$", description="scenario name (default output folder out/NAME)")
    description: str = Field(default="", description="free text; foma list shows its first line")
    vehicle: VehicleSection = Field(description="vehicle preset and overrides")
    speed_km_h: float = Field(gt=0, le=120, description="constant forward speed [km/h]")
    road: RoadSection = Field(default_factory=RoadSection, description="road friction over time")
    manoeuvre: Manoeuvre = Field(description="the path the driver follows, by kind")
    turret: Turret = Field(description="turret geometry and pointing, by mode")
    firing: FiringSection = Field(description="gun, recoil model and shots")
    actuator: ActuatorSection = Field(description="the FOMA actuator")
    driver: PresetSection = Field(default_factory=PresetSection, description="driver model preset")
    controllers: ControllersSection = Field(default_factory=ControllersSection,
                                            description="FOMA controllers preset and design vehicle")
    sensors: SensorSection = Field(default_factory=SensorSection, description="measurement noise")
    metrics: MetricsSection = Field(default_factory=MetricsSection, description="metric settings")
    variants: list[str | VariantSpec] = Field(
        default_factory=lambda: list(DEFAULT_VARIANTS),
        description=f"built-in names ({', '.join(BUILTIN_VARIANTS)}) or variants of one's own",
    )
    duration_s: float = Field(gt=0, le=600, description="simulated time [s]")
    base_step_s: float = Field(default=1e-3, gt=0, le=0.01, description="loop period [s]")
    vehicle_integration: Literal["multirate", "every_tick"] = Field(
        default="multirate",
        description="the vehicle's RK4 step: multirate: the gcd of the driver and FOMA "
        "periods, one base step over recoil pulses, before road-friction changes and at the end; every_tick: one "
        "base step throughout (the HIL rig always)",
    )
    seed: int = Field(ge=0, le=2**63 - 1, description="seed of the sensor noise")

    @field_validator("schema_version")
    @classmethod
    def _version(cls, v: int) -> int:
        if v != SCHEMA_VERSION:
            raise ValueError(f"unsupported schema version {v} (this foma reads {SCHEMA_VERSION})")
        return v

    @field_validator("variants")
    @classmethod
    def _variants(cls, v: list) -> list:
        if not v:
            raise ValueError("at least one variant")
        names = []
        for i, item in enumerate(v):
            if isinstance(item, str):
                if item not in BUILTIN_VARIANTS:
                    close = difflib.get_close_matches(item, list(BUILTIN_VARIANTS), n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    raise ValueError(f"[{i}] unknown variant {item!r}{hint}; built-in: {', '.join(BUILTIN_VARIANTS)}")
                names.append(item)
            else:
                names.append(item.name)
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"duplicate variant name(s) {dup}")
        return v


def models_in(annotation):
    """Every pydantic model class inside a field annotation (unions, lists, optionals)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        yield annotation
    for arg in typing.get_args(annotation):
        yield from models_in(arg)


def field_vocabulary(model: type[BaseModel], out: set[str]) -> set[str]:
    """Add every field name of ``model`` and its nested models to ``out`` (for close-match hints)."""
    for name, field in model.model_fields.items():
        out.add(name)
        for sub in models_in(field.annotation):
            if sub is not model:
                field_vocabulary(sub, out)
    return out


_VOCABULARY: set[str] = set()


def _field_hint(name: str) -> str:
    if not _VOCABULARY:
        field_vocabulary(Scenario, _VOCABULARY)
    close = difflib.get_close_matches(name, sorted(_VOCABULARY), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


#: names pydantic puts into an error's location for the member of a union it tried (not field names)
_UNION_MEMBERS = {"str", "VariantSpec"}


def _variant_error(errors: list) -> dict | None:
    """For a variant given as a mapping: the error of the mapping form (not the name form's "a valid string")."""
    first = errors[0]
    loc = first["loc"]
    if len(loc) < 3 or loc[0] != "variants" or loc[2] not in _UNION_MEMBERS:
        return None
    if isinstance(first.get("input"), dict) or loc[2] == "VariantSpec":
        for e in errors:
            if tuple(e["loc"][:3]) == (loc[0], loc[1], "VariantSpec"):
                return e
    return {"type": "variant", "loc": loc[:2],
            "msg": f"expected a built-in variant name ({', '.join(BUILTIN_VARIANTS)}) or a mapping "
                   f"{{name, feedback, feedforward, actuator}}"}


def _misspelt_required(errors: list) -> dict | None:
    """An unknown key beside a missing field of the same mapping that it nearly spells (``speed_kmh`` for
    ``speed_km_h``): the typo is the error to report, not the field it left missing."""
    missing = [e for e in errors if e["type"] == "missing"]
    for extra in (e for e in errors if e["type"] == "extra_forbidden"):
        for m in missing:
            if tuple(m["loc"][:-1]) == tuple(extra["loc"][:-1]) and difflib.get_close_matches(
                    str(extra["loc"][-1]), [str(m["loc"][-1])], n=1):
                return extra
    return None


def format_scenario_error(err: ValidationError) -> str:
    """One line: the first failing field path, the problem, and a close match for unknown keys."""
    errors = err.errors()
    first = _variant_error(errors) or _misspelt_required(errors) or errors[0]
    loc = [str(p) for p in first["loc"] if str(p) not in _UNION_MEMBERS]
    path = ".".join(loc) or "(top level)"
    msg = first["msg"]
    if first["type"] == "extra_forbidden":
        msg = f"unknown key{_field_hint(loc[-1]) if loc else ''}"
    elif first["type"] == "missing":
        msg = "required field missing"
    elif first["type"] == "union_tag_invalid" or first["type"] == "union_tag_not_found":
        msg = first["msg"]
    text = f"{path}: {msg}"
    if first["type"] not in ("missing", "extra_forbidden") and "input" in first:
        shown = repr(first["input"])
        if len(shown) <= 40 and not isinstance(first["input"], dict):
            text += f" (got {shown})"
    return " ".join(text.split())


def parse_scenario(data: dict, source: str) -> Scenario:
    """Validate a scenario mapping; :class:`ParameterError` ``"<source>: <field>: <problem>"``."""
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        raise ParameterError(f"{source}: {format_scenario_error(err)}") from None


def scenario_path(name_or_path: str) -> Path:
    """A file path, or the name of a bundled scenario (``foma list``)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    if path.suffix == "" and path.parent == Path(".") and (LIBRARY_DIR / f"{name_or_path}.yaml").is_file():
        return LIBRARY_DIR / f"{name_or_path}.yaml"
    if not path.exists():
        raise ParameterError(f"{name_or_path}: no such file (bundled scenarios: foma list)")
    raise ParameterError(f"{name_or_path}: not a file")


def load_scenario(name_or_path: str | Path) -> tuple[Scenario, Path]:
    """Read and validate a scenario file; returns (scenario, resolved file path)."""
    path = scenario_path(str(name_or_path))
    data = read_yaml_mapping(path)
    return parse_scenario(data, str(path)), path


def list_library() -> list[tuple[str, str]]:
    """(name, first line of the description) of every bundled scenario."""
    out = []
    for p in sorted(LIBRARY_DIR.glob("*.yaml")):
        try:
            sc, _ = load_scenario(p)
            out.append((p.stem, sc.description.strip().splitlines()[0] if sc.description.strip() else ""))
        except ParameterError as exc:
            out.append((p.stem, f"INVALID: {exc}"))
    return out
