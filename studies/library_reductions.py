"""Every bundled scenario x FOMA variant against ``driver_only``: reductions of the peak figures.

Run ``python -m studies.library_reductions [NAME ...]`` (about 1 min on 2 cores after compilation) to
print, per scenario and variant, the reduction against ``driver_only`` of the peak yaw-rate and heading
deviation from the driver's intended motion, of the peak road-path error (total), and of the
shot-induced peak road-path error, heading change and yaw-rate change (the run minus its shot-free
twin); positive is better. ``tests/test_library_never_worse.py`` asserts on the same figures
(:data:`scenarios.apps.run.NEVER_WORSE_METRICS`).
"""

from __future__ import annotations

import sys

from scenarios.apps.run import NEVER_WORSE_METRICS, reductions_against_driver, run_resolved
from scenarios.runtime.resolve import load_resolved
from scenarios.runtime.schema import list_library

HEADERS = {"peak_yaw_rate_dev_rad_s": "r dev", "peak_heading_dev_rad": "psi dev", "peak_path_error_m": "path",
           "shot_peak_path_error_m": "shot path", "shot_peak_heading_change_rad": "shot psi",
           "shot_peak_yaw_rate_change_rad_s": "shot r"}


def main(names: list[str]) -> int:
    names = names or [n for n, _ in list_library()]
    width = max(len(n) for n in names) + 2
    print(f"{'scenario':<{width}}{'variant':<16}" + "".join(f"{HEADERS[m]:>11}" for m in NEVER_WORSE_METRICS))
    for name in names:
        run = run_resolved(load_resolved(name))
        for variant, red in reductions_against_driver(run).items():
            cells = "".join("        n/a" if red[m] is None else f"{100 * red[m]:>9.1f} %" for m in NEVER_WORSE_METRICS)
            print(f"{name:<{width}}{variant:<16}{cells}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
