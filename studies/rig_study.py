"""HIL-vs-SIL difference of a scenario with each emulated-rig imperfection alone (the table in ``hil/NOTES.md``).

``python -m studies.rig_study [--scenario S] [CASE ...]`` runs each rig-capable variant as ``foma hil
--lockstep`` does (:func:`scenarios.apps.hil.compare_variant`), on each case's bench built here (the ideal
bench with the named imperfections switched on, values of ``paper_rig``, or the ``demo_rig`` of ``--rig
emulated`` with a change, as the case's name says) and prints one Markdown row per case: the yaw-rate RMS
difference of each variant as a percentage of the SIL peak deviation, and the FOMA's peak yaw-rate
deviation reduction on the rig and in SIL.
"""

from __future__ import annotations

import argparse

from hil.config import load_link_preset
from hil.emulated import emulated_rig, load_emulated_preset, rig_setup
from scenarios.apps.hil import VariantOptions, compare_variant, hil_variants, variant_infos, warmed_rig
from scenarios.runtime.resolve import load_resolved
from steering.actuator import SensorNumeric
from steering.experiments import ModeSetup
from steering.parameters import load_rig_preset
from steering.tracking_config import load_control_preset

DEMO = "hil_broadside_demo"
PAPER = {"backlash": {"backlash_rad": 0.01},
         "friction": {"link_coulomb_friction_n": 1700.0, "link_static_friction_n": 1000.0}}
#: case name -> (plant overrides, column counts, wheel counts, dead ticks, gains "scenario"/"hils_table3", compensation)
CASES = {
    "ideal bench": ({}, 0, 0, 0, "scenario", False),
    "backlash 0.01 rad": (PAPER["backlash"], 0, 0, 0, "scenario", False),
    "link friction 1700 + 1000 N": (PAPER["friction"], 0, 0, 0, "scenario", False),
    "wheel encoder 720": ({}, 0, 720, 0, "scenario", False),
    "wheel encoder 2000": ({}, 0, 2000, 0, "scenario", False),
    "column encoder 2000": ({}, 2000, 0, 0, "scenario", False),
    **{f"dead time {d} ms": ({}, 0, 0, d, "scenario", False) for d in (1, 2, 5, 10, 20)},
    "HILS gains": ({}, 0, 0, 0, "hils_table3", False),
    "HILS gains + FC": ({}, 0, 0, 0, "hils_table3", True),
    "paper_rig, HILS gains + FC": ("paper_rig", 2000, 720, 20, "hils_table3", True),
    "paper_rig, scenario gains": ("paper_rig", 2000, 720, 20, "scenario", False),
    "paper_rig, scenario gains + FC": ("paper_rig", 2000, 720, 20, "scenario", True),
    "demo_rig without FC": ("demo_rig", 2000, 2000, 1, "scenario", False),
    **{f"demo_rig + FC, dead time {d} ms": ("demo_rig", 2000, 2000, d, "scenario", True) for d in (2, 5, 20)},
    "demo_rig + FC, wheel encoder 720": ("demo_rig", 2000, 720, 1, "scenario", True),
    "demo_rig + FC, wheel encoder 4000": ("demo_rig", 2000, 4000, 1, "scenario", True),
}


def case_setup(res, case: str) -> ModeSetup:
    """The bench of ``case`` (:data:`CASES`) on scenario ``res``'s plant."""
    overrides, column, wheel, dead, gains, fc = CASES[case]
    if isinstance(overrides, str):
        plant = load_rig_preset(overrides, plant=res.plant)[0]
    else:
        plant = res.plant.model_copy(update=overrides)
    control = res.cascade if gains == "scenario" else load_control_preset(gains)[0]
    if fc and control.friction_compensation is None:
        spec, _ = load_emulated_preset("demo")
        control = control.model_copy(update={"friction_compensation": spec.friction_compensation})
    return ModeSetup(plant, control, fc, SensorNumeric(float(column), float(wheel), int(dead)))


def run_case(scenario: str, case: str | None) -> dict:
    """The ``hil.variants`` entries of ``foma hil --lockstep`` on the bench of ``case`` (None: ``--rig emulated``)."""
    res = load_resolved(scenario)
    cfg, _ = load_link_preset()
    setup = case_setup(res, case) if case is not None else rig_setup(res)
    opts = VariantOptions(f"virtual:study-{abs(hash(case))}", seed=res.scenario.seed, lockstep=True)
    cache: dict = {}
    outcomes = []
    for v in hil_variants(res):
        rig = warmed_rig(lambda: emulated_rig(res, cfg, setup=setup))
        outcomes.append(compare_variant(res, v, cache, cfg, opts, rig))
        if outcomes[-1].info["aborted"]:
            break
    return variant_infos(outcomes)


def row(case: str, variants: dict) -> str:
    cells = [f"{100 * v['yaw_rate_rms_difference_vs_sil_fraction']:.2f}" for v in variants.values()]
    for v in variants.values():
        if "yaw_rate_dev_reduction_hil" in v:
            h, s = 100 * v["yaw_rate_dev_reduction_hil"], 100 * v["yaw_rate_dev_reduction_sil"]
            cells += [f"{h:.1f} / {s:.1f}", f"{h - s:+.1f}"]
    return f"| {case} | " + " | ".join(cells) + " |"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies.rig_study", description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", help=f"case names (default: all and the default bench): {', '.join(CASES)}")
    parser.add_argument("--scenario", default=DEMO)
    args = parser.parse_args(argv)
    print("| case | RMS % per variant ... | reduction HIL / SIL % | HIL - SIL pp |")
    for case in args.cases or [*CASES, None]:
        print(row(case or "--rig emulated (demo_rig + FC)", run_case(args.scenario, case)), flush=True)


if __name__ == "__main__":
    main()
