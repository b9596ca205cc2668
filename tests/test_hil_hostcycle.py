"""The host's compiled cycle (hil.hostloop.host_cycle, safety_check) and the link's frame staging.

The lock-step suites (test_hil_host, test_hil_contract) run the compiled cycle against the emulated
rig; here the paths they do not reach, on hand-made frames and arrays: the status-frame fault, a
non-finite command, arming and its discarding of stale status, more frames than the stage holds,
and each reason's wording. Simulated time, no clock.
"""

from __future__ import annotations

import math

import can
import numpy as np
import pytest

from hil import codec as K
from hil import hostloop as H
from hil.config import load_link_preset
from hil.host import HL_HAS_FEEDBACK, HL_HAS_STATUS, HostLink
from hil.hostloop import HilHost, safety_check
from hil.receiver import RX_STATE, LinkState
from scenarios.runtime.compose import build_closed_loop
from scenarios.runtime.resolve import load_resolved

CFG, _ = load_link_preset()
DT = CFG.cycle_time_s
CODEC = K.RigCodec()


@pytest.fixture(scope="module")
def closed():
    res = load_resolved("hil_broadside_demo")
    return build_closed_loop(res, next(v for v in res.variants if v.name == "driver_only"), {}, actuator="rig")


def feedback(counter, state=K.STATE_ACTIVE, faults=0, wheel=0.01):
    data = CODEC.encode_feedback(counter, 0, wheel, 0.0, 0.0, 0.0, state, faults)
    return can.Message(arbitration_id=K.FEEDBACK_ID, data=data, is_extended_id=False)


def status(counter, state=K.STATE_ACTIVE, faults=0):
    return can.Message(arbitration_id=K.STATUS_ID, data=CODEC.encode_status(counter, state, faults, 0, 0),
                       is_extended_id=False)


def arrays(armed: bool, link_state: LinkState, fb_state=K.STATE_ACTIVE, fb_faults=0, st=None):
    """(hc, hcp, hl, rx) for safety_check: one kept feedback frame, optionally a status frame (state, faults)."""
    link = HostLink(CFG)
    hl, rx = link.hl, link.receiver.rx
    hl[HL_HAS_FEEDBACK] = 1.0
    hl[H.FB_STATE], hl[H.FB_FAULTS] = fb_state, fb_faults
    if st is not None:
        hl[HL_HAS_STATUS] = 1.0
        hl[H.ST_STATE], hl[H.ST_FAULTS] = st
    rx[RX_STATE] = link_state
    hc, hcp = H.host_arrays(ramp_ticks=100, startup_cycles=500, n_ticks=6000)
    hc[H.HC_ARMED] = float(armed)
    return hc, hcp, hl, rx


@pytest.mark.parametrize("case, expected", [
    ({"link_state": LinkState.VALID}, H.REASON_NONE),
    ({"link_state": LinkState.TIMEOUT}, H.REASON_FEEDBACK_TIMEOUT),
    ({"link_state": LinkState.FAULT}, H.REASON_FEEDBACK_FAULT),
    ({"link_state": LinkState.VALID, "fb_faults": K.FAULT_RANGE}, H.REASON_RIG_FAULT),
    ({"link_state": LinkState.VALID, "fb_state": K.STATE_FAULT}, H.REASON_RIG_FAULT),
    ({"link_state": LinkState.VALID, "st": (K.STATE_ACTIVE, K.FAULT_OVERRUN)}, H.REASON_STATUS_FAULT),
    ({"link_state": LinkState.VALID, "st": (K.STATE_FAULT, 0)}, H.REASON_STATUS_FAULT),
    ({"link_state": LinkState.VALID, "st": (K.STATE_ACTIVE, 0)}, H.REASON_NONE),
])
def test_safety_check_when_armed_gives_the_first_reason_in_order(case, expected):
    hc, hcp, hl, rx = arrays(True, **case)
    assert safety_check(10, 0.01, hc, hcp, hl, rx) == expected
    if expected in (H.REASON_RIG_FAULT, H.REASON_STATUS_FAULT):
        assert hc[H.HC_REASON_DETAIL] == (case.get("fb_faults", 0) if expected == H.REASON_RIG_FAULT else case["st"][1])


@pytest.mark.parametrize("command", [math.nan, math.inf, -math.inf])
def test_a_non_finite_command_is_a_reason_once_armed(command):
    hc, hcp, hl, rx = arrays(True, LinkState.VALID)
    assert safety_check(10, command, hc, hcp, hl, rx) == H.REASON_NONFINITE_COMMAND
    hc[H.HC_ARMED] = 0.0
    rx[RX_STATE] = LinkState.INIT
    assert safety_check(10, command, hc, hcp, hl, rx) == H.REASON_NONE  # not armed yet: the start-up rule only


def test_arming_needs_a_valid_link_and_an_active_rig_without_faults_and_discards_the_status():
    for link_state, fb_state, fb_faults in ((LinkState.INIT, K.STATE_ACTIVE, 0), (LinkState.VALID, K.STATE_DISABLED, 0),
                                            (LinkState.VALID, K.STATE_ACTIVE, K.FAULT_TIMEOUT)):
        hc, hcp, hl, rx = arrays(False, link_state, fb_state, fb_faults, st=(K.STATE_FAULT, K.FAULT_TIMEOUT))
        assert safety_check(499, 0.0, hc, hcp, hl, rx) == H.REASON_NONE and not hc[H.HC_ARMED]
        assert safety_check(500, 0.0, hc, hcp, hl, rx) == H.REASON_NOT_ACTIVE
        assert hc[H.HC_REASON_DETAIL] == link_state
    hc, hcp, hl, rx = arrays(False, LinkState.VALID, st=(K.STATE_FAULT, K.FAULT_TIMEOUT))
    assert safety_check(3, 0.0, hc, hcp, hl, rx) == H.REASON_NONE and hc[H.HC_ARMED] == 1.0
    assert hl[HL_HAS_STATUS] == 0.0  # the heartbeat from before the rig went active is dropped


def _run(host, frames_of_k, n):
    """Cycles until done (at most n); returns the decoded commands sent."""
    sent = []
    for k in range(n):
        out = host.cycle(k, frames_of_k(k))
        assert [mid for mid, _ in out] == [K.COMMAND_ID]
        sent.append(CODEC.decode_command(out[0][1]))
        if host.done:
            break
    return sent


def test_status_fault_after_arming_enters_the_safe_state_and_ramps_out(closed):
    host = HilHost(closed, CFG)
    k_fault = 50
    sent = _run(host, lambda k: [feedback(k)] + ([status(k, faults=K.FAULT_OVERRUN)] if k == k_fault else []), 400)
    assert host.armed and host.safe_since == k_fault
    assert host.abort_reason == "rig status fault: rig overrun"
    assert host.done and host.last_tick == k_fault + host.ramp_ticks and len(sent) == host.last_tick + 1
    assert all(c.mode == K.MODE_POSITION for c in sent[:k_fault])
    assert all(c.mode == K.MODE_DISABLED for c in sent[k_fault:])
    assert all(c.crc_ok and c.counter == k % 16 for k, c in enumerate(sent))


def test_reasons_are_worded_as_before(closed):
    host = HilHost(closed, CFG)
    _run(host, lambda k: [], 600)  # no rig at all
    assert host.abort_reason == "rig not active within 500 cycles (link TIMEOUT)" and host.safe_since == 500
    host = HilHost(closed, CFG)
    host.stop_requested = "signal SIGINT"
    _run(host, lambda k: [feedback(k)], 300)
    assert host.abort_reason == "signal SIGINT" and host.safe_since == 0
    host = HilHost(closed, CFG)
    _run(host, lambda k: [feedback(k, faults=K.FAULT_TIMEOUT | K.FAULT_E2E)] if k > 20 else [feedback(k)], 300)
    assert host.abort_reason == "rig fault: command timeout, command E2E" and host.safe_since == 21
    host = HilHost(closed, CFG)
    host.enter_safe_state(7, "operator")
    _run(host, lambda k: [feedback(k)], 300)
    assert host.abort_reason == "operator" and host.safe_since == 7


def test_more_frames_than_the_stage_holds_are_all_received(closed):
    n_frames = 3 * CFG.rx_budget_frames_per_cycle + 5
    foreign = can.Message(arbitration_id=0x7FF, data=bytes(8), is_extended_id=False)
    frames = [feedback(i) if i % 2 else foreign for i in range(n_frames)]
    link = HostLink(CFG, max_samples=10)
    link.receive(0.0, iter(frames))  # any iterable
    host = HilHost(closed, CFG)
    host.cycle(0, frames)
    for rejected, counts in ((link.rejected, link.receiver.counts), (host.link.rejected, host.link.receiver.counts)):
        assert rejected["foreign"] == (n_frames + 1) // 2
        # 0, 1, 2, ...: the first INITIAL, then counter steps of 2 = max_delta_counter -> OK_SOME_LOST
        assert sum(counts.values()) == n_frames // 2 and counts["initial"] == 1
    assert link.feedback == host.link.feedback and link.feedback.counter == (n_frames - 2) % 16


def test_remote_and_short_frames_count_as_foreign(closed):
    host = HilHost(closed, CFG)
    frames = [can.Message(arbitration_id=K.FEEDBACK_ID, is_remote_frame=True, dlc=8, is_extended_id=False),
              can.Message(arbitration_id=K.FEEDBACK_ID, data=bytes(7), is_extended_id=False),
              can.Message(arbitration_id=K.STATUS_ID, data=bytes(9 * [0])[:8], is_extended_id=False)]
    host.cycle(0, frames)
    assert host.link.rejected == {"bad_crc": 1, "repeated": 0, "wrong_sequence": 0, "foreign": 2, "duplicate": 0,
                                  "implausible": 0}
    assert host.link.feedback is None and host.link.status is None


FP = CFG.feedback_plausibility


@pytest.mark.parametrize("armed_at, bad_wheel, words", [
    (True, 0.81, "0.8100 rad beyond 0.75 rad"),  # beyond the lock (0.7) and its margin
    (False, 0.81, "0.8100 rad beyond"),  # armed or not
    (True, -0.76, "-0.7600 rad beyond"),
    (True, math.nan, "not available"),  # SNA: a failed encoder
    (True, 0.01 + 1.5 * FP.wheel_rate_limit_rad_per_s * DT, "jumped 0.0300 rad"),  # faster than 20 rad/s
])
def test_implausible_feedback_enters_the_safe_state_in_that_cycle_and_is_counted(closed, armed_at, bad_wheel, words):
    host = HilHost(closed, CFG)
    k_bad = 40 if armed_at else 0

    def frames(k):
        if k == k_bad:
            return [feedback(k, wheel=bad_wheel)]
        return [feedback(k, state=K.STATE_ACTIVE if armed_at else K.STATE_DISABLED)]

    sent = _run(host, frames, 300)
    assert host.armed == armed_at and host.safe_since == k_bad
    assert host.abort_reason.startswith("implausible feedback") and words in host.abort_reason, host.abort_reason
    assert host.link.rejected["implausible"] == 1 and host.link.feedback.wheel_angle_rad == pytest.approx(0.01)
    assert all(c.mode == K.MODE_DISABLED for c in sent[k_bad:])


def test_a_jump_over_lost_frames_is_judged_per_frame_lost_and_a_large_plausible_angle_passes(closed):
    host = HilHost(closed, CFG)
    step = 0.9 * FP.wheel_rate_limit_rad_per_s * DT  # just plausible per frame
    # frame 20 comes after 2 lost frames with a jump of 3 steps; then the wheel sits at 0.74 rad (within 0.75)
    wheel = {k: 0.01 for k in range(20)} | {20: 0.01 + 3 * step}
    _run(host, lambda k: [] if k in (18, 19) else [feedback(k, wheel=wheel.get(k, 0.01 + 3 * step))], 30)
    assert host.safe_since is None and host.link.rejected["implausible"] == 0
    far = HilHost(closed, CFG)
    path = np.minimum(0.74, 0.01 + step * np.arange(200))
    _run(far, lambda k: [feedback(k, wheel=float(path[k]))], 120)
    assert far.safe_since is None and far.link.feedback.wheel_angle_rad == pytest.approx(0.74, abs=1e-4)


def test_an_e2e_fault_is_reported_with_its_crc_and_sequence_counts(closed):
    host = HilHost(closed, CFG)
    rc = CFG.host_receiver

    def frames(k):
        if 30 <= k < 30 + rc.fault_after_bad_frames:
            bad = bytearray(feedback(k).data)
            bad[0] ^= 0xFF
            return [can.Message(arbitration_id=K.FEEDBACK_ID, data=bytes(bad), is_extended_id=False)]
        return [feedback(k)]

    _run(host, frames, 300)
    assert host.safe_since == 30 + rc.fault_after_bad_frames - 1  # the N-th bad frame, before the timeout
    n = rc.fault_after_bad_frames
    assert host.abort_reason == f"feedback E2E fault: {n} bad frames ({n} CRC, 0 sequence; the fault is at {n})"
