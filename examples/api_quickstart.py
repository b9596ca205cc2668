"""The Python API in one script (what a notebook would do): run a bundled scenario, read its traces and
metrics as pandas tables, plot, vary the scenario as a dict, and get the linear and nonlinear models.

Run from the repository root: ``python examples/api_quickstart.py [--out DIR]`` (default DIR
``out/api_quickstart``: the yaw-rate figure and the run folder). ``tests/test_api.py`` runs it.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import control
import numpy as np
import yaml

from scenarios.apps.api import run_scenario
from scenarios.runtime.schema import scenario_path

SCENARIO = "hil_broadside_demo"


def main(out: Path) -> None:
    result = run_scenario(SCENARIO)  # a bundled name, a file path or a dict
    print(result.table())

    metrics = result.metrics  # one row per variant, SI units
    print("\npeak yaw-rate deviation [deg/s]:")
    print(np.degrees(metrics["peak_yaw_rate_dev_rad_s"]).round(3).to_string())

    ff = result.traces["foma_ff"]  # indexed by time_s
    shot_s = float(result.resolved.shot_times_s[0])
    window = ff.loc[shot_s:shot_s + 0.5, "foma_correction_rad"]
    print(f"\nfoma_ff: largest correction in the 0.5 s after the shot {math.degrees(window.abs().max()):.2f} deg")

    out.mkdir(parents=True, exist_ok=True)
    result.plot("yaw_rate").savefig(out / "yaw_rate.png")
    folder = result.write(out / "run")
    print(f"wrote {out / 'yaw_rate.png'} and {folder}/summary.json")

    # the scenario as a dict: the same shot from another azimuth, only the feedforward variant
    data = yaml.safe_load(scenario_path(SCENARIO).read_text(encoding="utf-8"))
    data["turret"]["azimuth_deg"] = 45
    data["variants"] = ["foma_ff"]
    oblique = run_scenario(data)
    print(f"foma_ff at 45 deg azimuth: peak yaw-rate deviation "
          f"{math.degrees(oblique.metrics.loc['foma_ff', 'peak_yaw_rate_dev_rad_s']):.3f} deg/s")

    lin = result.linearize(tyre_relaxation=False, roll=False)  # the single-track model at the scenario speed
    gain = control.dcgain(lin)[lin.output_labels.index("yaw_rate_rad_s"),
                               lin.input_labels.index("road_wheel_angle_rad")]
    print(f"linear vehicle at {result.resolved.speed_m_s * 3.6:g} km/h: steady yaw rate {gain:.3f} 1/s per rad of "
          f"road-wheel angle, poles {np.round(np.sort_complex(lin.poles()), 2)}")

    plant = result.as_nlsys("foma_ff")  # vehicle + steering plant for python-control
    print(f"as_nlsys: {plant.nstates} states, inputs {', '.join(plant.input_labels)}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out") / "api_quickstart")
    main(parser.parse_args().out)
