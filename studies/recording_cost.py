"""Cost of the Rerun recording: ``write_recording`` timed for a synthetic 10 s, 1 ms, five-variant run,
or for a bundled scenario's in-memory traces beside its simulation wall time.

``python -m studies.recording_cost [--scenario NAME] [--out FILE.rrd] [--simulation-s S]``
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Sequence
from pathlib import Path

from scenarios.outputs.recording import synthetic_run, write_recording


def measure_logging_share(out: str | os.PathLike[str], simulation_s: float | None = None) -> dict[str, float]:
    """Time :func:`write_recording` for a 10 s, 1 ms, 5-variant run (synthetic traces)."""
    run = synthetic_run()
    t0 = time.perf_counter()
    write_recording(run, out=out)
    log_s = time.perf_counter() - t0
    result = {"logging_s": log_s, "file_mb": Path(out).stat().st_size / 1e6}
    if simulation_s is not None:
        result["simulation_s"] = simulation_s
        result["share"] = log_s / (log_s + simulation_s)
    return result


def measure_scenario(scenario: str, out: str | os.PathLike[str]) -> dict[str, float]:
    """Run a scenario as ``foma run`` does and time the recording of its in-memory traces."""
    from scenarios.apps.run import run_resolved, summary_dict
    from scenarios.runtime.columns import ALL_COLUMNS
    from scenarios.runtime.resolve import load_resolved

    t0 = time.perf_counter()
    result = run_resolved(load_resolved(scenario))
    total_s = time.perf_counter() - t0
    simulation_s = sum(v.wall_time_s for v in result.variants)
    traces = {v.name: dict(zip(ALL_COLUMNS, v.traces.T, strict=True)) for v in result.variants}
    t1 = time.perf_counter()
    write_recording(traces=traces, summary=summary_dict(result), out=out)
    log_s = time.perf_counter() - t1
    return {"logging_s": log_s, "simulation_s": simulation_s, "run_total_s": total_s,
            "share": log_s / (log_s + simulation_s), "share_of_command": log_s / (log_s + total_s),
            "file_mb": Path(out).stat().st_size / 1e6}  # fmt: skip


def _main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="time the run.rrd logging of a 10 s, 1 ms, 5-variant run")
    parser.add_argument("--out", default="/tmp/foma_logging_benchmark.rrd")
    parser.add_argument("--scenario", default=None, help="run this scenario (foma run) and log its traces")
    parser.add_argument("--simulation-s", type=float, default=None,
                        help="wall time of the simulation of the same run, for the share")  # fmt: skip
    args = parser.parse_args(argv)
    if args.scenario:
        r = measure_scenario(args.scenario, args.out)
        print(
            f"logging {r['logging_s']:.3f} s ({r['file_mb']:.1f} MB); simulation loops {r['simulation_s']:.3f} s, "
            f"whole run incl. design and compile {r['run_total_s']:.2f} s; logging share "
            f"{100 * r['share']:.1f} % of loops+logging, {100 * r['share_of_command']:.1f} % of run+logging"
        )
        return 0
    r = measure_logging_share(args.out, args.simulation_s)
    line = f"logging {r['logging_s']:.3f} s, {r['file_mb']:.1f} MB"
    if "share" in r:
        line += f"; simulation {r['simulation_s']:.3f} s; logging share {100 * r['share']:.1f} %"
    print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(_main())
