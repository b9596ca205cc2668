"""The gap study's timed loop and its table (figures are not asserted)."""

from __future__ import annotations

from studies import gap_study


def test_gap_runs_once_before_each_cycle_and_is_not_timed():
    calls = []
    wall = gap_study.time_cycles(lambda k, t: calls.append(("host", k)), lambda k, t: calls.append(("rig", k)), 3,
                                 lambda: False, gap=lambda: calls.append(("gap", None)))
    assert calls == [("gap", None), ("host", 0), ("rig", 0), ("gap", None), ("host", 1), ("rig", 1),
                     ("gap", None), ("host", 2), ("rig", 2)]
    assert wall.shape == (3, 2)


def test_gap_study_prints_one_row_per_gap(capsys):
    assert gap_study.main(["--cycles", "30"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "µs |" not in line]
    assert [r.split(" | ")[0].lstrip("| ") for r in rows] == [label for label, _, _ in gap_study.GAPS]
