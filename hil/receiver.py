"""E2E receiver state machine, the same on both ends of the rig link. Pure logic, explicit time.

Per frame, :meth:`E2EReceiver.on_frame` gives a verdict in the manner of AUTOSAR E2E
profile 2's check, with the counter judged against the last *good* frame and the time since it
(delta = (counter - last good counter) mod 16; ``e`` = cycles since the last good frame, rounded):

- ``BAD_CRC``: the CRC does not match (counter not trusted, reference not moved);
- ``DUPLICATE``: delta 0 and the same payload as the last good frame (a frame delivered twice: no
  new data, neither good nor bad);
- ``REPEATED``: delta 0 with another payload (a frozen counter; reference not moved);
- ``OK`` (delta 1) and ``OK_SOME_LOST`` (2 <= delta <= allowed): frames were lost, as many as the
  time since the last good frame allows: ``allowed = max(max_delta_counter, e + max_delta_counter - 1)``
  (the sender sends one frame a cycle, so after three lost frames the next has delta 4 with e = 4;
  ``max_delta_counter - 1`` is the slack for a frame that arrives a cycle early or late);
- ``WRONG_SEQUENCE``: any other delta. Ahead of the reference (delta <= 8) the reference
  re-synchronises to the received counter, so one jump costs one bad frame; behind it (delta > 8, an
  old frame that arrives after a newer one) the reference stays, and the swap counts as two bad
  frames (the old one and the one that overtook it);
- ``INITIAL``: the first intact frame at start or after a timeout (no reference yet).

Good = OK, OK_SOME_LOST, INITIAL; bad = REPEATED, WRONG_SEQUENCE, BAD_CRC; DUPLICATE is neither.
Debounce: a good frame extends the good run and, once the run reaches ``clear_after_good_frames``,
clears the bad count; a bad frame ends the good run and adds to the bad count. So the bad count
holds the bad frames since the link was last clean for ``clear_after_good_frames`` frames in a row
(a pattern such as good, bad, good, bad, ... accumulates; lost frames are not bad frames). A link
that keeps swapping frames pairwise (good, old, -, good, old, ...) adds two a pair and faults at the
second pair of a debounce of 4, in three cycles.

The link state, advanced per frame and once per cycle by :meth:`E2EReceiver.update` at time ``t``:

- ``INIT`` -> ``VALID`` after ``valid_after_good_frames_at_start`` consecutive good frames;
- ``VALID`` -> ``FAULT`` when the bad count reaches ``fault_after_bad_frames``;
- ``FAULT`` -> ``VALID`` and ``TIMEOUT`` -> ``VALID`` after ``clear_after_good_frames`` consecutive
  good frames;
- ``INIT``/``VALID`` -> ``TIMEOUT`` when no good frame arrived for ``timeout_cycles`` cycles
  (``t - t_last_good >= (timeout_cycles - 0.5) cycle``: half a cycle of slack for jitter); the next
  intact frame is INITIAL. In ``FAULT`` the timeout re-synchronises the reference the same way but
  the state stays ``FAULT``: the link is already unusable and its reason (CRC or sequence) is kept.

The presets choose ``fault_after_bad_frames`` below ``timeout_cycles`` (one frame a cycle: N bad
frames in a row are N cycles without a good frame), so a run of bad frames is a FAULT one cycle
before it would be a timeout. Only ``VALID`` lets the data through (:attr:`E2EReceiver.usable`). No
clock is read here: every call takes the time.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from hil.codec import COUNTER_MODULO
from hil.config import ReceiverConfig
from hil.fastcall import bind_trailing
from scenarios.core.jit import kernel


class Verdict(IntEnum):
    OK = 0
    OK_SOME_LOST = 1
    INITIAL = 2
    DUPLICATE = 3
    REPEATED = 4
    WRONG_SEQUENCE = 5
    BAD_CRC = 6


GOOD_VERDICTS = frozenset({Verdict.OK, Verdict.OK_SOME_LOST, Verdict.INITIAL})
BAD_VERDICTS = frozenset({Verdict.REPEATED, Verdict.WRONG_SEQUENCE, Verdict.BAD_CRC})
#: the key of each verdict in :attr:`E2EReceiver.counts` and the ends' ``rejected`` counts (lower-case name)
COUNT_KEY = {v: v.name.lower() for v in Verdict}


class LinkState(IntEnum):
    INIT = 0
    VALID = 1
    FAULT = 2
    TIMEOUT = 3


# receiver state array ``rx`` (float64; counters and states as exact integers, "none yet" as -1 or NaN)
RX_STATE = 0  # LinkState
RX_LAST_COUNTER = 1  # reference counter (of the last good frame), -1: none (start, or re-synchronising)
RX_T_LAST_GOOD = 2  # [s], NaN: no good frame yet
RX_T_START = 3  # [s] time of the first call, NaN before
RX_GOOD_RUN = 4  # consecutive good frames
RX_BAD_COUNT = 5  # bad frames since the last clean run of clear_after_good_frames good ones
RX_BAD_CRC = 6  # of RX_BAD_COUNT, those with a bad CRC (the rest: sequence errors)
RX_LAST_LO = 7  # payload of the last good frame, low and high 32 bits (-1: unknown), for DUPLICATE
RX_LAST_HI = 8
RX_COUNTS = 9  # frames per verdict: rx[RX_COUNTS + verdict]
N_RX = RX_COUNTS + len(Verdict)

# receiver parameter array ``rxp`` (float64, from ReceiverConfig and the cycle time)
RXP_MAX_DELTA = 0
RXP_FAULT_AFTER = 1
RXP_CLEAR_AFTER = 2
RXP_VALID_AFTER = 3
RXP_TIMEOUT_S = 4  # (timeout_cycles - 0.5) cycles [s]
RXP_CYCLE_S = 5  # the sender's cycle [s] (one frame per cycle)
N_RXP = 6

# the enums' values as plain ints for the compiled code (verdicts 0.._INITIAL are good, from _REPEATED on bad)
_OK, _OK_SOME_LOST, _INITIAL, _DUPLICATE, _REPEATED, _WRONG_SEQUENCE, _BAD_CRC = (v.value for v in Verdict)
_INIT, _VALID, _FAULT, _TIMEOUT = (s.value for s in LinkState)
#: a counter delta above this is a frame behind the reference (an old one), not a jump ahead
_HALF = COUNTER_MODULO // 2
#: ``word_lo``/``word_hi`` of a frame whose payload is not given (never a DUPLICATE)
NO_PAYLOAD = -1.0


class ReceiverArrays(NamedTuple):
    """One receiver's arrays for compiled callers."""

    rx: np.ndarray  # state (RX_*)
    rxp: np.ndarray  # parameters (RXP_*)


def receiver_state() -> np.ndarray:
    """A fresh receiver state (INIT, no reference, no frames)."""
    rx = np.zeros(N_RX)
    rx[RX_STATE] = _INIT
    rx[RX_LAST_COUNTER] = -1.0
    rx[RX_T_LAST_GOOD] = rx[RX_T_START] = math.nan
    rx[RX_LAST_LO] = rx[RX_LAST_HI] = NO_PAYLOAD
    return rx


def receiver_params(cfg: ReceiverConfig, cycle_time_s: float) -> np.ndarray:
    rxp = np.zeros(N_RXP)
    rxp[RXP_MAX_DELTA] = cfg.max_delta_counter
    rxp[RXP_FAULT_AFTER] = cfg.fault_after_bad_frames
    rxp[RXP_CLEAR_AFTER] = cfg.clear_after_good_frames
    rxp[RXP_VALID_AFTER] = cfg.valid_after_good_frames_at_start
    rxp[RXP_TIMEOUT_S] = (cfg.timeout_cycles - 0.5) * float(cycle_time_s)
    rxp[RXP_CYCLE_S] = float(cycle_time_s)
    return rxp


def payload_halves(data) -> tuple[float, float]:
    """A payload (bytes) as the (low, high) 32-bit halves that :func:`receiver_on_frame` compares."""
    word = int.from_bytes(bytes(data), "little")
    return float(word & 0xFFFFFFFF), float(word >> 32)


@kernel
def _sequence_verdict(t, counter, word_lo, word_hi, rx, rxp):
    """Verdict of an intact frame against the reference (module docstring); moves the reference."""
    if rx[RX_LAST_COUNTER] < 0.0:
        rx[RX_LAST_COUNTER] = counter
        return _INITIAL
    delta = (counter - int(rx[RX_LAST_COUNTER])) % COUNTER_MODULO
    if delta == 0:
        if word_lo >= 0.0 and word_lo == rx[RX_LAST_LO] and word_hi == rx[RX_LAST_HI]:
            return _DUPLICATE
        return _REPEATED
    max_delta = rxp[RXP_MAX_DELTA]
    elapsed = math.floor((t - rx[RX_T_LAST_GOOD]) / rxp[RXP_CYCLE_S] + 0.5)
    allowed = max(max_delta, elapsed + max_delta - 1.0)
    if delta <= allowed:
        rx[RX_LAST_COUNTER] = counter
        return _OK if delta == 1 else _OK_SOME_LOST
    if delta <= _HALF:
        rx[RX_LAST_COUNTER] = counter  # a jump ahead: re-synchronise (one bad frame)
    else:
        rx[RX_BAD_COUNT] += 1.0  # an old frame: it and the frame that overtook it (receiver_on_frame adds one)
    return _WRONG_SEQUENCE


@kernel
def receiver_on_frame(t, counter, crc_ok, word_lo, word_hi, rx, rxp):
    """Check one received frame at time ``t`` [s]; returns its verdict (int of :class:`Verdict`).

    ``word_lo``/``word_hi``: the payload's 32-bit halves (:func:`payload_halves`), or :data:`NO_PAYLOAD`.
    """
    if math.isnan(rx[RX_T_START]):
        rx[RX_T_START] = t
    verdict = _sequence_verdict(t, counter, word_lo, word_hi, rx, rxp) if crc_ok else _BAD_CRC
    rx[RX_COUNTS + verdict] += 1.0
    state = rx[RX_STATE]
    if verdict <= _INITIAL:
        rx[RX_GOOD_RUN] += 1.0
        rx[RX_T_LAST_GOOD] = t
        rx[RX_LAST_LO] = word_lo
        rx[RX_LAST_HI] = word_hi
        if rx[RX_GOOD_RUN] >= rxp[RXP_CLEAR_AFTER]:
            rx[RX_BAD_COUNT] = 0.0
            rx[RX_BAD_CRC] = 0.0
        if ((state == _INIT and rx[RX_GOOD_RUN] >= rxp[RXP_VALID_AFTER])
                or (state in (_FAULT, _TIMEOUT) and rx[RX_GOOD_RUN] >= rxp[RXP_CLEAR_AFTER])):
            rx[RX_STATE] = _VALID
    elif verdict >= _REPEATED:
        rx[RX_BAD_COUNT] += 1.0
        if verdict == _BAD_CRC:
            rx[RX_BAD_CRC] += 1.0
        rx[RX_GOOD_RUN] = 0.0
        if state == _VALID and rx[RX_BAD_COUNT] >= rxp[RXP_FAULT_AFTER]:
            rx[RX_STATE] = _FAULT
    return verdict


@kernel
def receiver_update(t, rx, rxp):
    """End of the cycle at ``t`` [s]: check the timeout; returns the link state (int of :class:`LinkState`)."""
    if math.isnan(rx[RX_T_START]):
        rx[RX_T_START] = t
    reference = rx[RX_T_START] if math.isnan(rx[RX_T_LAST_GOOD]) else rx[RX_T_LAST_GOOD]
    state = rx[RX_STATE]
    if state != _TIMEOUT and t - reference >= rxp[RXP_TIMEOUT_S]:
        if state != _FAULT:  # a FAULT keeps its reason; either way the next intact frame re-synchronises
            rx[RX_STATE] = _TIMEOUT
        rx[RX_LAST_COUNTER] = -1.0
        rx[RX_GOOD_RUN] = 0.0
    return int(rx[RX_STATE])


class E2EReceiver:
    """Counter/CRC checker, debouncer and timeout monitor of one received message.

    The state lives in :attr:`rx` (``RX_*`` indices) for the compiled callers (:mod:`hil.host`);
    this class calls the same kernels.
    """

    def __init__(self, cfg: ReceiverConfig, cycle_time_s: float) -> None:
        self.cfg = cfg
        self.cycle_time_s = float(cycle_time_s)
        self.rx = receiver_state()
        self.rxp = receiver_params(cfg, self.cycle_time_s)
        self.arrays = ReceiverArrays(self.rx, self.rxp)
        # the kernels on their entry points, the arrays bound (hil.fastcall)
        self._on_frame = bind_trailing(receiver_on_frame, (0.0, 0, True, 0.0, 0.0), self.rx, self.rxp)
        self._update = bind_trailing(receiver_update, (0.0,), self.rx, self.rxp)

    @property
    def state(self) -> LinkState:
        return LinkState(int(self.rx[RX_STATE]))

    @property
    def usable(self) -> bool:
        return self.rx[RX_STATE] == LinkState.VALID

    @property
    def last_counter(self) -> int | None:
        c = self.rx[RX_LAST_COUNTER]
        return None if c < 0.0 else int(c)

    @property
    def t_last_good(self) -> float | None:
        t = self.rx[RX_T_LAST_GOOD]
        return None if math.isnan(t) else float(t)

    @property
    def t_start(self) -> float | None:
        t = self.rx[RX_T_START]
        return None if math.isnan(t) else float(t)

    @property
    def good_run(self) -> int:
        return int(self.rx[RX_GOOD_RUN])

    @property
    def counts(self) -> dict[str, int]:
        """Frames per verdict (lower-case verdict name)."""
        return {COUNT_KEY[v]: int(self.rx[RX_COUNTS + v]) for v in Verdict}

    @property
    def bad_count(self) -> int:
        """Bad frames since the link was last clean (module docstring)."""
        return int(self.rx[RX_BAD_COUNT])

    @property
    def bad_crc(self) -> int:
        """Of :attr:`bad_count`, the frames with a bad CRC."""
        return int(self.rx[RX_BAD_CRC])

    def on_frame(self, t: float, counter: int, crc_ok: bool, data=None) -> Verdict:
        """Check one received frame at time ``t``; ``data``: its payload (bytes), for telling a duplicate."""
        lo, hi = (NO_PAYLOAD, NO_PAYLOAD) if data is None else payload_halves(data)
        return Verdict(self._on_frame(t, counter, crc_ok, lo, hi))

    def update(self, t: float) -> LinkState:
        """End of the cycle at ``t``: check the timeout; returns the link state."""
        return LinkState(self._update(t))
