"""The emulated rig that ``foma hil --rig emulated`` starts: the scenario's steering on a loaded, imperfect bench.

Two benches (:data:`EMULATED_RIGS`):

- ``emulated`` (default): the emulated rig with its imperfections. Plant: the
  scenario's steering plant (``actuator.plant_preset`` with its ``plant_overrides``, so the steering
  damper of the bundled scenarios is on the rig too) with the overrides of the rig preset named in
  ``hil/presets/emulated_demo.yaml`` (``steering/presets/rig_demo_rig.yaml``: 0.01 rad gear
  backlash, link friction 1700 N Coulomb + 1000 N break-away excess); sensors and actuation of that
  preset (500-line encoders read X4 at column and wheel, 2000 counts/rev; 1 ms ECU computation
  delay). ECU: the scenario's cascade (``actuator.control_preset``: the product's inner position
  loop) plus the Karnopp friction compensation of the emulated preset (paper section 4.1).
- ``emulated-ideal``: the ideal bench, the scenario's plant and cascade with exact encoders and no
  dead time (HIL and SIL then differ in the link only).

Why not ``paper_rig`` with the HILS gains (measured in ``hil/NOTES.md``): its 20 ms actuation dead
time is beyond what the scenario's cascade tolerates (from 5 ms on the inner loop limit-cycles, at
8 Hz with 20 ms), its 0.5 deg wheel count is half the FOMA's correction, and the HILS gains, tuned
on the paper's unloaded rig, cannot hold the wheel against the tyres' aligning moment.

Aligning moment: both benches have an ideal **load simulator**: the host sends its vehicle model's
aligning moment each cycle in the command frame (``LoadMomentCmd``, 2 N m resolution) and the rig
applies the newest good set point over its next tick while energised (0 when de-energised). Why not
a load spring ``-C_al delta``: the recoil moves the aligning moment by about 500 N m with the wheel
held, which deflects the wheel 1-1.8 deg through the linkage compliance in SIL; with a spring the
flagship's HIL-vs-SIL yaw-rate RMS difference was 17-25 % of the SIL peak deviation on the ideal
bench. Not modelled: the load actuator's own dynamics.
"""

from __future__ import annotations

from pathlib import Path

from hil.config import LinkConfig
from hil.rig import RigEmulator
from hil.rig_step import RS_LOAD_MOMENT
from scenarios.core.parameters import FrozenParams, ParameterError, load_sourced_yaml
from steering.tracking_config import FrictionCompensation

#: ``--rig`` names of the in-process benches -> emulated preset (None: the ideal bench)
EMULATED_RIGS = {"emulated": "demo", "emulated-ideal": None}
PRESET_DIR = Path(__file__).with_name("presets")


class EmulatedRigSpec(FrozenParams):
    """An emulated bench: the steering rig preset on the scenario's plant and its ECU's compensation."""

    rig_preset: str
    friction_compensation: FrictionCompensation | None = None


def load_emulated_preset(name: str) -> tuple[EmulatedRigSpec, dict[str, str]]:
    """Load ``hil/presets/emulated_<name>.yaml``; returns (spec, sources per field)."""
    path = PRESET_DIR / f"emulated_{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem.removeprefix("emulated_") for p in PRESET_DIR.glob("emulated_*.yaml"))
        raise ParameterError(f"emulated rig preset {name!r} not found (available: {', '.join(known)})")
    return load_sourced_yaml(path, EmulatedRigSpec)


class LoadedRig(RigEmulator):
    """:class:`~hil.rig.RigEmulator` with an ideal load simulator on the road wheel (set point over CAN)."""

    def __init__(self, cfg: LinkConfig, setup, trace_ticks: int = 0, n_substeps: int | None = None):
        kwargs = {} if n_substeps is None else {"n_substeps": n_substeps}
        super().__init__(cfg, setup=setup, trace_ticks=trace_ticks, **kwargs)

    def tick(self, k, frames, t=None):
        # the set point received in tick k acts from the plant step of tick k+1 on
        out = super().tick(k, frames, t)
        self.state.rig[RS_LOAD_MOMENT] = self.load_moment_nm if self.energised else 0.0
        return out


def rig_setup(res, rig: str = "emulated"):
    """The :class:`steering.experiments.ModeSetup` of bench ``rig`` (:data:`EMULATED_RIGS`) for scenario ``res``."""
    from steering.actuator import EXACT_SENSORS, SensorNumeric
    from steering.experiments import ModeSetup
    from steering.parameters import load_rig_preset

    if rig not in EMULATED_RIGS:
        raise ParameterError(f"rig: must be one of {', '.join(EMULATED_RIGS)}, got {rig!r}")
    if EMULATED_RIGS[rig] is None:
        return ModeSetup(res.plant, res.cascade, False, EXACT_SENSORS)
    spec, _ = load_emulated_preset(EMULATED_RIGS[rig])
    plant, imp, _ = load_rig_preset(spec.rig_preset, plant=res.plant)
    control = res.cascade
    if spec.friction_compensation is not None:
        control = control.model_copy(update={"friction_compensation": spec.friction_compensation})
    sensors = SensorNumeric(float(imp.column_encoder_counts_per_rev), float(imp.wheel_encoder_counts_per_rev),
                            round(imp.actuation_dead_time_s / control.sample_time_s))
    return ModeSetup(plant, control, spec.friction_compensation is not None, sensors)


def emulated_rig(res, cfg: LinkConfig, rig: str = "emulated", trace_ticks: int = 0, setup=None) -> LoadedRig:
    """Bench ``rig`` of scenario ``res`` (see the module docstring); ``setup`` replaces it (studies)."""
    setup = rig_setup(res, rig) if setup is None else setup
    return LoadedRig(cfg, setup, trace_ticks=trace_ticks, n_substeps=res.scenario.actuator.substeps)


def describe(setup) -> dict:
    """What a bench is, for the run's summary: imperfections and ECU."""
    p, s = setup.plant, setup.sensors
    return {"backlash_rad": p.backlash_rad, "link_coulomb_friction_n": p.link_coulomb_friction_n,
            "link_static_friction_n": p.link_static_friction_n,
            "column_encoder_counts_per_rev": s.column_counts_per_rev or None,
            "wheel_encoder_counts_per_rev": s.wheel_counts_per_rev or None,
            "actuation_dead_time_s": s.dead_ticks * setup.control.sample_time_s,
            "ecu_inner_gains": setup.control.inner.model_dump(), "ecu_outer_gains": setup.control.outer.model_dump(),
            "friction_compensation": setup.compensate}
