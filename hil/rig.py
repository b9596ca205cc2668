"""The emulated rig: its ECU's protocol end, safety logic and the compiled plant step.

One :meth:`RigEmulator.tick` per link cycle, with the frames received in that cycle:

1. each command frame: CRC and counter through the rig's :class:`~hil.receiver.E2EReceiver`;
   the newest good one is kept; out-of-range or non-finite angles latch the range fault;
2. ``receiver.update(t)`` (timeout);
3. energise iff the link is VALID, the range fault is clear and the last good command is
   in position mode; otherwise the motor is de-energised and the cascade reset;
4. :func:`hil.rig_step.rig_step` (sensors, rate limit, cascade, dead time, RK4);
5. the feedback frame every cycle, the status frame every heartbeat period.

Time is the tick index times the cycle unless the caller passes its clock's time: no clock is
read here.
"""

from __future__ import annotations

import math

import numpy as np

from hil import codec as K
from hil.config import LinkConfig
from hil.fastcall import bind_trailing
from hil.receiver import COUNT_KEY, GOOD_VERDICTS, E2EReceiver, LinkState
from hil.rig_step import (
    N_OUT,
    OUT_COLUMN_MEAS,
    OUT_CURRENT,
    OUT_VOLTAGE,
    OUT_WHEEL_MEAS,
    RS_ENERGISED,
    new_rig_step_state,
    rig_step,
)
from steering.integrator import DEFAULT_SUBSTEPS

# columns of RigEmulator.trace: the rig_step ``out`` row (N_OUT), then these
TRACE_LINK_STATE = N_OUT  # the rig receiver's LinkState
TRACE_FAULTS = N_OUT + 1  # the fault bits reported
N_RIG_TRACE = N_OUT + 2


class RigEmulator:
    """Emulated Pitman arm rig behind the CAN protocol."""

    def __init__(self, cfg: LinkConfig, setup=None, trace_ticks: int = 0, n_substeps: int = DEFAULT_SUBSTEPS):
        from steering.experiments import mode_setup

        self.cfg = cfg
        self.setup = setup if setup is not None else mode_setup(cfg.rig_mode)
        cascade = self.setup.control.numeric(self.setup.plant, compensate=self.setup.compensate)
        self.state = new_rig_step_state(
            self.setup.plant.numeric(),
            cascade,
            self.setup.sensors,
            angle_limit_rad=cfg.limits.wheel_angle_limit_rad,
            rate_limit_rad_per_s=cfg.limits.wheel_rate_limit_rad_per_s,
            n_substeps=n_substeps,
        )
        # rig_step(k, command, energise, state) on its compiled entry point, the state bound (hil.fastcall)
        self._step = bind_trailing(rig_step, (0, 0.0, False), self.state)
        self.codec = K.RigCodec()
        self.receiver = E2EReceiver(cfg.rig_receiver, cfg.cycle_time_s)
        self.command_rad = 0.0
        self.command_mode = K.MODE_DISABLED
        self.load_moment_nm = 0.0  # load-simulator set point of the last good command (unused here)
        self.echo = 0
        self.range_fault = False
        self.range_good_run = 0
        self.overrun_fault = False
        self.tx_counter = 0
        self.status_counter = 0
        self.rejected = {"bad_crc": 0, "repeated": 0, "wrong_sequence": 0, "duplicate": 0, "range": 0, "foreign": 0,
                         "length": 0}
        self.energised = False
        #: times the motor was de-energised while it ran, by cause (the first that applied, in this order)
        self.deenergised = {"timeout": 0, "e2e": 0, "range": 0, "disabled": 0}
        #: the oldest the last good command was [s] at a tick that energised the motor
        self.max_command_age_energised_s = 0.0
        self.faults = 0
        self.overruns = 0
        self.trace = np.full((trace_ticks, N_RIG_TRACE), np.nan) if trace_ticks else None

    @property
    def link_state(self) -> LinkState:
        return self.receiver.state

    def _on_command(self, t: float, data: bytes) -> None:
        if len(data) != K.FRAME_LENGTH:
            self.rejected["length"] += 1
            return
        cmd = self.codec.decode_command(data)
        verdict = self.receiver.on_frame(t, cmd.counter, cmd.crc_ok, data)
        if verdict not in GOOD_VERDICTS:
            self.rejected[COUNT_KEY[verdict]] += 1
            return
        self.echo = cmd.counter
        limit = self.cfg.limits.wheel_angle_limit_rad
        in_range = math.isfinite(cmd.wheel_angle_rad) and abs(cmd.wheel_angle_rad) <= limit
        known_mode = cmd.mode in (K.MODE_DISABLED, K.MODE_POSITION)
        if not (in_range and known_mode):
            self.rejected["range"] += 1
            self.range_fault = True
            self.range_good_run = 0
            return
        if self.range_fault:
            self.range_good_run += 1
            if self.range_good_run >= self.cfg.limits.range_clear_after_good_frames:
                self.range_fault = False
        self.command_rad = cmd.wheel_angle_rad
        self.command_mode = cmd.mode
        self.load_moment_nm = cmd.load_moment_nm

    def tick(self, k: int, frames, t: float | None = None) -> list[tuple[int, bytes]]:
        """One cycle; ``frames`` are python-can messages. Returns (id, payload) to send.

        ``t`` is the receiver's time stamp (default ``k`` cycles). A real-time runner passes its
        clock's time since the start: after a late tick the paced loop runs the missed ticks back to
        back, and on tick time those would count as cycles without a command (a false timeout).
        """
        t = k * self.cfg.cycle_time_s if t is None else t
        for msg in frames:
            if msg.arbitration_id == K.COMMAND_ID and not msg.is_remote_frame:
                self._on_command(t, bytes(msg.data))
            else:
                self.rejected["foreign"] += 1
        link = self.receiver.update(t)
        faults = 0
        if link == LinkState.TIMEOUT:
            faults |= K.FAULT_TIMEOUT
        elif link == LinkState.FAULT:
            faults |= K.FAULT_E2E
        if self.range_fault:
            faults |= K.FAULT_RANGE
        if self.overrun_fault:
            faults |= K.FAULT_OVERRUN
        energise = link == LinkState.VALID and not self.range_fault and self.command_mode == K.MODE_POSITION
        self._step(int(k), float(self.command_rad), bool(energise))
        st = self.state
        if energise:
            self.max_command_age_energised_s = max(self.max_command_age_energised_s, t - self.receiver.t_last_good)
        elif self.energised:
            cause = ("timeout" if link == LinkState.TIMEOUT else "e2e" if link == LinkState.FAULT
                     else "range" if self.range_fault else "disabled")
            self.deenergised[cause] += 1
        self.energised = energise
        self.faults = faults
        if self.trace is not None and k < self.trace.shape[0]:
            self.trace[k, :N_OUT] = st.out
            self.trace[k, TRACE_LINK_STATE] = int(link)
            self.trace[k, TRACE_FAULTS] = faults
        state = K.STATE_FAULT if faults else (K.STATE_ACTIVE if energise else K.STATE_DISABLED)
        out = st.out
        frames_out = [
            (
                K.FEEDBACK_ID,
                self.codec.encode_feedback(
                    self.tx_counter,
                    self.echo,
                    out[OUT_WHEEL_MEAS],
                    out[OUT_COLUMN_MEAS],
                    out[OUT_CURRENT],
                    out[OUT_VOLTAGE],
                    state,
                    faults,
                ),
            )
        ]
        self.tx_counter = (self.tx_counter + 1) % K.COUNTER_MODULO
        if k % self.cfg.heartbeat_period_cycles == 0:
            status = self.codec.encode_status(self.status_counter, state, faults, sum(self.rejected.values()),
                                              self.overruns)
            frames_out.append((K.STATUS_ID, status))
            self.status_counter = (self.status_counter + 1) % K.COUNTER_MODULO
        return frames_out

    def safe_stop(self) -> list[tuple[int, bytes]]:
        """De-energise (as for a lost command) and return the last feedback and status frames."""
        self.command_mode = K.MODE_DISABLED
        self.state.rig[RS_ENERGISED] = 0.0
        self.state.actuator.delay[:] = 0.0
        self.energised = False
        feedback = self.codec.encode_feedback(self.tx_counter, self.echo, wheel_angle_rad=0.0, column_angle_rad=0.0,
                                              motor_current_a=0.0, motor_voltage_v=0.0, state=K.STATE_DISABLED,
                                              faults=self.faults)
        status = self.codec.encode_status(self.status_counter, K.STATE_DISABLED, self.faults,
                                          sum(self.rejected.values()), self.overruns)
        return [(K.FEEDBACK_ID, feedback), (K.STATUS_ID, status)]
