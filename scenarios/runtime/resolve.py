"""Resolution of a validated scenario: presets loaded and overridden, human units converted to SI
(the one place where that happens), event times put on the base-step grid, rates checked.

Rules (principle 6, "the loop owns time"): every period (driver, FOMA, steering cascade), the
driver's reaction delay, the duration, every explicitly given event time (shot, friction change,
steer step) must be a whole multiple of the base step (of the driver period for the steer step and
the reaction delay); otherwise :class:`ParameterError` names the field. Round times of a burst
follow from the rate of fire and are rounded to the nearest base tick (at most half a step off);
the rounded times are what the run uses and what ``summary.json`` records.
"""

from __future__ import annotations

import contextlib
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import firing
import vehicle
from foma_control.params import (
    DriverParams,
    FomaParams,
    load_driver_preset,
    load_foma_preset,
    with_overrides,
)
from scenarios.core.parameters import ParameterError
from scenarios.runtime.columns import N_COLUMNS
from scenarios.runtime.schema import (
    BUILTIN_VARIANTS,
    FixedTurret,
    Scenario,
    ScheduledTurret,
    StabilisedTurret,
    SteerStep,
    load_scenario,
)
from steering.numerics import aligning_stiffness_of, plant_substep_bound

#: relative tolerance for "is a whole multiple": far above float round-off of decimal periods
#: (1e-16 relative), far below any meaningful mismatch (a 1 us offset on a 1 ms step is 1e-3)
MULTIPLE_RTOL = 1e-9

#: Memory one run may hold at once [bytes]: 4 GiB, a sixth of the 24 GB development machine and within
#: a 8 GB laptop's. :func:`run_memory_bytes` estimates the run's arrays from its size before anything is
#: allocated; a run above the bound is refused (a 1e-9 s base step asked for hundreds of GiB).
MAX_RUN_BYTES = 4 * 1024**3
#: bytes per trace row and variant that the run itself holds: the trace row (N_COLUMNS float64) twice
#: (the traces, and the derived columns and metrics computed from them)
ROW_BYTES_PER_VARIANT = 2 * 8 * N_COLUMNS
#: bytes per trace row and variant of the Rerun recording and its inputs, measured: the flagship's peak
#: resident memory grew by 690 MB from 10 s to 100 s (90 000 more rows of 5 variants), 1.53 kB a row and
#: variant, of which the traces are 0.45 kB
RECORDING_ROW_BYTES_PER_VARIANT = 1_100
#: bytes per trace row of the sensor noise (5 float64 channels) and the feedforward plan
NOISE_ROW_BYTES = 8 * 6

#: the largest plant sub-step is derived per scenario from the plant's fastest mode
#: (:func:`steering.numerics.plant_substep_bound`: 0.75 x 2.78 / max |lambda|, at rest and loaded)


def deg(value: float) -> float:
    """Degrees to radians (YAML edge)."""
    return math.radians(value)


def km_h(value: float) -> float:
    """km/h to m/s (YAML edge)."""
    return value / 3.6


def whole_multiple(field_name: str, value_s: float, unit_s: float, unit_name: str) -> int:
    """``value_s / unit_s`` as an int if it is a whole number (else :class:`ParameterError`)."""
    ratio = value_s / unit_s
    n = int(round(ratio))
    if abs(ratio - n) > MULTIPLE_RTOL * max(1.0, abs(ratio)):
        raise ParameterError(f"{field_name}: {value_s:g} s is not a whole multiple of {unit_name} {unit_s:g} s")
    return n


def positive_multiple(field_name: str, value_s: float, unit_s: float, unit_name: str) -> int:
    n = whole_multiple(field_name, value_s, unit_s, unit_name)
    if n < 1:
        raise ParameterError(f"{field_name}: {value_s:g} s is shorter than {unit_name} {unit_s:g} s")
    return n


def run_memory_bytes(n_ticks: int, n_variants: int, recording: bool = False) -> int:
    """Estimated peak memory of a run's arrays [bytes] (see :data:`MAX_RUN_BYTES`)."""
    rows = n_ticks + 1
    per_variant = ROW_BYTES_PER_VARIANT + (RECORDING_ROW_BYTES_PER_VARIANT if recording else 0)
    return rows * (n_variants * per_variant + NOISE_ROW_BYTES)


def check_run_memory(n_ticks: int, n_variants: int, recording: bool = False, *, what: str = "the run") -> None:
    """:class:`ParameterError` when :func:`run_memory_bytes` exceeds :data:`MAX_RUN_BYTES` (before allocating)."""
    need = run_memory_bytes(n_ticks, n_variants, recording)
    if need > MAX_RUN_BYTES:
        extra = " and the recording (--no-rrd leaves it out)" if recording else ""
        raise ParameterError(
            f"duration_s/base_step_s: {what} needs {n_ticks + 1} trace rows x {n_variants} variant(s){extra}, "
            f"about {need / 1024**3:.3g} GiB, more than the {MAX_RUN_BYTES / 1024**3:g} GiB a run may use; "
            f"expected a shorter duration_s, a longer base_step_s or fewer variants")


@contextlib.contextmanager
def naming_file(path: Path | str):
    """Prefix every :class:`ParameterError` raised inside with ``path`` (unless it already names it)."""
    try:
        yield
    except ParameterError as exc:
        text = str(exc)
        if text.startswith(str(path)):
            raise
        raise ParameterError(f"{path}: {text}") from None


#: prefix every :class:`ParameterError` raised inside with the scenario section's name (as a file's)
_section = naming_file


@dataclass(frozen=True)
class VariantDef:
    """One variant to run: feedback design, feedforward on/off, actuator kind. ``lqr_observer``: the LQR is the
    compensator with an observer on the variant's design model (:mod:`foma_control.output_feedback`; the
    resolved LQR on the SIL actuator; the variant's shot-free twin keeps it), else the static gain.
    ``lqr_step_weight``: the compensator's cost weighs the correction's step per tick, on the weights
    ``lqr_feedback_only`` (the resolved feedback-only LQR on the SIL actuator)."""

    name: str
    feedback: str
    feedforward: bool
    actuator: str
    lqr_observer: bool = False
    lqr_step_weight: bool = False

    @property
    def lqr_weights_group(self) -> str:
        """The controller preset's group of this variant's LQR weights (``lqr_feedback_only`` for the
        step-weighted compensator, else ``lqr``)."""
        return "lqr_feedback_only" if self.lqr_step_weight else "lqr"


@functools.lru_cache(maxsize=8)
def _mechanism(gun_name: str):
    gun = firing.load_gun(gun_name)
    table, result = firing.mechanism_recoil(gun, shot_times_s=(0.0,))
    return table.table_time_s, table.table_force_n


@dataclass(frozen=True)
class Resolved:
    """A scenario with everything needed to build its closed loops, in SI units."""

    scenario: Scenario
    source_path: Path
    vehicle: vehicle.VehicleParams
    design_vehicle: vehicle.VehicleParams    # what the controllers' design models describe (default: vehicle)
    sources: dict[str, dict[str, str]]
    speed_m_s: float
    friction_ticks: np.ndarray
    friction_scales: np.ndarray
    gun: firing.GunParams
    recoil: firing.RecoilNumeric             # the rounds that leave (fired_times_s)
    planned_recoil: firing.RecoilNumeric     # the rounds fire control announced (shot_times_s): the plan's loads
    shot_times_s: np.ndarray                 # announced round times [s]
    fired_times_s: np.ndarray                # times the rounds leave [s] (time_s + fire_offset_s; none if misfired)
    turret: firing.TurretNumeric
    turret_si: dict[str, Any]
    manoeuvre_si: dict[str, Any]
    plant: Any
    cascade: Any
    driver: DriverParams
    foma: FomaParams
    sensor_noise_si: dict[str, float]
    variants: tuple[VariantDef, ...]
    base_step_s: float
    n_ticks: int
    driver_ticks: int
    foma_ticks: int
    cascade_ticks: int
    reaction_delay_driver_ticks: int
    settling_band_rad_s: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return self.n_ticks * self.base_step_s

    def as_dict(self) -> dict[str, Any]:
        """Every parameter of the run (JSON-able), as recorded in ``summary.json``."""
        sc = self.scenario
        return {
            "as_written": sc.model_dump(mode="json"),
            "source_file": str(self.source_path),
            "schema_version": sc.schema_version,
            "seed": sc.seed,
            "time": {
                "base_step_s": self.base_step_s,
                "duration_s": self.duration_s,
                "n_ticks": self.n_ticks,
                "driver_period_ticks": self.driver_ticks,
                "foma_period_ticks": self.foma_ticks,
                "cascade_period_ticks": self.cascade_ticks,
                "driver_reaction_delay_driver_ticks": self.reaction_delay_driver_ticks,
            },
            "speed_m_s": self.speed_m_s,
            "road_friction_schedule": [
                {"time_s": float(k * self.base_step_s), "friction_scale": float(m)}
                for k, m in zip(self.friction_ticks, self.friction_scales, strict=True)
            ],
            "manoeuvre": self.manoeuvre_si,
            "vehicle": self.vehicle.model_dump(mode="json"),
            "design_vehicle": ("the plant vehicle" if self.design_vehicle is self.vehicle
                               else self.design_vehicle.model_dump(mode="json")),
            "gun": self.gun.model_dump(mode="json"),
            "recoil": {
                "model": sc.firing.recoil_model,
                "kind": float(self.recoil.kind),
                "impulse_per_round_ns": float(self.recoil.impulse_ns),
                "duration_s": float(self.recoil.duration_s),
                "rise_s": float(self.recoil.rise_s),
                "table_points": int(self.recoil.table_time_s.size),
            },
            "shot_times_s": [float(t) for t in self.shot_times_s],
            "fired_times_s": [float(t) for t in self.fired_times_s],
            "turret": self.turret_si,
            "actuator": {
                "kind": sc.actuator.kind,
                "aligning_moment": sc.actuator.aligning_moment,
                "substeps_per_base_step": sc.actuator.substeps,
                "plant_preset": sc.actuator.plant_preset,
                "control_preset": sc.actuator.control_preset,
                "plant_overrides": dict(sc.actuator.plant_overrides),
                "control_overrides": dict(sc.actuator.control_overrides),
                "plant": self.plant.model_dump(mode="json"),
                "cascade": self.cascade.model_dump(mode="json"),
            },
            "driver": {"preset": sc.driver.preset, **self.driver.model_dump(mode="json")},
            "foma": {"preset": sc.controllers.preset, **self.foma.model_dump(mode="json")},
            "sensor_noise": self.sensor_noise_si,
            "metrics": {"yaw_rate_settling_band_rad_s": self.settling_band_rad_s},
            "variants": [vars(v) for v in self.variants],
            "sources": self.sources,
        }


def _vehicle(base, overrides, context: str):
    """``base`` with the scenario's overrides and the values that follow from them
    (:func:`vehicle.params.consistent_overrides`)."""
    if not overrides:
        return base
    return with_overrides(base, vehicle.consistent_overrides(base, dict(overrides)), context)


def _turret(sc: Scenario) -> tuple[firing.TurretNumeric, dict[str, Any]]:
    t = sc.turret
    g = firing.geometry(**t.geometry.model_dump())
    geo = t.geometry.model_dump()
    if isinstance(t, FixedTurret):
        return (
            firing.fixed_turret(g, deg(t.azimuth_deg), deg(t.elevation_deg)),
            {"mode": "fixed", "azimuth_rad": deg(t.azimuth_deg), "elevation_rad": deg(t.elevation_deg), **geo},
        )
    if isinstance(t, StabilisedTurret):
        return (
            firing.stabilised_turret(g, deg(t.bearing_deg), deg(t.elevation_deg)),
            {"mode": "stabilised", "bearing_rad": deg(t.bearing_deg), "elevation_rad": deg(t.elevation_deg), **geo},
        )
    assert isinstance(t, ScheduledTurret)
    sched = [(c.time_s, deg(c.azimuth_deg), deg(c.elevation_deg)) for c in t.schedule]
    return (
        firing.scheduled_turret(g, sched, deg(t.azimuth_rate_deg_s), deg(t.elevation_rate_deg_s)),
        {
            "mode": "scheduled",
            "schedule": [{"time_s": a, "azimuth_rad": b, "elevation_rad": c} for a, b, c in sched],
            "azimuth_rate_rad_s": deg(t.azimuth_rate_deg_s),
            "elevation_rate_rad_s": deg(t.elevation_rate_deg_s),
            **geo,
        },
    )


def _check_lqr_overrides(overrides: dict[str, Any], variants: tuple[VariantDef, ...]) -> None:
    """``ParameterError`` for an override of LQR weights that none of the scenario's LQR variants reads
    (``lqr.*`` where every LQR variant is the feedback-only one on the SIL actuator, or the reverse)."""
    used = {v.lqr_weights_group for v in variants if v.feedback == "lqr"}
    for key in overrides:
        group = key.split(".", 1)[0]
        if used and group in ("lqr", "lqr_feedback_only") and group not in used:
            raise ParameterError(f"controllers.overrides.{key}: none of the scenario's LQR variants reads the "
                                 f"{group} weights (they read {', '.join(sorted(used))}.*)")


def _variants(sc: Scenario, foma: FomaParams) -> tuple[VariantDef, ...]:
    out = []
    for item in sc.variants:
        if isinstance(item, str):
            feedback, ff, actuator = BUILTIN_VARIANTS[item]
            name, feedback, actuator = item, feedback or foma.feedforward.feedback, actuator or sc.actuator.kind
        else:
            name, feedback, ff, actuator = item.name, item.feedback, item.feedforward, item.actuator or sc.actuator.kind
        # the compensator on the SIL actuator, weighing the correction's step without a plan
        # (foma_control/MODEL_NOTES.md)
        observer = feedback == "lqr" and actuator == "sil"
        out.append(VariantDef(name, feedback, ff, actuator, lqr_observer=observer,
                              lqr_step_weight=observer and not ff))
    return tuple(out)


def _road(sc: Scenario, veh, n_ticks: int) -> tuple[list[int], list[float]]:
    """Start tick and road-friction scale of each road segment (the first starts at tick 0)."""
    h = sc.base_step_s
    f_ticks = [0]
    f_vals = [veh.tyre.road_friction_scale]
    for i, change in enumerate(sc.road.changes):
        k = whole_multiple(f"road.changes.{i}.time_s", change.time_s, h, "base_step_s")
        if k >= n_ticks:
            raise ParameterError(
                f"road.changes.{i}.time_s: {change.time_s:g} s is not before the end ({sc.duration_s:g} s)"
            )
        if k == 0:
            f_vals[0] = change.friction_scale
        else:
            f_ticks.append(k)
            f_vals.append(change.friction_scale)
    return f_ticks, f_vals


def _shot_times(sc: Scenario, gun, n_ticks: int, fired: bool = False) -> np.ndarray:
    """Every round's time [s], on base ticks, sorted; refused when two share a tick or one is past the end.

    The announced times (``time_s``), or with ``fired`` the times the rounds actually leave
    (``time_s + fire_offset_s``; none for a misfire)."""
    h = sc.base_step_s
    times = []
    for i, ev in enumerate(sc.firing.events):
        if fired and ev.misfire:
            continue
        k0 = whole_multiple(f"firing.events.{i}.time_s", ev.time_s, h, "base_step_s")
        if fired:
            k0 += whole_multiple(f"firing.events.{i}.fire_offset_s", ev.fire_offset_s, h, "base_step_s")
            if k0 < 0:
                raise ParameterError(f"firing.events.{i}: fired before the start (time_s + fire_offset_s < 0)")
        rate = ev.rate_rounds_per_min or gun.rate_of_fire_rounds_per_min
        burst = firing.burst_times(k0 * h, ev.rounds, rate)
        if not burst[-1] < sc.duration_s:  # before the ticks: a slow rate must not overflow them
            raise ParameterError(
                f"firing.events.{i}: the last round at {burst[-1]:g} s is not before the end ({sc.duration_s:g} s)"
            )
        ticks = np.rint(burst / h).astype(np.int64)
        if ticks[-1] >= n_ticks:
            raise ParameterError(
                f"firing.events.{i}: the last round at {ticks[-1] * h:g} s is not before the end ({sc.duration_s:g} s)"
            )
        times.extend(ticks.tolist())
    if len(set(times)) != len(times):
        raise ParameterError("firing.events: two rounds fall on the same base tick")
    return np.sort(np.array(times, dtype=np.int64)) * h


def _recoil(sc: Scenario, source_path: Path, gun, shot_times: np.ndarray):
    """The recoil force model the scenario names, in compiled form."""
    if sc.firing.recoil_model == "pulse":
        return firing.pulse_recoil(gun, shot_times_s=shot_times)
    if sc.firing.recoil_model == "mechanism":
        tt, ff = _mechanism(sc.firing.gun)
        return firing.table_recoil(tt, ff, shot_times)
    table = Path(sc.firing.table_file)
    if not table.is_absolute():
        table = source_path.parent / table
    return firing.load_measured_recoil(table, shot_times)


def _check_substeps(sc: Scenario, plant, veh) -> None:
    """The plant's RK4 sub-step within its stability bound at the scenario's load (:mod:`steering.numerics`)."""
    h = sc.base_step_s
    bound = plant_substep_bound(plant, aligning_stiffness_of(veh, km_h(sc.speed_km_h), sc.actuator.aligning_moment))
    if h / sc.actuator.substeps > bound["max_substep_s"] * (1 + MULTIPLE_RTOL):
        raise ParameterError(
            f"actuator.substeps: base_step_s/substeps = {h / sc.actuator.substeps:g} s exceeds the plant's stable "
            f"RK4 sub-step {bound['max_substep_s']:.3g} s "
            f"({bound['safety_factor']:g} x {bound['rk4_stability_limit']:g} / "
            f"{bound['max_abs_eigenvalue_per_s']:.4g} rad/s, its fastest mode); use at least "
            f"{2 * math.ceil(h / bound['max_substep_s'] / 2)} sub-steps"
        )


def resolve(sc: Scenario, source_path: Path) -> Resolved:
    """Load every preset the scenario names and convert it to SI; errors are :class:`ParameterError`
    naming the scenario file and the section."""
    with naming_file(source_path):
        return _resolve(sc, source_path)


def _resolve(sc: Scenario, source_path: Path) -> Resolved:
    from steering.parameters import load_plant_preset
    from steering.tracking_config import load_control_preset

    h = sc.base_step_s
    n_ticks = positive_multiple("duration_s", sc.duration_s, h, "base_step_s")
    check_run_memory(n_ticks, 2 * len(sc.variants))  # every variant and (at most) one shot-free twin each
    with _section("vehicle.preset"):
        base, vsources = vehicle.load_preset_with_sources(sc.vehicle.preset)
    veh = _vehicle(base, sc.vehicle.overrides, "vehicle.overrides")
    if sc.road.friction_scale is not None:
        veh = with_overrides(veh, {"tyre.road_friction_scale": sc.road.friction_scale}, "road.friction_scale")
    f_ticks, f_vals = _road(sc, veh, n_ticks)
    design_veh, design_sources = veh, None
    if sc.controllers.design_vehicle is not None:
        with _section("controllers.design_vehicle.preset"):
            design_base, design_sources = vehicle.load_preset_with_sources(sc.controllers.design_vehicle.preset)
        design_veh = _vehicle(design_base, sc.controllers.design_vehicle.overrides,
                              "controllers.design_vehicle.overrides")
    with _section("firing.gun"):
        gun, gsources = firing.load_gun_with_sources(sc.firing.gun)
    shot_times = _shot_times(sc, gun, n_ticks)
    fired_times = _shot_times(sc, gun, n_ticks, fired=True)
    with _section("firing.table_file" if sc.firing.recoil_model == "table" else "firing"):
        planned_recoil = _recoil(sc, source_path, gun, shot_times)
        if np.array_equal(fired_times, shot_times):
            recoil = planned_recoil
        elif fired_times.size:
            recoil = _recoil(sc, source_path, gun, fired_times)
        else:  # a misfire: the recoil model with no rounds
            recoil = planned_recoil._replace(shot_times_s=np.zeros(0))
    with _section("turret"):
        turret, turret_si = _turret(sc)

    with _section("actuator.plant_preset"):
        plant, psources = load_plant_preset(sc.actuator.plant_preset)
    if sc.actuator.plant_overrides:
        plant = with_overrides(plant, dict(sc.actuator.plant_overrides), "actuator.plant_overrides")
    with _section("actuator.control_preset"):
        cascade, csources = load_control_preset(sc.actuator.control_preset)
    if sc.actuator.control_overrides:
        cascade = with_overrides(cascade, dict(sc.actuator.control_overrides), "actuator.control_overrides")
    with _section("driver.preset"):
        driver, dsources = load_driver_preset(sc.driver.preset, source_path.parent)
    if sc.driver.overrides:
        driver = with_overrides(driver, dict(sc.driver.overrides), "driver.overrides")
    with _section("controllers.preset"):
        foma, fsources = load_foma_preset(sc.controllers.preset, source_path.parent)
    if sc.controllers.overrides:
        foma = with_overrides(foma, dict(sc.controllers.overrides), "controllers.overrides")
    driver_ticks = positive_multiple("driver.period_s", driver.period_s, h, "base_step_s")
    foma_ticks = positive_multiple("controllers.period_s", foma.period_s, h, "base_step_s")
    cascade_ticks = positive_multiple(
        f"actuator control preset {sc.actuator.control_preset!r} sample_time_s", cascade.sample_time_s, h, "base_step_s"
    )
    delay_ticks = whole_multiple("driver.reaction_delay_s", driver.reaction_delay_s, driver.period_s, "driver.period_s")
    _check_substeps(sc, plant, veh)

    m = sc.manoeuvre
    man = m.model_dump(mode="json")
    if isinstance(m, SteerStep):
        whole_multiple("manoeuvre.time_s", m.time_s, driver.period_s, "driver.period_s")
        man = {"kind": m.kind, "time_s": m.time_s, "wheel_angle_rad": deg(m.wheel_angle_deg)}

    noise = {
        "yaw_rate_rad_s": deg(sc.sensors.yaw_rate_noise_deg_s),
        "heading_rad": deg(sc.sensors.heading_noise_deg),
        "lateral_velocity_m_s": sc.sensors.lateral_velocity_noise_m_s,
        "position_m": sc.sensors.position_noise_m,
    }
    variants = _variants(sc, foma)
    _check_lqr_overrides(dict(sc.controllers.overrides), variants)
    sources = {"vehicle": vsources, "gun": gsources, "plant": psources, "cascade": csources, "driver": dsources,
               "foma": fsources, **({"design_vehicle": design_sources} if design_sources else {})}
    return Resolved(
        scenario=sc, source_path=source_path, vehicle=veh, design_vehicle=design_veh, sources=sources,
        speed_m_s=km_h(sc.speed_km_h),
        friction_ticks=np.array(f_ticks, dtype=np.int64), friction_scales=np.array(f_vals, dtype=np.float64),
        gun=gun, recoil=recoil, planned_recoil=planned_recoil, shot_times_s=shot_times, fired_times_s=fired_times,
        turret=turret, turret_si=turret_si, manoeuvre_si=man,
        plant=plant, cascade=cascade, driver=driver, foma=foma, sensor_noise_si=noise,
        variants=variants, base_step_s=h, n_ticks=n_ticks, driver_ticks=driver_ticks,
        foma_ticks=foma_ticks, cascade_ticks=cascade_ticks, reaction_delay_driver_ticks=delay_ticks,
        settling_band_rad_s=deg(sc.metrics.yaw_rate_settling_band_deg_s),
    )


def load_resolved(name_or_path: str | Path) -> Resolved:
    """Load (bundled name or file path), validate and resolve a scenario; errors name the file."""
    sc, path = load_scenario(name_or_path)
    return resolve(sc, path)
