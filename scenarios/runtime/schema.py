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
#: Feedback None: the design named by the FOMA preset's ``feedforward.feedback``.
BUILTIN_VARIANTS = {
    "driver_only": ("none", False, None),
    "foma_pid": ("pid", False, None),
    "foma_lqr": ("lqr", False, None),
    "foma_ff": (None, True, None),
    "ideal_actuator": (None, True, "ideal"),
}
DEFAULT_VARIANTS = tuple(BUILTIN_VARIANTS)


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class VehicleSection(Strict):
    preset: str
    overrides: dict[str, float | int | bool | str] = Field(default_factory=dict)


class FrictionChange(Strict):
    time_s: float = Field(ge=0)
    friction_scale: float = Field(gt=0, le=2.0)


class RoadSection(Strict):
    friction_scale: float | None = Field(
        default=None, gt=0, le=2.0, description="from t = 0; default: the vehicle preset's value"
    )
    changes: list[FrictionChange] = Field(default_factory=list)

    @model_validator(mode="after")
    def _increasing(self) -> RoadSection:
        times = [c.time_s for c in self.changes]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError("changes: time_s must increase strictly")
        return self


class Straight(Strict):
    kind: Literal["straight"]


class LaneChange(Strict):
    kind: Literal["lane_change"]
    start_m: float = Field(ge=0)
    length_m: float = Field(gt=0)
    offset_m: float = Field(ge=-20, le=20)


class DoubleLaneChange(Strict):
    kind: Literal["double_lane_change"]
    start_m: float = Field(ge=0)
    change_length_m: float = Field(gt=0)
    hold_length_m: float = Field(ge=0)
    offset_m: float = Field(ge=-20, le=20)


class ConstantRadius(Strict):
    kind: Literal["constant_radius"]
    entry_length_m: float = Field(ge=0)
    radius_m: float = Field(ge=10, le=10000)
    direction: Literal["left", "right"]


class SteerStep(Strict):
    kind: Literal["steer_step"]
    time_s: float = Field(ge=0)
    wheel_angle_deg: float = Field(ge=-30, le=30)


Manoeuvre = Annotated[
    Straight | LaneChange | DoubleLaneChange | ConstantRadius | SteerStep, Field(discriminator="kind")
]


class TurretGeometrySection(Strict):
    ring_centre_x_m: float = Field(ge=-10, le=10)
    ring_centre_y_m: float = Field(ge=-5, le=5)
    ring_centre_z_m: float = Field(ge=-5, le=5)
    trunnion_forward_m: float = Field(ge=-5, le=5)
    trunnion_height_m: float = Field(ge=-5, le=5)


class FixedTurret(Strict):
    mode: Literal["fixed"]
    geometry: TurretGeometrySection
    azimuth_deg: float = Field(ge=-360, le=360)
    elevation_deg: float = Field(default=0.0, ge=-20, le=85)


class StabilisedTurret(Strict):
    mode: Literal["stabilised"]
    geometry: TurretGeometrySection
    bearing_deg: float = Field(ge=-360, le=360, description="world bearing from the X axis, positive left")
    elevation_deg: float = Field(default=0.0, ge=-20, le=85)


class TurretCommand(Strict):
    time_s: float = Field(ge=0)
    azimuth_deg: float = Field(ge=-360, le=360)
    elevation_deg: float = Field(ge=-20, le=85)


class ScheduledTurret(Strict):
    mode: Literal["scheduled"]
    geometry: TurretGeometrySection
    schedule: list[TurretCommand] = Field(min_length=1)
    azimuth_rate_deg_s: float = Field(gt=0, le=360)
    elevation_rate_deg_s: float = Field(gt=0, le=360)


Turret = Annotated[FixedTurret | StabilisedTurret | ScheduledTurret, Field(discriminator="mode")]


class ShotEvent(Strict):
    time_s: float = Field(ge=0)
    rounds: int = Field(default=1, ge=1, le=1000)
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
    gun: str
    recoil_model: Literal["pulse", "mechanism", "table"]
    table_file: str | None = Field(
        default=None, description="CSV (time_s|time_ms, force_n|force_kn), relative to the scenario"
    )
    events: list[ShotEvent] = Field(min_length=1)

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
    kind: Literal["sil", "ideal"]
    plant_preset: str = "paper"
    control_preset: str = "sils"
    aligning_moment: Literal["whole_steering", "per_wheel"] = "whole_steering"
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
    preset: str = Field(
        default="default",
        description="a bundled preset's name, or a preset file (a name ending in "
        ".yaml/.yml) relative to the scenario file",
    )
    overrides: dict[str, float | int | bool | str] = Field(default_factory=dict)


class SensorSection(Strict):
    """White measurement noise (standard deviations) on what the driver and the FOMA read."""

    yaw_rate_noise_deg_s: float = Field(default=0.0, ge=0, le=10)
    heading_noise_deg: float = Field(default=0.0, ge=0, le=10)
    lateral_velocity_noise_m_s: float = Field(default=0.0, ge=0, le=5)
    position_noise_m: float = Field(default=0.0, ge=0, le=10)


class MetricsSection(Strict):
    yaw_rate_settling_band_deg_s: float = Field(default=0.1, gt=0, le=10)


class VariantSpec(Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_\-]+$")
    feedback: Literal["none", "pid", "lqr"]
    feedforward: bool = False
    actuator: Literal["sil", "ideal"] | None = None


class Scenario(Strict):
    """One firing scenario, as written in YAML."""

    schema_version: int
    name: str = Field(pattern=r"^[A-Za-z0-9_\-]+$")
    description: str = ""
    vehicle: VehicleSection
    speed_km_h: float = Field(gt=0, le=120)
    road: RoadSection = Field(default_factory=RoadSection)
    manoeuvre: Manoeuvre
    turret: Turret
    firing: FiringSection
    actuator: ActuatorSection
    driver: PresetSection = Field(default_factory=PresetSection)
    controllers: PresetSection = Field(default_factory=PresetSection)
    sensors: SensorSection = Field(default_factory=SensorSection)
    metrics: MetricsSection = Field(default_factory=MetricsSection)
    variants: list[str | VariantSpec] = Field(default_factory=lambda: list(DEFAULT_VARIANTS))
    duration_s: float = Field(gt=0, le=600)
    base_step_s: float = Field(default=1e-3, gt=0, le=0.01)
    seed: int = Field(ge=0, le=2**63 - 1)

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
