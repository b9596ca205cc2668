"""Fingerprint of the model's behaviour: every bundled scenario and variant, HIL lock-step runs, tracking.

``python -m studies.fingerprint hash`` prints one SHA-256 per case over the raw float64 traces (bit
identity on one machine and math backend, for checking a refactoring); ``python -m studies.fingerprint
golden FILE`` writes the traces sampled every :data:`STRIDE_TICKS` ticks to a compressed ``.npz``
that ``tests/test_fingerprint.py`` compares against with a round-off tolerance (other CPUs and math
backends round differently).
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

#: rows kept per case in the golden file (every 0.1 s at the 1 ms base step)
STRIDE_TICKS = 100
#: HIL lock-step cases: (rig, host faults, rig faults); short runs of the demo scenario
HIL_CASES = (
    ("emulated-ideal", (), ()),
    ("emulated", (), ()),
    ("emulated-ideal", ("corrupt_crc@0.3-0.303",), ()),
    ("emulated-ideal", (), ("silence@0.3-0.302",)),
)
HIL_DURATION_S = 1.0
HIL_SCENARIO = "hil_broadside_demo"
TRACKING_CASES = (("sils", 0), ("hils_fc", 0), ("hils_nofc", 3), ("hils_fc", 5))


def scenario_cases(names=None):
    """(key, traces) of every bundled scenario (or those in ``names``) and variant, as ``foma run`` runs them."""
    from scenarios.apps.run import run_resolved
    from scenarios.runtime.resolve import load_resolved
    from scenarios.runtime.schema import list_library

    for name, _ in list_library():
        if names is not None and name not in names:
            continue
        run = run_resolved(load_resolved(name))
        for v in run.variants:
            yield f"run/{name}/{v.name}", v.traces


def hil_cases(rigs=None):
    """(key, traces) of the HIL host's kept traces in lock-step on the virtual bus (cases on ``rigs``, or all)."""
    from hil.config import load_link_preset
    from hil.faults import parse_fault
    from scenarios.apps.hil import VariantOptions, run_variant
    from scenarios.runtime.compose import build_closed_loop
    from scenarios.runtime.resolve import load_resolved

    cfg, _ = load_link_preset()
    res = load_resolved(HIL_SCENARIO)
    ticks = round(HIL_DURATION_S / res.base_step_s)
    for i, (rig, faults, rig_faults) in enumerate(HIL_CASES):
        if rigs is not None and rig not in rigs:
            continue
        for v in res.variants:
            if v.actuator != "sil":
                continue
            closed = build_closed_loop(res, v, {}, actuator="rig")
            opts = VariantOptions(f"virtual:fp{i}{v.name}", rig, tuple(parse_fault(f) for f in faults),
                                  tuple(parse_fault(f) for f in rig_faults), seed=res.scenario.seed,
                                  duration_ticks=ticks, lockstep=True)
            host, _ = run_variant(res, closed, cfg, opts, stop={"signal": None})
            yield f"hil/{i}-{rig}/{v.name}", np.asarray(host.kept_traces())


def tracking_cases(modes=None):
    """(key, traces) of the steering tracking experiments (the paper's cases, :mod:`steering.experiments`)."""
    from steering.experiments import PAPER_CASES, mode_setup, run_case

    for mode, index in TRACKING_CASES:
        if modes is not None and mode not in modes:
            continue
        tr = run_case(mode_setup(mode), PAPER_CASES[index])
        cols = sorted(k for k in tr if k != "final_state")
        yield f"tracking/{mode}/{index}", np.column_stack([np.asarray(tr[c], float) for c in cols])


def all_cases():
    yield from scenario_cases()
    yield from hil_cases()
    yield from tracking_cases()


def main(argv: list[str]) -> int:
    if argv[:1] == ["hash"]:
        for key, tr in all_cases():
            a = np.ascontiguousarray(tr, dtype=np.float64)
            print(f"{hashlib.sha256(a.tobytes()).hexdigest()[:16]} {a.shape} {key}")
        return 0
    if argv[:1] == ["golden"] and len(argv) == 2:
        data = {key: np.ascontiguousarray(tr, dtype=np.float64)[::STRIDE_TICKS] for key, tr in all_cases()}
        np.savez_compressed(Path(argv[1]), **data)
        return 0
    print("usage: python -m studies.fingerprint hash | golden FILE.npz", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
