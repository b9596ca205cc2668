"""The fault injector does what each fault says: order of delayed frames, rewrites, counts, windows.

Pure frame processing in simulated time (no bus, no clock).
"""

import math

import pytest

from hil import codec as K
from hil.config import load_link_preset
from hil.faults import FaultInjector, FaultSpec, parse_fault
from scenarios.apps.cli import main
from scenarios.core.parameters import ParameterError

CFG, _ = load_link_preset()
DT = CFG.cycle_time_s
CODEC = K.RigCodec()


def commands(k):
    return [(K.COMMAND_ID, CODEC.encode_command(k % 16, K.MODE_POSITION, 1e-3 * k, 2.0 * k))]


def feedback_and_status(k):
    return [(K.FEEDBACK_ID, CODEC.encode_feedback(k % 16, 0, 0.01, 0.1, 1.0, 2.0, K.STATE_ACTIVE, 0)),
            (K.STATUS_ID, CODEC.encode_status(k % 16, K.STATE_ACTIVE, 0, 0, 0))]


def run(spec: str, n: int, frames=commands, seed=0):
    inj = FaultInjector([parse_fault(spec)], seed=seed, cycle_time_s=DT)
    return inj, [inj.process(k * DT, frames(k)) for k in range(n)]


@pytest.mark.parametrize("spec", ["delay@0.01-0.02,cycles=3", "delay@0.01-0.011,cycles=7", "delay@0.01,cycles=2"])
def test_delayed_frames_and_the_fresh_ones_after_the_window_leave_in_the_order_sent(spec):
    inj, out = run(spec, 60)
    sent = [CODEC.decode_command(d).wheel_angle_rad for cycle in out for _, d in cycle]
    assert sent == sorted(sent) and len(sent) == len(set(sent))  # in order, none twice
    f = parse_fault(spec)
    k0, k1 = round(f.start_s / DT), round((f.end_s or 1.0) / DT)
    # nothing leaves for `cycles` cycles from the window's start; every frame is delayed by at least that
    assert all(not out[k] for k in range(k0, k0 + f.cycles))
    if f.end_s is not None:
        assert len(sent) == 60  # every frame leaves, none lost
        assert inj.counts["delay"] == k1 - k0


def test_a_reorder_window_swaps_pairs_and_lets_the_held_frame_out_when_it_ends():
    inj, out = run("reorder@0.01-0.015", 30)
    order = [CODEC.decode_command(d).counter for cycle in out for _, d in cycle]
    assert order[10:16] == [11, 10, 13, 12, 14, 15]  # 14 was held when the window ended: it leaves first
    assert len(order) == 30 and inj.counts["reorder"] == 2


def test_rig_side_out_of_range_and_nan_rewrite_the_feedback_and_leave_the_status_alone():
    for spec, check in (("out_of_range@0.005,value_rad=0.81", lambda a: a == pytest.approx(0.81)),
                        ("nan@0.005", math.isnan)):
        inj, out = run(spec, 10, feedback_and_status)
        for k, cycle in enumerate(out):
            (fid, fb), (sid, st) = cycle
            decoded = CODEC.decode_feedback(fb)
            assert decoded.crc_ok and decoded.counter == k % 16 and decoded.state == K.STATE_ACTIVE
            assert check(decoded.wheel_angle_rad) if k >= 5 else decoded.wheel_angle_rad == pytest.approx(0.01)
            assert decoded.column_angle_rad == pytest.approx(0.1, abs=4e-3 + 1e-12)  # the rest as measured (half LSB)
            assert st == feedback_and_status(k)[1][1]  # status untouched
        assert inj.counts[spec.split("@")[0]] == 5  # the feedback frames rewritten, not the status frames


def test_host_side_out_of_range_and_nan_rewrite_the_command_keeping_the_load_moment():
    for kind, check in (("out_of_range", lambda a: a == pytest.approx(1.0)), ("nan", math.isnan)):
        inj, out = run(f"{kind}@0.0", 3)
        for k, cycle in enumerate(out):
            cmd = CODEC.decode_command(cycle[0][1])
            assert cmd.crc_ok and check(cmd.wheel_angle_rad) and cmd.load_moment_nm == 2.0 * k
        assert inj.counts[kind] == 3


def test_counts_are_of_frames_the_fault_changed():
    inj, _ = run("duplicate@0.0-0.003", 10, feedback_and_status)
    assert inj.counts["duplicate"] == 6  # 3 cycles x 2 frames
    inj, _ = run("silence@0.0-0.003", 10, feedback_and_status)
    assert inj.counts["silence"] == 6
    inj, _ = run("corrupt_crc@0.0-0.003", 10, feedback_and_status)
    assert inj.counts["corrupt_crc"] == 6


@pytest.mark.parametrize("text", ["silence@0.3-0.2", "silence@0.3-0.3", "drop@1-0.5,fraction=0.1"])
def test_a_window_that_ends_before_it_starts_is_refused(text):
    with pytest.raises(ParameterError, match="window ends at"):
        parse_fault(text)
    assert FaultSpec(kind="silence", start_s=0.2, end_s=0.3).end_s == 0.3


@pytest.mark.parametrize("argv, flag", [
    (["hil", "hil_broadside_demo", "--bus", "virtual:x", "--fault", "silence@0.3-0.2"], "fault"),
    (["hil", "hil_broadside_demo", "--bus", "virtual:x", "--rig-fault", "corrupt_crc@0.5-0.1"], "rig-fault"),
    (["rig", "--bus", "virtual:x", "--fault", "silence@2-1"], "fault"),
])
def test_a_bad_fault_window_on_the_command_line_is_one_line_naming_the_flag_and_exit_2(argv, flag, capsys, tmp_path):
    assert main([*argv, *(["--out", str(tmp_path / "o")] if argv[0] == "hil" else [])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"foma {argv[0]}: error: {flag}: window ends at"), err
    assert not (tmp_path / "o").exists()
