"""What ``foma hil`` prints: the duration actually run, the settling column with its legend, the deadline
overrun warning, readable rejected-frame counts and a progress line per phase.

One lock-step run of the bundled HIL demo (deterministic: no clock), 2.6 s of its 6 s, so the run ends
0.6 s after the shot at 2 s while the yaw-rate deviation still swings (not settled), with one cycle
of corrupted CRCs on the emulated rig's frames (2 frames: below the host's fault threshold of 4).
"""

from __future__ import annotations

import io
import re
import sys

import pytest

from scenarios.apps import progress as P
from scenarios.apps.hil import (
    OVERRUN_WARNING_FRACTION,
    HilOptions,
    overrun_warnings,
    prepare,
    print_report,
    rejected_text,
    run_variants,
    summarise,
)

DEMO = "hil_broadside_demo"


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(scope="module")
def demo_run():
    """(options, run, summary, report text, what the terminal got) of the lock-step demo."""
    opts = HilOptions(DEMO, "virtual:hil_report", duration_s=2.6, lockstep=True, rrd=False,
                      rig_faults=("corrupt_crc@0.1-0.101",))
    plan = prepare(opts)
    tty, saved = FakeTerminal(), sys.stderr
    P.set_quiet(False)
    sys.stderr = tty  # the progress bar draws on stderr when it is a terminal
    try:
        run = run_variants(opts, plan)
    finally:
        sys.stderr = saved
    summary = summarise(opts, run)
    out = io.StringIO()
    print_report(opts, run, summary, out)
    return opts, run, summary, out.getvalue(), tty.getvalue()


def test_the_header_says_the_duration_run(demo_run):
    opts, run, _, text, _ = demo_run
    assert text.splitlines()[0] == (f"{DEMO} over virtual:hil_report (rig emulated, lock-step): "
                                    "2.6 s of the scenario's 6 s at 1 ms")
    assert all(o.info["rows_written"] == 2601 for o in run.outcomes)  # ticks 0..2600: what the header says
    whole = prepare(HilOptions(DEMO, "virtual:x"))
    from scenarios.apps.hil import header_line

    assert header_line(opts, whole).endswith("(rig emulated, lock-step): 6 s at 1 ms")


def test_a_run_that_ends_before_settling_says_not_settled_and_the_legend_gives_the_band(demo_run):
    _, run, summary, text, _ = demo_run
    for name in ("driver_only", "foma_ff"):
        assert summary["variants"][name]["metrics"]["yaw_rate_settling_time_s"] is None  # null in summary.json
        row = next(line for line in text.splitlines() if line.startswith(f"{name} "))
        assert "not settled" in row
    assert "stays within 0.1 deg/s (metrics.yaw_rate_settling_band_deg_s) to the end of the run" in text
    assert "for at least 0.5 s" in text


def test_rejected_frames_are_counted_in_words(demo_run):
    _, _, summary, text, _ = demo_run
    for name in ("driver_only", "foma_ff"):
        counts = summary["timing"][name]["rejected"]
        assert counts["bad_crc"] == 2 and sum(counts.values()) == 2  # one cycle of feedback + status frames
        line = next(x for x in text.splitlines() if x.startswith(f"  timing {name}:"))
        assert line.endswith("rejected 2 (bad CRC 2), rig rejected 0")
        assert "{" not in line


def test_rejected_text():
    assert rejected_text({"bad_crc": 0, "wrong_sequence": 0}) == "0"
    assert rejected_text({"bad_crc": 3, "repeated": 0, "wrong_sequence": 1}) == "4 (bad CRC 3, wrong sequence 1)"


def _paced(overruns: int, ticks: int) -> dict:
    return {"overruns": overruns, "ticks_paced": ticks, "overrun_fraction": overruns / ticks}


def test_overruns_above_one_percent_are_warned_about():
    assert OVERRUN_WARNING_FRACTION == 0.01
    summary = {"timing": {"driver_only": _paced(861, 3001), "foma_ff": _paced(30, 3001),
                          "locked": {"cycles": 3001}}}  # 30 of 3001: 0.9996 %, lock-step: no deadlines
    lines = overrun_warnings(summary)
    assert len(lines) == 1
    assert lines[0].startswith("driver_only: 861 of 3001 cycles (28.7 %) overran their deadline, more than 1 %")
    assert overrun_warnings({"timing": {"v": _paced(31, 3000)}})  # 1.03 %


def test_the_report_prints_the_overrun_warning_on_stderr(demo_run, capsys):
    opts, run, summary, _, _ = demo_run
    paced = {**summary, "timing": {k: {**b, **_paced(300, 2601)} for k, b in summary["timing"].items()}}
    print_report(opts, run, paced, io.StringIO())
    err = capsys.readouterr().err.splitlines()
    assert [x.split(":")[2].strip() for x in err] == ["driver_only", "foma_ff"]
    assert all(x.startswith("foma hil: warning: ") and "(11.5 %) overran their deadline" in x for x in err)
    print_report(opts, run, summary, io.StringIO())
    assert capsys.readouterr().err == ""  # lock-step: nothing to warn about


def test_a_terminal_gets_a_line_per_phase(demo_run):
    *_, terminal = demo_run
    lines = [x.strip() for x in terminal.replace("\r", "\n").splitlines()]
    for phase in ("driver_only SIL", "driver_only rig", "foma_ff SIL", "foma_ff rig"):
        assert any(re.fullmatch(rf"{phase}  (\d+ min )?\d+\.\d s", x) for x in lines), (phase, lines)  # format_seconds
    assert any("foma hil hil_broadside_demo" in x and "4/4" in x for x in lines)
