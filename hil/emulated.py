"""The emulated rig that ``foma hil --rig emulated`` starts: the scenario's steering on a loaded bench.

What the emulated rig is (chosen so that HIL and SIL of one scenario differ in the link, not in the
mechanics, unless asked):

- plant: the scenario's steering plant (``actuator.plant_preset`` with its ``plant_overrides``, so
  the steering damper of the bundled scenarios is on the rig too);
- ECU: the scenario's cascade (``actuator.control_preset``), exact encoders and no dead time by
  default; ``imperfect=True`` adds the ``paper_rig`` preset's backlash, link friction, 0.5 deg wheel
  encoder and 20 ms dead time, with the HILS cascade and Karnopp compensation;
- aligning moment: on a real rig a load simulator loads the road wheel (or nothing does). The
  emulated rig has an ideal **load simulator**: the host sends its vehicle model's aligning moment
  each cycle in the command frame (``LoadMomentCmd``, 2 N m resolution) and the rig applies the
  newest good set point over its next tick while energised (0 when de-energised). Why not a load
  spring ``-C_al delta`` on the bench: the recoil moves the aligning moment by about 500 N m with
  the wheel held, which deflects the wheel 1-1.8 deg through the linkage compliance in SIL; with a
  spring the flagship's HIL-vs-SIL yaw-rate RMS difference was 17-25 % of the SIL peak deviation,
  with the load simulator 0.2-0.4 %. Not modelled: the load actuator's own dynamics.
"""

from __future__ import annotations

from hil.config import LinkConfig
from hil.rig import RigEmulator
from steering import plant as SP


class LoadedRig(RigEmulator):
    """:class:`~hil.rig.RigEmulator` with an ideal load simulator on the road wheel (set point over CAN)."""

    def __init__(self, cfg: LinkConfig, setup, trace_ticks: int = 0, n_substeps: int | None = None):
        kwargs = {} if n_substeps is None else {"n_substeps": n_substeps}
        super().__init__(cfg, setup=setup, trace_ticks=trace_ticks, **kwargs)

    def tick(self, k, frames, t=None):
        # the set point received in tick k acts from the plant step of tick k+1 on
        out = super().tick(k, frames, t)
        self.state.u[SP.U_ALIGNING_MOMENT] = self.load_moment_nm if self.energised else 0.0
        return out


def rig_setup(res, imperfect: bool = False):
    """The :class:`steering.experiments.ModeSetup` of the emulated rig for scenario ``res``."""
    from steering.experiments import ModeSetup
    from steering.parameters import load_rig_preset
    from steering.simulate import EXACT_SENSORS, SensorNumeric
    from steering.tracking_config import load_control_preset

    if not imperfect:
        return ModeSetup(res.plant, res.cascade, False, EXACT_SENSORS)
    plant, imp, _ = load_rig_preset("paper_rig", plant=res.plant)
    control, _ = load_control_preset("hils")
    sensors = SensorNumeric(float(imp.column_encoder_counts_per_rev), float(imp.wheel_encoder_counts_per_rev),
                            int(round(imp.actuation_dead_time_s / control.sample_time_s)))
    return ModeSetup(plant, control, True, sensors)


def emulated_rig(res, cfg: LinkConfig, imperfect: bool = False, trace_ticks: int = 0) -> LoadedRig:
    """The emulated rig of scenario ``res`` (see the module docstring)."""
    return LoadedRig(cfg, rig_setup(res, imperfect), trace_ticks=trace_ticks, n_substeps=res.scenario.actuator.substeps)
