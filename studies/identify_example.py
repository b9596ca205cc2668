"""Writes steering/data/identify_example.csv, the bundled rig log of ``foma identify`` (README).

The log: the designed command (``foma identify --design-input``'s choice for the paper rig) tracked by
the emulated paper rig (``steering.synthetic_cases.true_rig``: paper plant, ``paper_rig``, ``hils``
cascade without compensation) with link Coulomb friction 2210 N (+30 %), linkage stiffness 10 850 N m/rad
(-30 %) and actuation dead time 26 ms (+30 %), 720/2000-count encoders, logging noise
(``steering.synthetic_log.DEFAULT_NOISE``), seed 0. Run: ``python -m studies.identify_example``.
"""

from __future__ import annotations

from pathlib import Path

from steering.design import design_input
from steering.experiments import mode_setup
from steering.identification import DEFAULT_FREE_RIG
from steering.synthetic_cases import BASE_MODE, EXAMPLE_SCALES, EXAMPLE_SEED, true_rig
from steering.synthetic_log import synthesise_log, write_log_csv

PATH = Path(__file__).resolve().parents[1] / "steering" / "data" / "identify_example.csv"


def main() -> None:
    design, command, _ = design_input(mode_setup(BASE_MODE), DEFAULT_FREE_RIG, 10.0)
    rig = true_rig(EXAMPLE_SCALES)
    write_log_csv(PATH, synthesise_log(rig, command, EXAMPLE_SEED))
    print(f"wrote {PATH}: {design}; true link_coulomb_friction_n {rig.plant.link_coulomb_friction_n:g} N, "
          f"linkage_stiffness_nm_per_rad {rig.plant.linkage_stiffness_nm_per_rad:g}, dead time "
          f"{rig.sensors.dead_ticks} ms")


if __name__ == "__main__":
    main()
