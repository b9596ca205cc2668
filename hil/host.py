"""The host's protocol end of the rig link.

:class:`HostLink` sends command frames (counter, CRC, limits applied on the host side
too) and checks feedback frames with its own :class:`~hil.receiver.E2EReceiver`. The
round-trip latency comes from the echoed command counter: the send time of each of the
16 counter values is kept, so latencies of 16 cycles or more alias (reported as is).

Plausibility (after the E2E check, before a feedback frame is kept): the measured road-wheel angle
must be finite, within ``feedback_plausibility.wheel_angle_limit_rad`` and, against the last kept
frame, must not have moved faster than ``feedback_plausibility.wheel_rate_limit_rad_per_s`` over the
frames between them (counter delta times the cycle; not checked on the first frame after a
re-synchronisation). A frame that fails is counted (``rejected["implausible"]``), not kept, and the
first failure is latched (:attr:`HostLink.implausible`): the host's safety check takes it as the
reason for its safe state.

The work per frame and per command is compiled (:func:`link_receive`, :func:`link_command`)
over the link's preallocated arrays (:class:`LinkArrays`), so that the host's compiled cycle
(:mod:`hil.hostloop`) runs the same code; :class:`HostLink` is its Python face. Received frames
are staged as (identifier, length, payload as a little-endian uint64) in the arrays of
:class:`FrameStage`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from hil import codec as K
from hil.config import LinkConfig
from hil.fastcall import bind_trailing
from hil.receiver import (
    _BAD_CRC,
    _DUPLICATE,
    _INITIAL,
    _REPEATED,
    _WRONG_SEQUENCE,
    RX_STATE,
    E2EReceiver,
    LinkState,
    ReceiverArrays,
    receiver_on_frame,
    receiver_update,
)
from scenarios.core.jit import kernel

# link state array ``hl`` (float64; integers exact; "none yet" as -1)
HL_COUNTER = 0  # counter of the next command frame
HL_LAST_SENT = 1  # angle of the last command sent [rad]
HL_LAST_ECHO = 2  # last echoed command counter seen, -1: none
HL_N_LATENCY = 3  # latency samples written
HL_HAS_FEEDBACK = 4  # 1 once a valid feedback frame was kept
HL_FEEDBACK = 5  # the kept feedback frame's fields, K.Feedback order without crc_ok (8 values)
HL_HAS_STATUS = 13  # 1 while a status frame with a good CRC is kept
HL_STATUS = 14  # the kept status frame's fields, K.Status order without crc_ok (5 values)
HL_REJECTED = 19  # rejected frames: duplicate, repeated, wrong_sequence, bad_crc (verdict order), foreign, implausible
HL_IMPLAUSIBLE = 25  # first implausible feedback (IMPLAUSIBLE_*), 0: none
HL_IMPLAUSIBLE_VALUE = 26  # its measured angle [rad] (IMPLAUSIBLE_JUMP: the jump [rad])
N_HL = HL_IMPLAUSIBLE_VALUE + 1

# implausible feedback (HL_IMPLAUSIBLE)
IMPLAUSIBLE_NONE = 0
IMPLAUSIBLE_NONFINITE = 1
IMPLAUSIBLE_ANGLE = 2
IMPLAUSIBLE_JUMP = 3

# the feedback fields within hl (K.Feedback order)
(FB_COUNTER, FB_ECHO, FB_WHEEL, FB_COLUMN, FB_CURRENT, FB_VOLTAGE, FB_STATE,
 FB_FAULTS) = range(HL_FEEDBACK, HL_FEEDBACK + 8)
ST_COUNTER, ST_STATE, ST_FAULTS, ST_RX_REJECTED, ST_OVERRUNS = range(HL_STATUS, HL_STATUS + 5)
_REJ_FOREIGN = HL_REJECTED + 4
_REJ_IMPLAUSIBLE = HL_REJECTED + 5
#: the key and index in hl of each rejected count, in the order of the run's summary
REJECTED_KEYS = (("bad_crc", HL_REJECTED + _BAD_CRC - _DUPLICATE),
                 ("repeated", HL_REJECTED + _REPEATED - _DUPLICATE),
                 ("wrong_sequence", HL_REJECTED + _WRONG_SEQUENCE - _DUPLICATE), ("foreign", _REJ_FOREIGN),
                 ("duplicate", HL_REJECTED), ("implausible", _REJ_IMPLAUSIBLE))

# link parameter array ``hlp``
HLP_STEP = 0  # rate limit times the cycle [rad per cycle]
HLP_ANGLE_LIMIT = 1  # [rad]
HLP_FB_ANGLE_LIMIT = 2  # plausible measured angle [rad]
HLP_FB_STEP = 3  # plausible measured rate times the cycle [rad per frame]
N_HLP = 4


class FrameStage(NamedTuple):
    """Preallocated arrays for received frames: identifier, data length, payload (uint64, 0 unless 8 bytes)."""

    ids: np.ndarray
    lens: np.ndarray
    words: np.ndarray

    @classmethod
    def empty(cls, capacity: int) -> FrameStage:
        """A stage for ``capacity`` frames."""
        return cls(np.zeros(capacity, dtype=np.int64), np.zeros(capacity, dtype=np.int64),
                   np.zeros(capacity, dtype=np.uint64))

    def load(self, frames) -> int:
        """Copy python-can messages into the arrays; returns how many. More than ``capacity`` raise IndexError
        (:meth:`HostLink.stage_frames` splits a longer batch)."""
        ids, lens, words = self.ids, self.lens, self.words
        n = 0
        for msg in frames:
            data = msg.data
            size = len(data)
            ids[n] = msg.arbitration_id
            lens[n] = size
            words[n] = int.from_bytes(data, "little") if size == K.FRAME_LENGTH else 0
            n += 1
        return n


class LinkArrays(NamedTuple):
    """The host link's arrays for :func:`link_receive` and :func:`link_command` (modified in place)."""

    stage: FrameStage  # the frames received in the cycle
    hl: np.ndarray  # link state (HL_*)
    hlp: np.ndarray  # link parameters (HLP_*)
    sent_at: np.ndarray  # send time [s] of the command frame with each counter value, NaN: none sent
    latency_s: np.ndarray  # round-trip latency samples [s] (HL_N_LATENCY written)
    receiver: ReceiverArrays  # the feedback and status receiver
    layouts: K.MessageLayouts


# Python's min/max spelled out (``a`` on ties, so the sign of a zero result is Python's too)
@kernel
def _py_min(a, b):
    """Python's ``min(a, b)``."""
    return b if b < a else a  # noqa: FURB136


@kernel
def _py_max(a, b):
    """Python's ``max(a, b)``."""
    return b if b > a else a  # noqa: FURB136


@kernel
def plausible(wheel, counter, verdict, hl, hlp):
    """Whether measured angle ``wheel`` [rad] of a good feedback frame is plausible (module docstring).

    The first failure is latched in ``hl`` (HL_IMPLAUSIBLE, HL_IMPLAUSIBLE_VALUE)."""
    code = IMPLAUSIBLE_NONE
    value = wheel
    if not math.isfinite(wheel):
        code = IMPLAUSIBLE_NONFINITE
    elif abs(wheel) > hlp[HLP_FB_ANGLE_LIMIT]:
        code = IMPLAUSIBLE_ANGLE
    elif hl[HL_HAS_FEEDBACK] > 0.5 and verdict != _INITIAL:
        frames = (counter - int(hl[FB_COUNTER])) % K.COUNTER_MODULO
        value = wheel - hl[FB_WHEEL]
        if abs(value) > hlp[HLP_FB_STEP] * max(1, frames):
            code = IMPLAUSIBLE_JUMP
    if code == IMPLAUSIBLE_NONE:
        return True
    if hl[HL_IMPLAUSIBLE] == IMPLAUSIBLE_NONE:
        hl[HL_IMPLAUSIBLE] = code
        hl[HL_IMPLAUSIBLE_VALUE] = value
    return False


@kernel
def link_receive(t, n, link):
    """Staged frames 0..n-1 at time ``t`` [s]: E2E check, keep the newest good feedback and status, latency.

    The receiver's timeout check (:func:`hil.receiver.receiver_update`) is the caller's, once per cycle.
    """
    ids, lens, words = link.stage
    hl, hlp, sent_at, latency_s = link.hl, link.hlp, link.sent_at, link.latency_s
    rx, rxp = link.receiver
    fb_layout, st_layout = link.layouts.feedback, link.layouts.status
    for i in range(n):
        if ids[i] == K.FEEDBACK_ID and lens[i] == K.FRAME_LENGTH:
            word = words[i]
            (counter, echo, wheel, column, current, voltage, state, faults,
             crc_ok) = K.decode_feedback_word(word, fb_layout)
            verdict = receiver_on_frame(t, counter, crc_ok, float(word & np.uint64(0xFFFFFFFF)),
                                        float(word >> np.uint64(32)), rx, rxp)
            if verdict > _INITIAL:
                hl[HL_REJECTED + verdict - _DUPLICATE] += 1.0
                continue
            if not plausible(wheel, counter, verdict, hl, hlp):
                hl[_REJ_IMPLAUSIBLE] += 1.0
                continue
            hl[HL_HAS_FEEDBACK] = 1.0
            hl[FB_COUNTER] = counter
            hl[FB_ECHO] = echo
            hl[FB_WHEEL] = wheel
            hl[FB_COLUMN] = column
            hl[FB_CURRENT] = current
            hl[FB_VOLTAGE] = voltage
            hl[FB_STATE] = state
            hl[FB_FAULTS] = faults
            if echo != hl[HL_LAST_ECHO]:
                hl[HL_LAST_ECHO] = echo
                sent = sent_at[echo]
                j = int(hl[HL_N_LATENCY])
                if j < latency_s.shape[0] and math.isfinite(sent):
                    latency_s[j] = t - sent
                    hl[HL_N_LATENCY] = j + 1
        elif ids[i] == K.STATUS_ID and lens[i] == K.FRAME_LENGTH:
            counter, state, faults, rejected, overruns, crc_ok = K.decode_status_word(words[i], st_layout)
            if crc_ok:
                hl[HL_HAS_STATUS] = 1.0
                hl[ST_COUNTER] = counter
                hl[ST_STATE] = state
                hl[ST_FAULTS] = faults
                hl[ST_RX_REJECTED] = rejected
                hl[ST_OVERRUNS] = overruns
            else:
                hl[HL_REJECTED + _BAD_CRC - _DUPLICATE] += 1.0
        else:
            hl[_REJ_FOREIGN] += 1.0


@kernel
def link_command(t, wheel_angle_rad, enable, load_moment_nm, link):
    """The command payload for time ``t`` [s] (uint64): host-side rate and angle limits, then encode.

    A non-finite angle [rad] holds the last one sent and disables the rig; ``load_moment_nm`` is the
    load simulator's set point [N m] (sent as 0 when disabled).
    """
    hl, hlp, sent_at = link.hl, link.hlp, link.sent_at
    step = hlp[HLP_STEP]
    limit = hlp[HLP_ANGLE_LIMIT]
    last = hl[HL_LAST_SENT]
    if math.isfinite(wheel_angle_rad):
        target = _py_max(-limit, _py_min(limit, wheel_angle_rad))
        angle = last + _py_max(-step, _py_min(step, target - last))
    else:
        angle, enable = last, False
    hl[HL_LAST_SENT] = angle
    counter = int(hl[HL_COUNTER])
    word = K.encode_command_word(counter, K.MODE_POSITION if enable else K.MODE_DISABLED, angle,
                                 load_moment_nm if enable else 0.0, link.layouts.command)
    sent_at[counter] = t
    hl[HL_COUNTER] = (counter + 1) % K.COUNTER_MODULO
    return word


class HostLink:
    """The host's end of the rig link, over :attr:`arrays` (:class:`LinkArrays`; ``hl``, ``stage``, ... its fields)."""

    def __init__(self, cfg: LinkConfig, max_samples: int = 0) -> None:
        self.cfg = cfg
        self.codec = K.RigCodec()
        self.receiver = E2EReceiver(cfg.host_receiver, cfg.cycle_time_s)
        self.hl = np.zeros(N_HL)
        self.hl[HL_LAST_ECHO] = -1.0
        self.hlp = np.zeros(N_HLP)
        self.hlp[HLP_STEP] = cfg.limits.wheel_rate_limit_rad_per_s * cfg.cycle_time_s
        self.hlp[HLP_ANGLE_LIMIT] = cfg.limits.wheel_angle_limit_rad
        self.hlp[HLP_FB_ANGLE_LIMIT] = cfg.feedback_plausibility.wheel_angle_limit_rad
        self.hlp[HLP_FB_STEP] = cfg.feedback_plausibility.wheel_rate_limit_rad_per_s * cfg.cycle_time_s
        self.sent_at = np.full(K.COUNTER_MODULO, np.nan)
        self.latency_s = np.full(max_samples, np.nan)
        self.stage = FrameStage.empty(cfg.rx_budget_frames_per_cycle)
        self.arrays = LinkArrays(stage=self.stage, hl=self.hl, hlp=self.hlp, sent_at=self.sent_at,
                                 latency_s=self.latency_s, receiver=self.receiver.arrays, layouts=self.codec.layouts)
        # the kernels on their entry points, the arrays bound (hil.fastcall)
        self._receive = bind_trailing(link_receive, (0.0, 0), self.arrays)
        self._update = bind_trailing(receiver_update, (0.0,), *self.receiver.arrays)
        self._command = bind_trailing(link_command, (0.0, 0.0, True, 0.0), self.arrays)

    # the link's state, from its arrays
    @property
    def counter(self) -> int:
        """Counter of the next command frame."""
        return int(self.hl[HL_COUNTER])

    @counter.setter
    def counter(self, value: int) -> None:
        self.hl[HL_COUNTER] = int(value) % K.COUNTER_MODULO

    @property
    def feedback(self) -> K.Feedback | None:
        """The newest valid feedback frame (None before the first)."""
        if not self.hl[HL_HAS_FEEDBACK]:
            return None
        hl = self.hl
        return K.Feedback(counter=int(hl[FB_COUNTER]), command_counter_echo=int(hl[FB_ECHO]),
                          wheel_angle_rad=float(hl[FB_WHEEL]), column_angle_rad=float(hl[FB_COLUMN]),
                          motor_current_a=float(hl[FB_CURRENT]), motor_voltage_v=float(hl[FB_VOLTAGE]),
                          state=int(hl[FB_STATE]), faults=int(hl[FB_FAULTS]), crc_ok=True)

    @property
    def status(self) -> K.Status | None:
        """The newest status frame with a good CRC (None before the first, or once discarded)."""
        if not self.hl[HL_HAS_STATUS]:
            return None
        hl = self.hl
        return K.Status(counter=int(hl[ST_COUNTER]), state=int(hl[ST_STATE]), faults=int(hl[ST_FAULTS]),
                        rx_rejected=int(hl[ST_RX_REJECTED]), overruns=int(hl[ST_OVERRUNS]), crc_ok=True)

    @property
    def rejected(self) -> dict[str, int]:
        return {key: int(self.hl[i]) for key, i in REJECTED_KEYS}

    @property
    def implausible(self) -> tuple[int, float] | None:
        """The first implausible feedback: (IMPLAUSIBLE_* code, its angle or jump [rad]); None if none."""
        code = int(self.hl[HL_IMPLAUSIBLE])
        return None if code == IMPLAUSIBLE_NONE else (code, float(self.hl[HL_IMPLAUSIBLE_VALUE]))

    @property
    def link_state(self) -> LinkState:
        return LinkState(int(self.receiver.rx[RX_STATE]))

    def command(self, t: float, wheel_angle_rad: float, enable: bool = True,
                load_moment_nm: float = 0.0) -> tuple[int, bytes]:
        """The command frame for time ``t``: host-side rate and angle limits, then encode."""
        word = self._command(t, wheel_angle_rad, enable, load_moment_nm)
        return K.COMMAND_ID, word.to_bytes(K.FRAME_LENGTH, "little")

    def stage_frames(self, t: float, frames) -> int:
        """Stage ``frames`` for :func:`link_receive`; returns the staged count.

        Full stages beyond the capacity are received here."""
        cap = self.stage.ids.shape[0]
        if not isinstance(frames, (list, tuple)):
            frames = list(frames)
        while len(frames) > cap:
            self._receive(t, self.stage.load(frames[:cap]))
            frames = frames[cap:]
        return self.stage.load(frames)

    def receive(self, t: float, frames) -> None:
        """Check and keep the frames received at ``t`` [s], then the receiver's timeout check."""
        self._receive(t, self.stage_frames(t, frames))
        self._update(t)

    def latencies(self) -> np.ndarray:
        return self.latency_s[: int(self.hl[HL_N_LATENCY])]
