"""The identification round trip's rig: the paper's plant on the emulated paper rig with perturbed parameters.

:func:`true_rig` is the rig of ``steering/data/identify_example.csv`` and of the coverage study: the
``hils_nofc`` mode (paper plant, ``paper_rig`` overrides and imperfections, the ``hils`` cascade without
compensation) with its link Coulomb friction, linkage stiffness and actuation dead time scaled.
"""

from __future__ import annotations

from steering.experiments import ModeSetup, mode_setup
from steering.identification import DEAD_TIME, current_value, with_values

BASE_MODE = "hils_nofc"
#: scales of the bundled example log: +30 % friction, -30 % stiffness, +30 % dead time (26 ms)
EXAMPLE_SCALES = {"link_coulomb_friction_n": 1.3, "linkage_stiffness_nm_per_rad": 0.7, DEAD_TIME: 1.3}
EXAMPLE_SEED = 0


def true_rig(scales: dict[str, float]) -> ModeSetup:
    """The base mode with each named parameter multiplied by its scale (the dead time to whole ticks)."""
    base = mode_setup(BASE_MODE)
    return with_values(base, {name: current_value(base, name) * scale for name, scale in scales.items()})
