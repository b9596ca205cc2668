"""The HIL host: the co-simulation's compiled tick with the road-wheel angle from the rig over CAN.

:class:`HilHost` runs one variant built by the composition root with ``actuator="rig"``
(:data:`scenarios.runtime.loop.ACTUATOR_RIG`). Host cycle k (one link cycle = one base tick):

1. receive: the feedback frames that arrived since cycle k-1 go through :class:`~hil.host.HostLink`
   (E2E check, debounce, timeout, echoed-counter latency);
2. safety (see below); the newest valid measured road-wheel angle goes to the loop's input port;
3. :func:`scenarios.runtime.loop.loop_tick` (vehicle, firing, driver, FOMA: the same compiled code as
   ``foma run``) writes trace row k and publishes the wheel-angle command;
4. send: the command frame (host-side rate and angle limits in :meth:`HostLink.command`).

The rig acts on command k in its tick k, so the measured angle the host uses in cycle k is the
rig's sample of tick k-1: one cycle of transport latency on top of the rig's own dead time.

Safety (fail safe, lose nothing). Implausible feedback (:mod:`hil.host`: a measured angle that is
not finite, beyond ``feedback_plausibility.wheel_angle_limit_rad`` or that moved faster than
``wheel_rate_limit_rad_per_s``) puts the host into the safe state at once, armed or not. The host
is *armed* once a valid feedback frame reports the rig active without faults (a rig that is not
armed within ``startup_cycles`` aborts the run; heartbeats received before arming are discarded: a
rig started before the host reports its command timeout there until the host's first commands
arrive). Armed, any of: the feedback link leaving VALID (timeout: no valid frame for
``timeout_cycles``; E2E fault after ``fault_after_bad_frames`` bad frames, a cycle before the
timeout, its reason with the CRC and sequence counts), a fault bit or the fault state in a valid
feedback or status frame, or a non-finite command puts the host into the **safe state** at that
cycle: the rig is
commanded to *disabled* from then on, the FOMA correction is ramped linearly to zero over
``ramp_s``, the vehicle is steered by the driver's mechanical steering (the previous cycle's
command, no rig in the path), and the run ends when the ramp is done, marked aborted with the
reason. Every trace row up to the last cycle run is kept. A stop request (SIGINT/SIGTERM) takes the
same path, with the reason ``signal``.

Steps 1-4 run in one compiled call, :func:`host_cycle`, over preallocated arrays in named records
(the host's :class:`HostArrays`, the link's :class:`hil.host.LinkArrays` with its receiver's, the
loop's workspace); Python stages the received frames (:class:`hil.host.FrameStage`) and turns the
returned command payload into bytes. The safety verdict is a reason code
(:func:`safety_check`), worded once when the reason is read (:attr:`HilHost.abort_reason`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from hil import codec as K
from hil.config import LinkConfig
from hil.fastcall import bind_trailing
from hil.host import (
    FB_FAULTS,
    FB_STATE,
    FB_WHEEL,
    HL_HAS_FEEDBACK,
    HL_HAS_STATUS,
    HL_IMPLAUSIBLE,
    HL_IMPLAUSIBLE_VALUE,
    IMPLAUSIBLE_ANGLE,
    IMPLAUSIBLE_JUMP,
    IMPLAUSIBLE_NONE,
    IMPLAUSIBLE_NONFINITE,
    ST_FAULTS,
    ST_STATE,
    HostLink,
    _py_max,
    link_command,
    link_receive,
)
from hil.receiver import _FAULT, _TIMEOUT, _VALID, RX_BAD_COUNT, RX_BAD_CRC, RX_STATE, LinkState, receiver_update
from scenarios.core.jit import kernel
from scenarios.runtime import loop as L
from scenarios.runtime.columns import N_COLUMNS

#: seconds over which the FOMA correction is ramped out in the safe state
DEFAULT_RAMP_S = 0.1
#: cycles the rig has to become active at the start
DEFAULT_STARTUP_CYCLES = 500

# host state array ``hc`` (float64; integers exact; "none" as -1)
HC_ARMED = 0
HC_SAFE_SINCE = 1  # cycle the safe state was entered, -1: not entered
HC_DONE = 2
HC_STOP = 3  # 1: a stop was requested (signal)
HC_LAST_TICK = 4  # last cycle run, -1: none
HC_REASON = 5  # reason code (REASON_*) of the safe state
HC_REASON_DETAIL = 6  # the link state (REASON_NOT_ACTIVE), the fault bits (REASON_RIG_FAULT, REASON_STATUS_FAULT),
#   the CRC errors among the bad frames (REASON_FEEDBACK_FAULT) or the IMPLAUSIBLE_* code (REASON_IMPLAUSIBLE_FEEDBACK)
HC_REASON_VALUE = 7  # the bad frames (REASON_FEEDBACK_FAULT), the angle or jump [rad] (REASON_IMPLAUSIBLE_FEEDBACK)
N_HC = 8

# host parameter array ``hcp``
HCP_RAMP_TICKS = 0
HCP_STARTUP_CYCLES = 1
HCP_N_TICKS = 2
N_HCP = 3


class HostArrays(NamedTuple):
    """The host's own arrays for :func:`host_cycle`."""

    hc: np.ndarray  # host state (HC_*)
    hcp: np.ndarray  # host parameters (HCP_*)


def host_arrays(ramp_ticks: int, startup_cycles: int, n_ticks: int) -> HostArrays:
    """Host state before cycle 0 (not armed, no safe state, no cycle run) and its parameters [cycles]."""
    hc = np.zeros(N_HC)
    hc[HC_SAFE_SINCE] = hc[HC_LAST_TICK] = -1.0
    hcp = np.zeros(N_HCP)
    hcp[HCP_RAMP_TICKS] = ramp_ticks
    hcp[HCP_STARTUP_CYCLES] = startup_cycles
    hcp[HCP_N_TICKS] = n_ticks
    return HostArrays(hc, hcp)


# reasons for the safe state
REASON_NONE = 0
REASON_NOT_ACTIVE = 1  # not armed within the start-up cycles
REASON_FEEDBACK_TIMEOUT = 2
REASON_FEEDBACK_FAULT = 3
REASON_RIG_FAULT = 4  # fault bits or fault state in the feedback
REASON_STATUS_FAULT = 5  # fault bits or fault state in the status heartbeat
REASON_NONFINITE_COMMAND = 6
REASON_STOP = 7  # stop requested (signal)
REASON_EXTERNAL = 8  # HilHost.enter_safe_state
REASON_IMPLAUSIBLE_FEEDBACK = 9  # measured wheel angle not finite, beyond the plausible angle, or too fast


def _fault_names(bits: int) -> str:
    names = [n for b, n in ((K.FAULT_TIMEOUT, "command timeout"), (K.FAULT_E2E, "command E2E"),
                            (K.FAULT_RANGE, "command range"), (K.FAULT_OVERRUN, "rig overrun")) if bits & b]
    return ", ".join(names) or f"state fault (bits {bits:#x})"


@kernel
def safety_check(k, command_rad, hc, hcp, hl, rx):
    """Reason code (``REASON_*``) for the safe state in cycle ``k``, given the last command [rad]; REASON_NONE if none.

    Implausible feedback is a reason armed or not. Not yet armed: arms on a valid feedback frame that
    reports the rig active without faults (and discards the status kept so far), or fails after the
    start-up cycles. Writes the detail into hc.
    """
    if hl[HL_IMPLAUSIBLE] != IMPLAUSIBLE_NONE:
        hc[HC_REASON_DETAIL] = hl[HL_IMPLAUSIBLE]
        hc[HC_REASON_VALUE] = hl[HL_IMPLAUSIBLE_VALUE]
        return REASON_IMPLAUSIBLE_FEEDBACK
    if hc[HC_ARMED] < 0.5:
        if (rx[RX_STATE] == _VALID and hl[HL_HAS_FEEDBACK] > 0.5 and hl[FB_STATE] == K.STATE_ACTIVE
                and hl[FB_FAULTS] == 0.0):
            hc[HC_ARMED] = 1.0
            hl[HL_HAS_STATUS] = 0.0  # a heartbeat from before the rig went active is stale (e.g. its start-up timeout)
        elif k >= hcp[HCP_STARTUP_CYCLES]:
            hc[HC_REASON_DETAIL] = rx[RX_STATE]
            return REASON_NOT_ACTIVE
        return REASON_NONE
    state = rx[RX_STATE]
    if state == _TIMEOUT:
        return REASON_FEEDBACK_TIMEOUT
    if state == _FAULT:
        hc[HC_REASON_DETAIL] = rx[RX_BAD_CRC]
        hc[HC_REASON_VALUE] = rx[RX_BAD_COUNT]
        return REASON_FEEDBACK_FAULT
    if hl[FB_FAULTS] != 0.0 or hl[FB_STATE] == K.STATE_FAULT:
        hc[HC_REASON_DETAIL] = hl[FB_FAULTS]
        return REASON_RIG_FAULT
    if hl[HL_HAS_STATUS] > 0.5 and (hl[ST_FAULTS] != 0.0 or hl[ST_STATE] == K.STATE_FAULT):
        hc[HC_REASON_DETAIL] = hl[ST_FAULTS]
        return REASON_STATUS_FAULT
    if not math.isfinite(command_rad):
        return REASON_NONFINITE_COMMAND
    return REASON_NONE


@kernel
def host_cycle(k, t, n_frames, host, link, loop, ws, traces):
    """Host cycle ``k`` at link time ``t`` [s] with ``n_frames`` staged frames (module docstring, steps 1-4).

    ``host``: :class:`HostArrays`; ``link``: :class:`hil.host.LinkArrays`; ``loop``, ``ws``, ``traces``: the
    arguments of :func:`scenarios.runtime.loop.loop_tick` (its port ``ws.io`` carries the measured angle in
    and the command out). Returns the command payload (uint64).
    """
    hc, hcp = host
    io = ws.io
    hl = link.hl
    rx, rxp = link.receiver
    link_receive(t, n_frames, link)
    receiver_update(t, rx, rxp)
    if hc[HC_SAFE_SINCE] < 0.0:
        reason = safety_check(k, io[L.IO_COMMAND], hc, hcp, hl, rx)
        if reason == REASON_NONE and hc[HC_STOP] > 0.5:
            reason = REASON_STOP
        if reason != REASON_NONE:
            hc[HC_SAFE_SINCE] = k
            hc[HC_REASON] = reason
    safe_since = hc[HC_SAFE_SINCE]
    if safe_since < 0.0:
        if hl[HL_HAS_FEEDBACK] > 0.5 and rx[RX_STATE] == _VALID:
            io[L.IO_WHEEL_IN] = hl[FB_WHEEL]
    else:
        # the rig is disabled: the driver's mechanical steering (last cycle's command) steers
        if k > safe_since and math.isfinite(io[L.IO_COMMAND]):
            io[L.IO_WHEEL_IN] = io[L.IO_COMMAND]
        io[L.IO_CORRECTION_SCALE] = _py_max(0.0, 1.0 - (k - safe_since) / hcp[HCP_RAMP_TICKS])
    L.loop_tick(k, loop, ws, traces)
    hc[HC_LAST_TICK] = k
    if k >= hcp[HCP_N_TICKS] or (safe_since >= 0.0 and k - safe_since >= hcp[HCP_RAMP_TICKS]):
        hc[HC_DONE] = 1.0
    return link_command(t, io[L.IO_COMMAND], safe_since < 0.0, io[L.IO_ALIGNING], link)


class HilHost:
    """Host side of one variant's HIL run (see the module docstring)."""

    def __init__(self, closed, cfg: LinkConfig, ramp_s: float = DEFAULT_RAMP_S,
                 startup_cycles: int = DEFAULT_STARTUP_CYCLES) -> None:
        loop = closed.loop
        if loop.actuator_kind != L.ACTUATOR_RIG:
            raise ValueError("HilHost needs a closed loop built with actuator='rig'")
        if abs(loop.step_s - cfg.cycle_time_s) > 1e-12:
            from scenarios.core.parameters import ParameterError

            raise ParameterError(f"base_step_s {loop.step_s} must equal the link cycle {cfg.cycle_time_s} s "
                                 "(one host tick per link cycle)")
        self.cfg = cfg
        self.n_ticks = int(loop.n_ticks)
        self.h = float(loop.step_s)
        self.loop = loop
        self.ws = L.loop_workspace(loop)
        L.loop_start(loop, self.ws)
        self.io = self.ws.io
        self.traces = np.full((self.n_ticks + 1, N_COLUMNS), np.nan)
        self.link = HostLink(cfg, max_samples=self.n_ticks + 1)
        self.ramp_ticks = max(1, round(ramp_s / self.h))
        self.startup_cycles = int(startup_cycles)
        self.arrays = host_arrays(self.ramp_ticks, self.startup_cycles, self.n_ticks)
        self.hc, self.hcp = self.arrays
        self._stop_requested: str | None = None
        self._abort_reason: str | None = None
        # host_cycle(k, t, n_frames, ...) on its compiled entry point, everything else bound (hil.fastcall)
        self._cycle = bind_trailing(host_cycle, (0, 0.0, 0), self.arrays, self.link.arrays, self.loop, self.ws,
                                    self.traces)

    @staticmethod
    def warm_up(closed, cfg: LinkConfig) -> None:
        """Compile (or load) the host cycle and run it once before the first deadline, on a throw-away host."""
        HilHost(closed, cfg).cycle(0, [])

    @property
    def armed(self) -> bool:
        return bool(self.hc[HC_ARMED])

    @property
    def safe_since(self) -> int | None:
        """Cycle the safe state was entered (None: not entered)."""
        k = self.hc[HC_SAFE_SINCE]
        return None if k < 0.0 else int(k)

    @property
    def done(self) -> bool:
        return bool(self.hc[HC_DONE])

    @property
    def last_tick(self) -> int:
        return int(self.hc[HC_LAST_TICK])

    @property
    def stop_requested(self) -> str | None:
        return self._stop_requested

    @stop_requested.setter
    def stop_requested(self, reason: str | None) -> None:
        """A stop request (e.g. ``"signal SIGINT"``): the next cycle enters the safe state with this reason."""
        self._stop_requested = reason
        self.hc[HC_STOP] = 1.0 if reason else 0.0

    @property
    def abort_reason(self) -> str | None:
        if self._abort_reason is None and self.hc[HC_REASON] != REASON_NONE:
            self._abort_reason = self._reason_text(int(self.hc[HC_REASON]), int(self.hc[HC_REASON_DETAIL]),
                                                   float(self.hc[HC_REASON_VALUE]))
        return self._abort_reason

    def _reason_text(self, code: int, detail: int, value: float) -> str:
        rc = self.cfg.host_receiver
        if code == REASON_NOT_ACTIVE:
            return f"rig not active within {self.startup_cycles} cycles (link {LinkState(detail).name})"
        if code == REASON_FEEDBACK_TIMEOUT:
            return f"feedback timeout: no valid feedback frame for {rc.timeout_cycles} cycles"
        if code == REASON_FEEDBACK_FAULT:
            return (f"feedback E2E fault: {int(value)} bad frames ({detail} CRC, {int(value) - detail} sequence; "
                    f"the fault is at {rc.fault_after_bad_frames})")
        if code == REASON_IMPLAUSIBLE_FEEDBACK:
            fp = self.cfg.feedback_plausibility
            if detail == IMPLAUSIBLE_NONFINITE:
                return "implausible feedback: measured wheel angle not available (non-finite)"
            if detail == IMPLAUSIBLE_ANGLE:
                return (f"implausible feedback: measured wheel angle {value:.4f} rad beyond "
                        f"{fp.wheel_angle_limit_rad:g} rad")
            if detail == IMPLAUSIBLE_JUMP:
                return (f"implausible feedback: measured wheel angle jumped {value:.4f} rad, faster than "
                        f"{fp.wheel_rate_limit_rad_per_s:g} rad/s")
            raise ValueError(f"unknown implausibility code {detail}")
        if code == REASON_RIG_FAULT:
            return f"rig fault: {_fault_names(detail)}"
        if code == REASON_STATUS_FAULT:
            return f"rig status fault: {_fault_names(detail)}"
        if code == REASON_NONFINITE_COMMAND:
            return "non-finite wheel-angle command from the controller"
        if code == REASON_STOP:
            return str(self._stop_requested)
        raise ValueError(f"unknown safe-state reason code {code}")

    @property
    def aborted(self) -> bool:
        return self.abort_reason is not None

    def enter_safe_state(self, k: int, reason: str) -> None:
        """Enter the safe state from cycle ``k`` on with ``reason`` (no-op if already in it)."""
        if self.hc[HC_SAFE_SINCE] < 0.0:
            self.hc[HC_SAFE_SINCE] = k
            self.hc[HC_REASON] = REASON_EXTERNAL
            self._abort_reason = reason

    def cycle(self, k: int, frames, t_link: float | None = None) -> list[tuple[int, bytes]]:
        """Host cycle ``k`` with the frames received since the last one; returns the frames to send.

        ``t_link`` is the time stamp for the link's receiver and latency (default ``k h``; the
        real-time runner passes the clock's time since the start).
        """
        t = k * self.h if t_link is None else t_link
        word = self._cycle(int(k), t, self.link.stage_frames(t, frames))
        return [(K.COMMAND_ID, word.to_bytes(K.FRAME_LENGTH, "little"))]

    def kept_traces(self) -> np.ndarray:
        """Trace rows 0..last cycle run (complete rows only)."""
        return self.traces[: self.last_tick + 1]
