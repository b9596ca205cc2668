"""The unpaced HIL timing's ``between`` hook and the gap study that uses it (figures are not asserted)."""

from __future__ import annotations

from studies import gap_study
from scenarios.apps.hil import _run_unpaced


def test_between_runs_once_before_each_cycle_and_is_not_timed():
    calls = []
    out = _run_unpaced(lambda k, t: calls.append(("host", k)), lambda k, t: calls.append(("rig", k)), 3,
                       lambda: False, between=lambda: calls.append(("gap", None)))
    assert calls == [("gap", None), ("host", 0), ("rig", 0), ("gap", None), ("host", 1), ("rig", 1),
                     ("gap", None), ("host", 2), ("rig", 2)]
    assert out["cycles"] == 3 and out["wall_ns"].shape == (3, 2)


def test_gap_study_prints_one_row_per_gap(capsys):
    assert gap_study.main(["--cycles", "30"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "µs |" not in line]
    assert [r.split(" | ")[0].lstrip("| ") for r in rows] == [label for label, _, _ in gap_study.GAPS]
