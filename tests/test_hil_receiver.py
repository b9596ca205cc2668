"""E2E receiver state machine in simulated time (explicit timestamps, no sleeps)."""

import pytest

from hil.config import ReceiverConfig
from hil.receiver import E2EReceiver, LinkState, Verdict

DT = 1e-3
CFG = ReceiverConfig(
    max_delta_counter=2,
    fault_after_bad_frames=5,
    clear_after_good_frames=3,
    valid_after_good_frames_at_start=2,
    timeout_cycles=20,  # longer than the bad runs below, so only the debounce acts
)
SHORT = CFG.model_copy(update={"timeout_cycles": 4})


def feed(rx, k, counter, crc_ok=True):
    v = rx.on_frame(k * DT, counter % 16, crc_ok)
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
    assert feed(rx, 4, 7) == Verdict.WRONG_SEQUENCE  # delta 4 > 2: resynchronise to 7
    assert feed(rx, 5, 8) == Verdict.OK
    assert feed(rx, 6, 9, crc_ok=False) == Verdict.BAD_CRC
    assert feed(rx, 7, 9) == Verdict.OK  # bad CRC did not move the reference
    assert feed(rx, 8, 10 + 16) == Verdict.OK  # wrap-around


@pytest.mark.parametrize("kind", ["crc", "frozen"])
def test_fault_after_exactly_n_consecutive_bad_frames_and_clear_after_m_good(kind):
    rx = started()
    for i in range(CFG.fault_after_bad_frames):
        assert rx.state == LinkState.VALID
        if kind == "crc":
            feed(rx, 2 + i, 2 + i, crc_ok=False)
        else:
            feed(rx, 2 + i, 1)  # counter frozen at 1
    assert rx.state == LinkState.FAULT
    k = 2 + CFG.fault_after_bad_frames
    first = 2 if kind == "frozen" else k  # a frozen counter then resumes at 2
    # after a CRC burst the sender's counter has moved on by 5 (> max delta): the first intact
    # frame is WRONG_SEQUENCE (resynchronises), so clearing takes one frame more
    needed = CFG.clear_after_good_frames + (1 if kind == "crc" else 0)
    for j in range(needed):
        assert rx.state == LinkState.FAULT
        feed(rx, k + j, first + j)
    assert rx.state == LinkState.VALID


def test_a_good_frame_restarts_the_bad_count():
    rx = started()
    k, c = 2, 2
    for _ in range(10):
        for _ in range(CFG.fault_after_bad_frames - 1):
            feed(rx, k, c, crc_ok=False)
            k += 1
        feed(rx, k, c)
        k, c = k + 1, c + 1
    assert rx.state == LinkState.VALID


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
