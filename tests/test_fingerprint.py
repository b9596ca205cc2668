"""Behaviour fingerprint: every bundled scenario and variant, HIL lock-step runs and a SILS tracking run
against golden traces (``tests/data/fingerprint.npz``, every 100th row, written by
``python -m studies.fingerprint golden FILE``).

Tolerance: 1e-9 of each column's largest magnitude. The golden file was written with glibc's
vector math (libmvec); the scalar libm lanes and other CPUs round the plant's elementary functions
differently by a few ulp, which the closed loops carry to at most 1e-11 of a column's scale
(measured: 9.4e-12, ``FOMA_VECMATH=libm``), so 1e-9 leaves a factor 100 while any change of the
model's behaviour shows at 1e-6 or more. Cases whose traces pass through encoder quantisation
(the HILS tracking runs, the imperfect emulated rig) are left out: there a few ulp flip a count,
and they are checked for bit identity on one machine with ``python -m studies.fingerprint hash``.

The receding-horizon FOMA (``foma_mpc``) and the LQR compensators (``foma_ff``, ``foma_lqr``) are designed
on an actuator model fitted by least squares to the SIL loop's step and ramp responses; their stick-slip
instants move with those ulps, and with them the fitted poles (1e-6 relative), the law's gains and the
traces: measured for foma_mpc under ``FOMA_VECMATH=libm`` 5e-7 of scale on the flagship and up to 4e-3
(motor current, the paper steering's loop at the rail). Their traces are held to 1e-2 of scale: a changed
model or law moves them by more.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from studies import fingerprint as F

GOLDEN = np.load(Path(__file__).with_name("data") / "fingerprint.npz")
RTOL_OF_SCALE = 1e-9
RTOL_OF_SCALE_FITTED_DESIGN = 1e-2
FITTED_DESIGN_VARIANTS = ("foma_mpc", "foma_ff", "foma_lqr")


def _compare(key: str, traces: np.ndarray) -> None:
    want = GOLDEN[key]
    got = np.ascontiguousarray(traces, dtype=np.float64)[:: F.STRIDE_TICKS]
    assert got.shape == want.shape, f"{key}: {got.shape} rows/columns, golden {want.shape}"
    assert np.array_equal(np.isnan(got), np.isnan(want)), f"{key}: NaN pattern differs"
    scale = np.nanmax(np.abs(want), axis=0, initial=0.0)
    scale[scale == 0.0] = 1.0
    err = np.nanmax(np.abs(got - want), axis=0, initial=0.0) / scale
    worst = int(np.argmax(err))
    rtol = RTOL_OF_SCALE_FITTED_DESIGN if key.rsplit("/", 1)[-1] in FITTED_DESIGN_VARIANTS else RTOL_OF_SCALE
    assert err[worst] <= rtol, f"{key}: column {worst} differs by {err[worst]:.2e} of its scale"


SCENARIOS = sorted({key.split("/")[1] for key in GOLDEN.files if key.startswith("run/")})


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_scenario_traces_match_the_fingerprint(scenario):
    cases = dict(F.scenario_cases(names=[scenario]))
    assert sorted(cases) == sorted(k for k in GOLDEN.files if k.startswith(f"run/{scenario}/"))
    for key, traces in cases.items():
        _compare(key, traces)


def test_hil_lockstep_traces_match_the_fingerprint():
    seen = []
    for key, traces in F.hil_cases(rigs=("emulated-ideal",)):
        if key in GOLDEN.files:
            _compare(key, traces)
            seen.append(key)
    assert sorted(seen) == sorted(k for k in GOLDEN.files if k.startswith("hil/"))


def test_sils_tracking_matches_the_fingerprint():
    cases = dict(F.tracking_cases(modes=("sils",)))
    assert cases
    for key, traces in cases.items():
        _compare(key, traces)
