"""The one codec of the rig protocol: ``hil/rig.dbc`` through cantools, SI at the boundary.

Scaling lives in the DBC; this module only adds the end-to-end protection and the
conversions of principle 2 (named functions, SI in and out).

End-to-end protection is AUTOSAR E2E **profile 2** style (as used on classic CAN):

- byte 0: CRC-8/AUTOSAR (polynomial 0x2F, init 0xFF, final XOR 0xFF) computed by
  :func:`cantools.autosar.compute_profile2_crc` over bytes 1..7 followed by one
  Data-ID byte, ``DataIDList[counter]``;
- byte 1, low nibble: the 4-bit alive counter, 0..15, +1 per frame, wrapping.

Each message has its own 16-entry DataIDList (:data:`DATA_ID_LISTS`), so a frame that
arrives under the wrong identifier, or a counter nibble that was altered, fails the CRC.
Counter-delta checking (repeated, lost, wrong sequence) is the receiver's job, see
:mod:`hil.receiver`. Simplification against the specification: no ``Offset`` (the CRC
is always byte 0) and no length field (all frames are 8 bytes, DLC checked instead).

Non-finite commands: the command angle has an SNA ("signal not available") raw value,
``-2**31``; NaN is encoded as SNA and SNA is decoded as NaN. Feedback values outside a
signal's range saturate at its ends (a sensor cannot report more than its field allows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import cantools
from cantools.autosar import compute_profile2_crc

DBC_PATH = Path(__file__).with_name("rig.dbc")

COMMAND_ID = 0x100
FEEDBACK_ID = 0x180
STATUS_ID = 0x181
FRAME_LENGTH = 8
COUNTER_MODULO = 16

MODE_DISABLED = 0
MODE_POSITION = 1

STATE_DISABLED = 0
STATE_ACTIVE = 1
STATE_FAULT = 2

FAULT_TIMEOUT = 0x1
FAULT_E2E = 0x2
FAULT_RANGE = 0x4
FAULT_OVERRUN = 0x8


def _data_id_list(message_id: int) -> tuple[int, ...]:
    """DataIDList of one message: 16 distinct bytes, different for each message identifier."""
    return tuple((message_id * 7 + 0x1D * c + 0x5A) & 0xFF for c in range(COUNTER_MODULO))


DATA_ID_LISTS = {mid: _data_id_list(mid) for mid in (COMMAND_ID, FEEDBACK_ID, STATUS_ID)}


class CodecError(ValueError):
    """A frame cannot be decoded (unknown identifier, wrong length)."""


@lru_cache(maxsize=1)
def load_database() -> cantools.database.can.Database:
    """The rig database (cached; cantools parses the DBC once per process)."""
    return cantools.database.load_file(str(DBC_PATH))


def e2e_crc(message_id: int, payload: bytes | bytearray) -> int:
    """Profile-2 CRC of ``payload`` (bytes 1..7 and DataIDList[counter of byte 1])."""
    counter = payload[1] & 0x0F
    crc = compute_profile2_crc(bytes(payload), DATA_ID_LISTS[message_id][counter])
    assert crc is not None  # only None for payloads shorter than 2 bytes; ours are 8
    return crc


def protect(message_id: int, payload: bytes | bytearray) -> bytes:
    """Write the CRC into byte 0 of an encoded payload (whose counter nibble is set)."""
    out = bytearray(payload)
    out[0] = e2e_crc(message_id, out)
    return bytes(out)


def crc_ok(message_id: int, payload: bytes | bytearray) -> bool:
    """True if byte 0 holds the profile-2 CRC of the rest of the frame."""
    return len(payload) == FRAME_LENGTH and payload[0] == e2e_crc(message_id, payload)


@dataclass(frozen=True)
class Command:
    """Host -> rig, decoded (SI)."""

    counter: int
    mode: int
    wheel_angle_rad: float  # NaN when the sender marked it SNA
    crc_ok: bool
    load_moment_nm: float = 0.0  # load-simulator set point (0 from a host that sends none)


@dataclass(frozen=True)
class Feedback:
    """Rig -> host, decoded (SI)."""

    counter: int
    command_counter_echo: int
    wheel_angle_rad: float
    column_angle_rad: float
    motor_current_a: float
    motor_voltage_v: float
    state: int
    faults: int
    crc_ok: bool


@dataclass(frozen=True)
class Status:
    """Rig heartbeat, decoded."""

    counter: int
    state: int
    faults: int
    rx_rejected: int
    overruns: int
    crc_ok: bool


def _clamp_to_signal(message, name: str, value: float) -> float:
    sig = message.get_signal_by_name(name)
    return min(max(value, sig.minimum), sig.maximum)


def _counter(value: int) -> int:
    return int(value) % COUNTER_MODULO


class RigCodec:
    """Encode and decode the three rig frames; payloads are ``bytes`` of length 8."""

    def __init__(self) -> None:
        db = load_database()
        self._cmd = db.get_message_by_frame_id(COMMAND_ID)
        self._fb = db.get_message_by_frame_id(FEEDBACK_ID)
        self._st = db.get_message_by_frame_id(STATUS_ID)
        self._sna_raw = -(2**31)
        self._cmd_limit = self._cmd.get_signal_by_name("WheelAngleCmd").maximum

    # --- command ---------------------------------------------------------------------------
    def encode_command(self, counter: int, mode: int, wheel_angle_rad: float, load_moment_nm: float = 0.0) -> bytes:
        """Command payload. NaN/inf or beyond the signal's field -> SNA (the rig rejects both).

        ``load_moment_nm`` (load-simulator set point) saturates at its field; non-finite -> 0.
        """
        if math.isfinite(wheel_angle_rad) and abs(wheel_angle_rad) <= self._cmd_limit:
            angle: float | str = wheel_angle_rad
        else:
            angle = "SNA"
        data = self._cmd.encode(
            {"E2E_CRC": 0, "E2E_Counter": _counter(counter), "Mode": int(mode), "WheelAngleCmd": angle,
             "LoadMomentCmd": _clamp_to_signal(self._cmd, "LoadMomentCmd", load_moment_nm)
             if math.isfinite(load_moment_nm) else 0.0},
            padding=False,
        )
        return protect(COMMAND_ID, data)

    def decode_command(self, data: bytes | bytearray) -> Command:
        self._check_length(COMMAND_ID, data)
        values = self._cmd.decode(bytes(data), decode_choices=False)
        raw = int.from_bytes(bytes(data[2:6]), "little", signed=True)
        angle = math.nan if raw == self._sna_raw else float(values["WheelAngleCmd"])
        return Command(int(values["E2E_Counter"]), int(values["Mode"]), angle, crc_ok(COMMAND_ID, data),
                       float(values["LoadMomentCmd"]))

    # --- feedback --------------------------------------------------------------------------
    def encode_feedback(
        self,
        counter: int,
        command_counter_echo: int,
        wheel_angle_rad: float,
        column_angle_rad: float,
        motor_current_a: float,
        motor_voltage_v: float,
        state: int,
        faults: int,
    ) -> bytes:
        m = self._fb
        data = m.encode(
            {
                "E2E_CRC": 0,
                "E2E_Counter": _counter(counter),
                "CmdCounterEcho": _counter(command_counter_echo),
                "WheelAngle": _clamp_to_signal(m, "WheelAngle", wheel_angle_rad),
                "ColumnAngle": _clamp_to_signal(m, "ColumnAngle", column_angle_rad),
                "MotorCurrent": _clamp_to_signal(m, "MotorCurrent", motor_current_a),
                "MotorVoltage": _clamp_to_signal(m, "MotorVoltage", motor_voltage_v),
                "State": int(state),
                "Faults": int(faults) & 0x0F,
            },
            padding=False,
        )
        return protect(FEEDBACK_ID, data)

    def decode_feedback(self, data: bytes | bytearray) -> Feedback:
        self._check_length(FEEDBACK_ID, data)
        v = self._fb.decode(bytes(data), decode_choices=False)
        return Feedback(
            int(v["E2E_Counter"]),
            int(v["CmdCounterEcho"]),
            float(v["WheelAngle"]),
            float(v["ColumnAngle"]),
            float(v["MotorCurrent"]),
            float(v["MotorVoltage"]),
            int(v["State"]),
            int(v["Faults"]),
            crc_ok(FEEDBACK_ID, data),
        )

    # --- status ----------------------------------------------------------------------------
    def encode_status(self, counter: int, state: int, faults: int, rx_rejected: int, overruns: int) -> bytes:
        data = self._st.encode(
            {
                "E2E_CRC": 0,
                "E2E_Counter": _counter(counter),
                "State": int(state),
                "Faults": int(faults) & 0xFF,
                "RxRejected": min(int(rx_rejected), 0xFFFF),
                "Overruns": min(int(overruns), 0xFFFF),
            },
            padding=False,
        )
        return protect(STATUS_ID, data)

    def decode_status(self, data: bytes | bytearray) -> Status:
        self._check_length(STATUS_ID, data)
        v = self._st.decode(bytes(data), decode_choices=False)
        return Status(
            int(v["E2E_Counter"]),
            int(v["State"]),
            int(v["Faults"]),
            int(v["RxRejected"]),
            int(v["Overruns"]),
            crc_ok(STATUS_ID, data),
        )

    @staticmethod
    def _check_length(message_id: int, data: bytes | bytearray) -> None:
        if len(data) != FRAME_LENGTH:
            raise CodecError(f"frame 0x{message_id:03X}: expected {FRAME_LENGTH} bytes, got {len(data)}")

    def quantise_command(self, wheel_angle_rad: float) -> float:
        """The angle the rig will decode for ``wheel_angle_rad`` (round trip through the DBC)."""
        return self.decode_command(self.encode_command(0, MODE_POSITION, wheel_angle_rad)).wheel_angle_rad
