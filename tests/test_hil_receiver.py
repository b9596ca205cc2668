"""E2E receiver state machine in simulated time (explicit timestamps, no sleeps)."""

import numpy as np
import pytest

from hil.config import ReceiverConfig, load_link_preset
from hil.receiver import E2EReceiver, LinkState, Verdict
from scenarios.core.parameters import ParameterError, validate_model

DT = 1e-3
CFG = ReceiverConfig(
    max_delta_counter=2,
    fault_after_bad_frames=5,
    clear_after_good_frames=3,
    valid_after_good_frames_at_start=2,
    timeout_cycles=20,  # longer than the bad runs below, so only the debounce acts
)
SHORT = CFG.model_copy(update={"timeout_cycles": 4, "fault_after_bad_frames": 3})
LINK, _ = load_link_preset()


def feed(rx, k, counter, crc_ok=True, data=None):
    v = rx.on_frame(k * DT, counter % 16, crc_ok, data)
    rx.update(k * DT)
    return v


def started(cfg=CFG):
    rx = E2EReceiver(cfg, DT)
    assert feed(rx, 0, 0) == Verdict.INITIAL and rx.state == LinkState.INIT
    assert feed(rx, 1, 1) == Verdict.OK and rx.state == LinkState.VALID
    return rx


def test_counter_verdicts_follow_profile_2_deltas():
    rx = started()
    assert feed(rx, 2, 3) == Verdict.OK_SOME_LOST  # delta 2 = max_delta_counter
    assert feed(rx, 3, 3) == Verdict.REPEATED
    assert feed(rx, 4, 7) == Verdict.WRONG_SEQUENCE  # delta 4 one cycle later: a jump; resynchronise to 7
    assert feed(rx, 5, 8) == Verdict.OK
    assert feed(rx, 6, 9, crc_ok=False) == Verdict.BAD_CRC
    assert feed(rx, 7, 9) == Verdict.OK  # bad CRC did not move the reference (9 - 8 = 1)
    assert feed(rx, 8, 10 + 16) == Verdict.OK  # wrap-around
    assert feed(rx, 9, 8) == Verdict.WRONG_SEQUENCE  # behind the reference: an old frame, the reference stays
    assert feed(rx, 10, 11) == Verdict.OK


def test_a_duplicate_is_neither_good_nor_bad_a_frozen_counter_with_new_data_is_bad():
    rx = started()
    frame = bytes([1, 2, 3, 4, 5, 6, 7, 8])
    assert feed(rx, 2, 2, data=frame) == Verdict.OK
    for _ in range(10):  # delivered again and again: no new data, no fault (the timeout would act)
        assert rx.on_frame(2 * DT, 2, True, frame) == Verdict.DUPLICATE
    assert rx.state == LinkState.VALID and rx.bad_count == 0 and rx.good_run >= 1
    assert feed(rx, 3, 2, data=bytes(8)) == Verdict.REPEATED and rx.bad_count == 1
    assert feed(rx, 4, 3, data=frame) == Verdict.OK


@pytest.mark.parametrize("lost", range(1, LINK.rig_receiver.timeout_cycles))
def test_the_first_frame_after_lost_frames_is_good_and_resets_nothing(lost):
    """Up to timeout_cycles - 1 lost frames: the next frame's counter jump is what the time since the last
    good frame allows (OK_SOME_LOST for 1..; OK for none), no bad frame, the link stays VALID."""
    for cfg in (LINK.rig_receiver, LINK.host_receiver):
        rx = E2EReceiver(cfg, DT)
        for k in range(10):
            assert feed(rx, k, k) in (Verdict.INITIAL, Verdict.OK)
        for k in range(10, 10 + lost):
            assert rx.update(k * DT) == LinkState.VALID
        k = 10 + lost
        assert feed(rx, k, k) == Verdict.OK_SOME_LOST
        assert rx.state == LinkState.VALID and rx.bad_count == 0
        assert feed(rx, k + 1, k + 1) == Verdict.OK


def test_fault_after_exactly_n_consecutive_bad_frames_and_clear_after_m_good():
    for kind in ("crc", "frozen"):
        rx = started()
        for i in range(CFG.fault_after_bad_frames):
            assert rx.state == LinkState.VALID
            if kind == "crc":
                feed(rx, 2 + i, 2 + i, crc_ok=False)
            else:
                feed(rx, 2 + i, 1)  # counter frozen at 1, new data every time
        assert rx.state == LinkState.FAULT
        assert (rx.bad_count, rx.bad_crc) == (CFG.fault_after_bad_frames, CFG.fault_after_bad_frames * (kind == "crc"))
        k = 2 + CFG.fault_after_bad_frames
        first = 2 if kind == "frozen" else k  # a frozen counter resumes at 2; after CRC errors the sender went on
        for j in range(CFG.clear_after_good_frames):
            assert rx.state == LinkState.FAULT
            assert feed(rx, k + j, first + j) in (Verdict.OK, Verdict.OK_SOME_LOST)  # judged against the loss
        assert rx.state == LinkState.VALID and rx.bad_count == 0


def test_bad_frames_accumulate_until_a_clean_run_and_a_reordering_link_faults():
    rx = started()
    # three bad frames, then clear_after good ones in a row: the count is cleared, forever
    for _ in range(10):
        k = int(rx.t_last_good / DT) + 1
        c = rx.last_counter
        for i in range(CFG.fault_after_bad_frames - 1):
            feed(rx, k + i, c + 1 + i, crc_ok=False)
        k += CFG.fault_after_bad_frames - 1
        for j in range(CFG.clear_after_good_frames):
            feed(rx, k + j, c + CFG.fault_after_bad_frames + j)
        assert rx.state == LinkState.VALID and rx.bad_count == 0
    # pairs swapped (the reorder fault): c+1, c, then c+3, c+2, ...: every other frame is an old one, which
    # counts twice (it and the frame that overtook it)
    rx = started()
    k, c = 2, 1
    for pair in range((CFG.fault_after_bad_frames + 1) // 2):
        assert rx.state == LinkState.VALID and rx.bad_count == 2 * pair
        assert rx.on_frame(k * DT, (c + 2) % 16, True) == Verdict.OK_SOME_LOST
        assert rx.on_frame(k * DT, (c + 1) % 16, True) == Verdict.WRONG_SEQUENCE
        rx.update(k * DT)
        assert rx.update((k + 1) * DT) in (LinkState.VALID, LinkState.FAULT)
        k, c = k + 2, c + 2
    assert rx.state == LinkState.FAULT and rx.bad_crc == 0


def test_timeout_after_k_missing_cycles_and_recovery():
    rx = started(SHORT)  # last good frame at k = 1
    for k in range(2, 2 + SHORT.timeout_cycles - 1):
        assert rx.update(k * DT) == LinkState.VALID
    assert rx.update((1 + SHORT.timeout_cycles) * DT) == LinkState.TIMEOUT
    k = 10
    assert feed(rx, k, 9) == Verdict.INITIAL  # re-synchronised after the timeout
    feed(rx, k + 1, 10)
    assert rx.state == LinkState.TIMEOUT
    feed(rx, k + 2, 11)
    assert rx.state == LinkState.VALID


def test_no_frame_at_all_times_out_from_the_first_update():
    rx = E2EReceiver(CFG, DT)
    for k in range(CFG.timeout_cycles):
        assert rx.update(k * DT) == LinkState.INIT
    assert rx.update(CFG.timeout_cycles * DT) == LinkState.TIMEOUT


@pytest.mark.parametrize("end", ["rig", "host"])
def test_with_the_preset_n_bad_crc_frames_are_a_crc_fault_a_cycle_before_the_timeout_and_it_stays_one(end):
    cfg = getattr(LINK, f"{end}_receiver")
    rx = E2EReceiver(cfg, DT)
    for k in range(10):
        feed(rx, k, k)
    k = 10
    for i in range(cfg.fault_after_bad_frames - 1):  # one fewer: tolerated
        assert feed(rx, k + i, k + i, crc_ok=False) == Verdict.BAD_CRC and rx.state == LinkState.VALID
    k += cfg.fault_after_bad_frames - 1
    assert feed(rx, k, k) == Verdict.OK_SOME_LOST and rx.state == LinkState.VALID
    for j in range(1, cfg.clear_after_good_frames):
        feed(rx, k + j, k + j)
    k += cfg.clear_after_good_frames
    assert rx.bad_count == 0
    for i in range(cfg.fault_after_bad_frames):
        assert rx.state == LinkState.VALID
        feed(rx, k + i, k + i, crc_ok=False)
    assert rx.state == LinkState.FAULT  # at the N-th bad frame: N cycles without a good frame, below the timeout
    assert (rx.bad_count, rx.bad_crc) == (cfg.fault_after_bad_frames, cfg.fault_after_bad_frames)
    for i in range(cfg.fault_after_bad_frames, cfg.fault_after_bad_frames + 20):  # the timeout does not overwrite it
        feed(rx, k + i, k + i, crc_ok=False)
        assert rx.state == LinkState.FAULT
    k += cfg.fault_after_bad_frames + 20
    assert feed(rx, k, k) == Verdict.INITIAL  # re-synchronised by the timeout, still FAULT until clear
    for j in range(1, cfg.clear_after_good_frames):
        assert rx.state == LinkState.FAULT
        feed(rx, k + j, k + j)
    assert rx.state == LinkState.VALID


def test_a_five_percent_random_drop_over_10_s_never_leaves_valid():
    """Lost frames are not bad frames: only timeout_cycles losses in a row would trip. The seeds' streams are
    checked to hold runs of 3 lost frames (so the test sees the case that used to trip), and none of 5."""
    for seed in range(3):
        drop = np.random.default_rng(seed).random(10_000) < 0.05
        drop[0] = False
        runs = np.diff(np.flatnonzero(np.diff(np.r_[0, drop.astype(int), 0])))[::2]
        assert runs.max() >= 3 and runs.max() < LINK.rig_receiver.timeout_cycles
        for cfg in (LINK.rig_receiver, LINK.host_receiver):
            rx = E2EReceiver(cfg, DT)
            for k in range(drop.size):
                if not drop[k]:
                    assert rx.on_frame(k * DT, k % 16, True) in (Verdict.OK, Verdict.OK_SOME_LOST, Verdict.INITIAL)
                assert rx.update(k * DT) == LinkState.VALID
            assert rx.counts["wrong_sequence"] == rx.counts["repeated"] == 0


def test_a_debounce_at_or_above_the_timeout_is_refused():
    with pytest.raises(ParameterError, match="below timeout_cycles"):
        validate_model(ReceiverConfig, {**CFG.model_dump(), "fault_after_bad_frames": 20}, "rx")
