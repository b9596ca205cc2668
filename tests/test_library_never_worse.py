"""No FOMA variant is worse than ``driver_only`` on any bundled scenario (``scenarios/library/*.yaml``).

Every scenario runs through :func:`scenarios.apps.run.run_resolved` (each variant and its shot-free
twin), about a minute in all. The ideal-actuator bound is left out: it puts the driver's own steering
through an ideal actuator too, so its tracking of a manoeuvre differs (``scenarios/NOTES.md``).
``python -m studies.library_reductions`` prints the same figures.

Margins (deterministic, seeded runs; every margin is far above round-off, 1e-9 relative):

- peak heading deviation from the intended motion, shot-induced peak heading change and shot-induced
  peak road-path error: at least 1 % better (measured: 12 % or more);
- peak yaw-rate deviation, shot-induced peak yaw-rate change and peak road-path error (total): at most
  1 % above driver_only. Equal is allowed because no steering can act there: a broadside's yaw-rate
  peak comes 45 ms after the shot, inside the recoil pulse, when the loaded sized actuator has moved
  the wheel by about 0.03 deg (the ideal actuator 1.6 deg); in a lane change the peak road-path error
  is the driver's own tracking of the manoeuvre, before or away from the shot. The measured equal
  cells lie between 0.5 % worse and 0.8 % better (the worst: the total road-path error of foma_pid,
  foma_lqr and foma_ff in the double lane change).
"""

from __future__ import annotations

import pytest

from scenarios.apps.run import reductions_against_driver, run_resolved
from scenarios.runtime.resolve import load_resolved
from scenarios.runtime.schema import list_library

#: at least this much better (a reduction)
BETTER_BY = 0.01
STRICT = ("peak_heading_dev_rad", "shot_peak_heading_change_rad", "shot_peak_path_error_m")
#: at most this much worse, where the peak is outside the reach of any steering (module docstring)
EQUAL_WITHIN = 0.01
NOT_WORSE = ("peak_yaw_rate_dev_rad_s", "shot_peak_yaw_rate_change_rad_s", "peak_path_error_m")


def _bound(metric: str) -> float:
    return BETTER_BY if metric in STRICT else -EQUAL_WITHIN


@pytest.fixture(scope="module")
def library():
    return {name: run_resolved(load_resolved(name)) for name, _ in list_library()}


def test_every_bundled_scenario_runs_in_sil(library):
    assert len(library) >= 9 and all(run.variants for run in library.values())


def test_no_foma_variant_is_worse_than_the_driver(library):
    failures = []
    for name, run in library.items():
        real = {v.name for v in run.variants if v.design["actuator"] != "ideal"}
        for variant, red in reductions_against_driver(run).items():
            if variant not in real:
                continue
            for metric in STRICT + NOT_WORSE:
                value = red[metric]
                if value is None:  # no road: not defined
                    continue
                bound = _bound(metric)
                if not value >= bound:
                    failures.append(f"{name} {variant} {metric}: {100 * value:+.2f} % (needs >= {100 * bound:+.1f} %)")
    assert not failures, "\n".join(failures)
