"""The same small sweep through the in-process, local process-pool and Dask executors: identical tables.

The Dask cluster is the ``dask_cluster`` fixture (``conftest.py``: a ``LocalCluster`` on 127.0.0.1
with one in-process worker thread, light on the 2-core machine); the local pool spawns two processes.
Wall-time columns differ by nature and are left out of the comparison; every input and metric
column must be equal bit for bit. The variant is the PID: the designs on the loop-identified loaded
actuator model (``foma_lqr``, ``foma_ff``, ``foma_mpc``) move with the round-off of their design
computations, which differs between the in-process run's multi-threaded BLAS and the workers' single
thread (``foma_lqr``: 1e-10 relative in the metrics; bit-equal with one BLAS thread in both).
"""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from scenarios.apps.sweep import RESULTS_FILE, load_plan, run_sweep
from scenarios.core.parameters import ParameterError

LIBRARY = Path(__file__).resolve().parent.parent / "scenarios" / "library"


def _plan(tmp_path: Path):
    doc = {
        "schema_version": 1,
        "name": "executors",
        "base": str(LIBRARY / "broadside_105mm_8x8.yaml"),
        "overrides": {"duration_s": 0.5, "firing.events.0.time_s": 0.2, "variants": ["driver_only", "foma_pid"]},
        "parameters": [
            {"path": "turret.azimuth_deg", "low": 0.0, "high": 360.0},
            {"path": "speed_km_h", "low": 20.0, "high": 60.0},
        ],
        "sampling": {"method": "lhs", "samples": 4, "seed": 11},
    }
    path = tmp_path / "sweep.yaml"
    path.write_text(json.dumps(doc), encoding="utf-8")
    return load_plan(path)


def _table(out: Path):
    t = pq.read_table(out / RESULTS_FILE)
    return t.select([c for c in t.column_names if not c.endswith("wall_time_s")]).to_pylist()


@pytest.fixture(scope="module")
def plan_and_reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("executors")
    plan = _plan(tmp)
    run_sweep(plan, tmp / "inline", workers=0, figures=False)
    return plan, _table(tmp / "inline")


def test_local_process_pool_matches_in_process(plan_and_reference, tmp_path):
    plan, reference = plan_and_reference
    outcome = run_sweep(plan, tmp_path / "local", workers=2, executor="local", figures=False)
    assert outcome.computed == 4 and outcome.failed == 0
    assert _table(tmp_path / "local") == reference


def test_dask_local_cluster_matches_in_process(plan_and_reference, tmp_path, dask_cluster):
    plan, reference = plan_and_reference
    outcome = run_sweep(
        plan, tmp_path / "dask", executor="dask", scheduler=dask_cluster.scheduler_address, figures=False
    )
    assert outcome.computed == 4 and outcome.failed == 0
    assert _table(tmp_path / "dask") == reference


def test_a_malformed_scheduler_address_is_a_parameter_error(plan_and_reference, tmp_path):
    pytest.importorskip("distributed", reason="dask distributed is not installed (pip install dask distributed)")
    plan, _ = plan_and_reference
    with pytest.raises(ParameterError, match=r"^--scheduler nonsense://x: cannot connect \(unknown address scheme"):
        run_sweep(plan, tmp_path / "bad", executor="dask", scheduler="nonsense://x", figures=False)
    assert not (tmp_path / "bad").exists()  # connected before anything is written


def test_foma_sweep_with_an_unusable_scheduler_is_one_line_and_writes_nothing(tmp_path, capsys):
    pytest.importorskip("distributed", reason="dask distributed is not installed (pip install dask distributed)")
    from scenarios.apps.cli import main

    plan = _plan(tmp_path)
    out = tmp_path / "out"
    rc = main(["sweep", str(plan.sweep_path), "--out", str(out), "--executor", "dask", "--scheduler", "nonsense://x"])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert rc == 2
    assert len(lines) == 1 and lines[0].startswith("foma sweep: error: --scheduler nonsense://x: cannot connect")
    assert not out.exists()
