"""E2E receiver state machine, the same on both ends of the rig link. Pure logic, explicit time.

Per frame, :meth:`E2EReceiver.on_frame` gives a verdict in the manner of AUTOSAR E2E
profile 2's check (delta = (counter - last) mod 16):

- ``BAD_CRC``: the CRC does not match (counter not trusted, reference not moved);
- ``REPEATED``: delta 0 (duplicate or frozen counter; reference not moved);
- ``OK`` (delta 1) and ``OK_SOME_LOST`` (2 <= delta <= max_delta_counter);
- ``WRONG_SEQUENCE``: larger delta (reordered, or too many lost); the reference
  re-synchronises to the received counter, so one jump costs one bad frame;
- ``INITIAL``: the first intact frame at start or after a timeout (no reference yet).

The link state, advanced once per cycle by :meth:`E2EReceiver.update` at time ``t``:

- ``INIT`` -> ``VALID`` after ``valid_after_good_frames_at_start`` consecutive good frames;
- ``VALID`` -> ``FAULT`` after ``fault_after_bad_frames`` consecutive bad frames;
- ``FAULT`` -> ``VALID`` after ``clear_after_good_frames`` consecutive good frames;
- any state -> ``TIMEOUT`` when no good frame arrived for ``timeout_cycles`` cycles
  (``t - t_last_good >= (timeout_cycles - 0.5) cycle``: half a cycle of slack for jitter);
  ``TIMEOUT`` -> ``VALID`` after ``clear_after_good_frames`` consecutive good frames.

Only ``VALID`` lets the data through (:attr:`E2EReceiver.usable`). Good = OK, OK_SOME_LOST,
INITIAL; bad = BAD_CRC, REPEATED, WRONG_SEQUENCE. A bad frame resets the good run and a
good frame resets the bad run. No clock is read here: every call takes the time.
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
    REPEATED = 3
    WRONG_SEQUENCE = 4
    BAD_CRC = 5


GOOD_VERDICTS = frozenset({Verdict.OK, Verdict.OK_SOME_LOST, Verdict.INITIAL})
#: the key of each verdict in :attr:`E2EReceiver.counts` and the ends' ``rejected`` counts (lower-case name)
COUNT_KEY = {v: v.name.lower() for v in Verdict}


class LinkState(IntEnum):
    INIT = 0
    VALID = 1
    FAULT = 2
    TIMEOUT = 3


# receiver state array ``rx`` (float64; counters and states as exact integers, "none yet" as -1 or NaN)
RX_STATE = 0  # LinkState
RX_LAST_COUNTER = 1  # reference counter, -1: none (start, or re-synchronising after a timeout)
RX_T_LAST_GOOD = 2  # [s], NaN: no good frame yet
RX_T_START = 3  # [s] time of the first call, NaN before
RX_GOOD_RUN = 4
RX_BAD_RUN = 5
RX_COUNTS = 6  # frames per verdict: rx[RX_COUNTS + verdict]
N_RX = RX_COUNTS + len(Verdict)

# receiver parameter array ``rxp`` (float64, from ReceiverConfig and the cycle time)
RXP_MAX_DELTA = 0
RXP_FAULT_AFTER = 1
RXP_CLEAR_AFTER = 2
RXP_VALID_AFTER = 3
RXP_TIMEOUT_S = 4  # (timeout_cycles - 0.5) cycles [s]
N_RXP = 5

# the enums' values as plain ints for the compiled code (verdicts 0.._INITIAL are good)
_OK, _OK_SOME_LOST, _INITIAL, _REPEATED, _WRONG_SEQUENCE, _BAD_CRC = (v.value for v in Verdict)
_INIT, _VALID, _FAULT, _TIMEOUT = (s.value for s in LinkState)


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
    return rx


def receiver_params(cfg: ReceiverConfig, cycle_time_s: float) -> np.ndarray:
    rxp = np.zeros(N_RXP)
    rxp[RXP_MAX_DELTA] = cfg.max_delta_counter
    rxp[RXP_FAULT_AFTER] = cfg.fault_after_bad_frames
    rxp[RXP_CLEAR_AFTER] = cfg.clear_after_good_frames
    rxp[RXP_VALID_AFTER] = cfg.valid_after_good_frames_at_start
    rxp[RXP_TIMEOUT_S] = (cfg.timeout_cycles - 0.5) * float(cycle_time_s)
    return rxp


@kernel
def receiver_on_frame(t, counter, crc_ok, rx, rxp):
    """Check one received frame at time ``t`` [s]; returns its verdict (int of :class:`Verdict`)."""
    if math.isnan(rx[RX_T_START]):
        rx[RX_T_START] = t
    if not crc_ok:
        verdict = _BAD_CRC
    elif rx[RX_LAST_COUNTER] < 0.0:
        verdict = _INITIAL
        rx[RX_LAST_COUNTER] = counter
    else:
        delta = (counter - int(rx[RX_LAST_COUNTER])) % COUNTER_MODULO
        if delta == 0:
            verdict = _REPEATED
        elif delta == 1:
            verdict = _OK
        elif delta <= rxp[RXP_MAX_DELTA]:
            verdict = _OK_SOME_LOST
        else:
            verdict = _WRONG_SEQUENCE
        if verdict != _REPEATED:
            rx[RX_LAST_COUNTER] = counter
    rx[RX_COUNTS + verdict] += 1.0
    state = rx[RX_STATE]
    if verdict <= _INITIAL:
        rx[RX_GOOD_RUN] += 1.0
        rx[RX_BAD_RUN] = 0.0
        rx[RX_T_LAST_GOOD] = t
        if ((state == _INIT and rx[RX_GOOD_RUN] >= rxp[RXP_VALID_AFTER])
                or (state in (_FAULT, _TIMEOUT) and rx[RX_GOOD_RUN] >= rxp[RXP_CLEAR_AFTER])):
            rx[RX_STATE] = _VALID
    else:
        rx[RX_BAD_RUN] += 1.0
        rx[RX_GOOD_RUN] = 0.0
        if state == _VALID and rx[RX_BAD_RUN] >= rxp[RXP_FAULT_AFTER]:
            rx[RX_STATE] = _FAULT
    return verdict


@kernel
def receiver_update(t, rx, rxp):
    """End of the cycle at ``t`` [s]: check the timeout; returns the link state (int of :class:`LinkState`)."""
    if math.isnan(rx[RX_T_START]):
        rx[RX_T_START] = t
    reference = rx[RX_T_START] if math.isnan(rx[RX_T_LAST_GOOD]) else rx[RX_T_LAST_GOOD]
    if rx[RX_STATE] != _TIMEOUT and t - reference >= rxp[RXP_TIMEOUT_S]:
        rx[RX_STATE] = _TIMEOUT
        rx[RX_LAST_COUNTER] = -1.0  # the next intact frame is INITIAL (re-synchronise)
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
        self._on_frame = bind_trailing(receiver_on_frame, (0.0, 0, True), self.rx, self.rxp)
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
    def bad_run(self) -> int:
        return int(self.rx[RX_BAD_RUN])

    @property
    def counts(self) -> dict[str, int]:
        """Frames per verdict (lower-case verdict name)."""
        return {COUNT_KEY[v]: int(self.rx[RX_COUNTS + v]) for v in Verdict}

    def on_frame(self, t: float, counter: int, crc_ok: bool) -> Verdict:
        """Check one received frame at time ``t``."""
        return Verdict(self._on_frame(t, counter, crc_ok))

    def update(self, t: float) -> LinkState:
        """End of the cycle at ``t``: check the timeout; returns the link state."""
        return LinkState(self._update(t))
