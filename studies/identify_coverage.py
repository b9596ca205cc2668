"""Coverage of foma identify's 95 % intervals on the designed input: 20 seeded trials on the emulated paper rig.

Each trial draws the link Coulomb friction, linkage stiffness and actuation dead time uniformly within
+-30 % of the paper rig's (seeded), synthesises a log of the designed command with encoder quantisation
and logging noise (seed of the trial), identifies the default free set and counts the trials whose
intervals contain every true value (target: at least 18 of 20; a parameter named not identifiable counts by
its interval) and those where every parameter was identifiable. About 20-55 s per trial on 2 shared cores.
Run: ``python -m studies.identify_coverage [N_TRIALS]``.
"""

from __future__ import annotations

import sys

import numpy as np

from steering.design import design_input
from steering.experiments import mode_setup
from steering.identification import DEFAULT_FREE_RIG, identify
from steering.measured import measured_metrics, simulate_log
from steering.synthetic_cases import BASE_MODE, true_rig
from steering.synthetic_log import synthesise_log

PERTURBATION = 0.3


def trial(seed: int, command: np.ndarray) -> dict:
    rng = np.random.default_rng(1000 + seed)
    scales = {name: float(rng.uniform(1.0 - PERTURBATION, 1.0 + PERTURBATION)) for name in DEFAULT_FREE_RIG}
    rig = true_rig(scales)
    log = synthesise_log(rig, command, seed)
    result = identify([log], mode_setup(BASE_MODE), DEFAULT_FREE_RIG, seed=seed)
    truth = {"link_coulomb_friction_n": rig.plant.link_coulomb_friction_n,
             "linkage_stiffness_nm_per_rad": rig.plant.linkage_stiffness_nm_per_rad,
             "actuation_dead_time_s": rig.sensors.dead_ticks * rig.control.sample_time_s}
    covered = {n: e["ci_low"] - 1e-12 <= truth[n] <= e["ci_high"] + 1e-12 for n, e in result["estimates"].items()}
    rms_true = measured_metrics(log, simulate_log(log, rig)["wheel_angle_rad"])["rms_error_rad"]
    return {"truth": truth, "estimates": {n: e["value"] for n, e in result["estimates"].items()},
            "covered": covered, "rms_ratio": result["metrics"][0]["after"]["rms_error_rad"] / rms_true,
            "wall_time_s": result["wall_time_s"]}


def main(n_trials: int = 20) -> None:
    _, command, _ = design_input(mode_setup(BASE_MODE), DEFAULT_FREE_RIG, 10.0)
    all_covered = all_identified = 0
    per_parameter = dict.fromkeys(DEFAULT_FREE_RIG, 0)
    for seed in range(n_trials):
        row = trial(seed, command)
        all_covered += all(row["covered"].values())
        all_identified += all(v is not None for v in row["estimates"].values())
        for name, hit in row["covered"].items():
            per_parameter[name] += hit
        errors = ", ".join(f"{n} {100 * ((row['estimates'][n] or float('nan')) / row['truth'][n] - 1):+.1f} %"
                           f"{'' if row['covered'][n] else ' (missed)'}" for n in DEFAULT_FREE_RIG)
        print(f"seed {seed}: {errors}; RMS error ratio {row['rms_ratio']:.3f}; {row['wall_time_s']:.0f} s", flush=True)
    print(f"intervals containing every true value: {all_covered} of {n_trials}; per parameter: "
          + ", ".join(f"{n} {k}/{n_trials}" for n, k in per_parameter.items())
          + f"; every parameter identifiable (none named not identifiable): {all_identified} of {n_trials}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
