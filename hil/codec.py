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

Non-finite values: the command angle has an SNA ("signal not available") raw value,
``-2**31``, and so has the feedback's measured wheel angle, ``-2**13`` (a failed encoder); NaN is
encoded as SNA and SNA is decoded as NaN. Feedback values outside a signal's range saturate at its
ends (a sensor cannot report more than its field allows); the other measurements cannot be NaN.

Two implementations of one interface:

- :class:`CantoolsCodec`, the **reference**: every frame through ``cantools`` ``Message.encode``/
  ``decode`` and :func:`cantools.autosar.compute_profile2_crc` (20-40 us per frame);
- :class:`RigCodec`, the **fast path** used by host, rig and fault injector: compiled kernels
  (:func:`encode_feedback_word`, :func:`decode_feedback_word`, ... on a uint64 payload, also called
  from the host's compiled cycle, :mod:`hil.hostloop`) over the signal layout that cantools parsed
  from the DBC (:func:`layouts`: start bit, length, signedness, scale, offset, range; no number is
  repeated here) and a 256-entry CRC-8/AUTOSAR table. They reproduce cantools' rounding (``round``
  of ``(v - offset) / scale``, half to even) and decoding (``raw * scale + offset``), so frames are
  byte-identical and decoded values equal; ``tests/test_hil_codec.py`` checks that for random
  values over each signal's range and for random payloads. Only little-endian integer signals of
  up to 63 bits are supported (the loader refuses anything else).
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import cantools
import numpy as np
from cantools.autosar import compute_profile2_crc

from hil.fastcall import bind_trailing
from scenarios.core.jit import kernel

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


class Command(NamedTuple):
    """Host -> rig, decoded (SI). Immutable records (named tuples: cheaper to build than dataclasses per frame)."""

    counter: int
    mode: int
    wheel_angle_rad: float  # NaN when the sender marked it SNA
    crc_ok: bool
    load_moment_nm: float = 0.0  # load-simulator set point (0 from a host that sends none)


class Feedback(NamedTuple):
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


class Status(NamedTuple):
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


class CantoolsCodec:
    """Reference codec: the three rig frames through cantools; payloads are ``bytes`` of length 8."""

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
                "WheelAngle": "SNA" if math.isnan(wheel_angle_rad) else _clamp_to_signal(m, "WheelAngle",
                                                                                         wheel_angle_rad),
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
        sna = round(float(v["WheelAngle"]) / self._fb.get_signal_by_name("WheelAngle").scale) == -(2**13)
        return Feedback(
            counter=int(v["E2E_Counter"]),
            command_counter_echo=int(v["CmdCounterEcho"]),
            wheel_angle_rad=math.nan if sna else float(v["WheelAngle"]),
            column_angle_rad=float(v["ColumnAngle"]),
            motor_current_a=float(v["MotorCurrent"]),
            motor_voltage_v=float(v["MotorVoltage"]),
            state=int(v["State"]),
            faults=int(v["Faults"]),
            crc_ok=crc_ok(FEEDBACK_ID, data),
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


# --- fast path: compiled bit-packing over the DBC layout -----------------------------------------

# columns of a message layout (one row per signal, in DBC order; :func:`message_layout`)
LAY_START = 0
LAY_LENGTH = 1
LAY_SIGNED = 2
LAY_SCALE = 3
LAY_OFFSET = 4
LAY_MIN = 5
LAY_MAX = 6
N_LAY = 7

#: signal order per message that the compiled encoders and decoders index (checked against the DBC)
SIGNAL_ORDER = {
    COMMAND_ID: ("E2E_CRC", "E2E_Counter", "Mode", "WheelAngleCmd", "LoadMomentCmd"),
    FEEDBACK_ID: ("E2E_CRC", "E2E_Counter", "CmdCounterEcho", "WheelAngle", "ColumnAngle", "MotorCurrent",
                  "MotorVoltage", "State", "Faults"),
    STATUS_ID: ("E2E_CRC", "E2E_Counter", "State", "Faults", "RxRejected", "Overruns"),
}
#: signals decoded as raw integers (scale 1, offset 0 required)
INTEGER_SIGNALS = frozenset({"E2E_CRC", "E2E_Counter", "Mode", "CmdCounterEcho", "State", "Faults", "RxRejected",
                             "Overruns"})
#: raw value of WheelAngleCmd that means "signal not available" (NaN)
SNA_RAW = -(2**31)
#: raw value of the feedback's WheelAngle that means "signal not available" (NaN)
FEEDBACK_SNA_RAW = -(2**13)


def _crc8_table() -> np.ndarray:
    """CRC-8/AUTOSAR (poly 0x2F, MSB first) table for one byte."""
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x2F) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return np.array(table, dtype=np.int64)


CRC8_TABLE = _crc8_table()
# DataIDList rows of the command, feedback and status frames (indexed by the counter)
_DATA_IDS = np.array([DATA_ID_LISTS[mid] for mid in (COMMAND_ID, FEEDBACK_ID, STATUS_ID)], dtype=np.int64)
_ROW_COMMAND, _ROW_FEEDBACK, _ROW_STATUS = 0, 1, 2
_U8, _U64_ONES = np.uint64(0xFF), np.uint64(0xFFFFFFFFFFFFFFFF)


def message_layout(message) -> np.ndarray:
    """(start, length, signed, scale, offset, minimum, maximum) per signal of a cantools message, float64."""
    rows = []
    for sig in message.signals:
        if sig.byte_order != "little_endian" or sig.is_float or sig.is_multiplexer or sig.multiplexer_ids:
            raise CodecError(f"{message.name}.{sig.name}: the fast codec supports plain little-endian integer signals")
        if sig.length > 63:
            raise CodecError(f"{message.name}.{sig.name}: the fast codec supports signals of up to 63 bits")
        if sig.name in INTEGER_SIGNALS and (sig.scale != 1 or sig.offset != 0):
            raise CodecError(f"{message.name}.{sig.name}: an integer signal needs scale 1 and offset 0")
        rows.append((sig.start, sig.length, float(sig.is_signed), sig.scale, sig.offset, sig.minimum, sig.maximum))
    return np.array(rows, dtype=np.float64)


@kernel
def crc_of_word(word, data_id):
    """Profile-2 CRC of a payload given as a little-endian uint64 (bytes 1..7, then the Data-ID)."""
    w = np.uint64(word)
    crc = 0xFF
    for shift in range(8, 64, 8):
        crc = CRC8_TABLE[crc ^ np.int64((w >> np.uint64(shift)) & _U8)]
    return CRC8_TABLE[crc ^ data_id] ^ 0xFF


@kernel
def _finish(word, row):
    """``word`` with the CRC of its counter's Data-ID in byte 0."""
    counter = np.int64((word >> np.uint64(8)) & np.uint64(0x0F))
    return word | np.uint64(crc_of_word(word, _DATA_IDS[row, counter]))


@kernel
def _crc_matches(word, row):
    counter = np.int64((word >> np.uint64(8)) & np.uint64(0x0F))
    return np.int64(word & _U8) == crc_of_word(word, _DATA_IDS[row, counter])


@kernel
def _raw_bits(raw, layout, i):
    """Integer ``raw`` of signal ``i`` (two's complement when negative) at its place in the payload."""
    length = int(layout[i, LAY_LENGTH])
    mask = _U64_ONES >> np.uint64(64 - length)
    return (np.uint64(raw) & mask) << np.uint64(int(layout[i, LAY_START]))


@kernel
def _bits(value, layout, i):
    """Signal ``i`` scaled to its raw value as cantools does (``round((v - offset) / scale)``, half to even).

    ``value`` must lie within the signal's range (the callers clamp); NaN raises ValueError as in Python.
    """
    if math.isnan(value):
        raise ValueError("cannot convert float NaN to integer")
    return _raw_bits(round((value - layout[i, LAY_OFFSET]) / layout[i, LAY_SCALE]), layout, i)


@kernel
def _raw(word, layout, i):
    """Raw integer of signal ``i`` in ``word`` (sign-extended when signed)."""
    length = int(layout[i, LAY_LENGTH])
    r = np.int64((word >> np.uint64(int(layout[i, LAY_START]))) & (_U64_ONES >> np.uint64(64 - length)))
    if layout[i, LAY_SIGNED] > 0.5 and r >= 1 << (length - 1):
        r -= 1 << length
    return r


@kernel
def _physical(word, layout, i):
    """Signal ``i`` in physical units (``raw * scale + offset``)."""
    return _raw(word, layout, i) * layout[i, LAY_SCALE] + layout[i, LAY_OFFSET]


@kernel
def _clamp(value, layout, i):
    return min(max(value, layout[i, LAY_MIN]), layout[i, LAY_MAX])


@kernel
def encode_command_word(counter, mode, wheel_angle_rad, load_moment_nm, layout):
    """Command payload (uint64, CRC set).

    Non-finite or beyond the field: the angle is SNA; the moment saturates, 0 if non-finite.
    """
    moment = _clamp(load_moment_nm, layout, 4) if math.isfinite(load_moment_nm) else 0.0
    word = _bits(counter % COUNTER_MODULO, layout, 1) | _bits(mode, layout, 2) | _bits(moment, layout, 4)
    if math.isfinite(wheel_angle_rad) and abs(wheel_angle_rad) <= layout[3, LAY_MAX]:
        word |= _bits(wheel_angle_rad, layout, 3)
    else:
        word |= _raw_bits(SNA_RAW, layout, 3)
    return _finish(word, _ROW_COMMAND)


@kernel
def decode_command_word(word, layout):
    """(counter, mode, wheel_angle_rad (NaN for SNA), crc_ok, load_moment_nm) of a command payload."""
    raw_angle = _raw(word, layout, 3)
    angle = math.nan if raw_angle == SNA_RAW else raw_angle * layout[3, LAY_SCALE] + layout[3, LAY_OFFSET]
    return (_raw(word, layout, 1), _raw(word, layout, 2), angle, _crc_matches(word, _ROW_COMMAND),
            _physical(word, layout, 4))


@kernel
def encode_feedback_word(counter, command_counter_echo, wheel_angle_rad, column_angle_rad, motor_current_a,
                         motor_voltage_v, state, faults, layout):
    """Feedback payload (uint64, CRC set); the four measurements saturate at their fields, a NaN wheel angle is SNA."""
    if math.isnan(wheel_angle_rad):
        wheel = _raw_bits(FEEDBACK_SNA_RAW, layout, 3)
    else:
        wheel = _bits(_clamp(wheel_angle_rad, layout, 3), layout, 3)
    word = (_bits(counter % COUNTER_MODULO, layout, 1) | _bits(command_counter_echo % COUNTER_MODULO, layout, 2)
            | wheel | _bits(_clamp(column_angle_rad, layout, 4), layout, 4)
            | _bits(_clamp(motor_current_a, layout, 5), layout, 5)
            | _bits(_clamp(motor_voltage_v, layout, 6), layout, 6)
            | _bits(state, layout, 7) | _bits(faults & 0x0F, layout, 8))
    return _finish(word, _ROW_FEEDBACK)


@kernel
def decode_feedback_word(word, layout):
    """The fields of :class:`Feedback` (in its order) of a feedback payload (the wheel angle NaN for SNA)."""
    raw_wheel = _raw(word, layout, 3)
    wheel = math.nan if raw_wheel == FEEDBACK_SNA_RAW else raw_wheel * layout[3, LAY_SCALE] + layout[3, LAY_OFFSET]
    return (_raw(word, layout, 1), _raw(word, layout, 2), wheel, _physical(word, layout, 4),
            _physical(word, layout, 5), _physical(word, layout, 6), _raw(word, layout, 7), _raw(word, layout, 8),
            _crc_matches(word, _ROW_FEEDBACK))


@kernel
def encode_status_word(counter, state, faults, rx_rejected, overruns, layout):
    """Status payload (uint64, CRC set); the diagnostic counters saturate at 0xFFFF."""
    word = (_bits(counter % COUNTER_MODULO, layout, 1) | _bits(state, layout, 2) | _bits(faults & 0xFF, layout, 3)
            | _bits(min(rx_rejected, 0xFFFF), layout, 4) | _bits(min(overruns, 0xFFFF), layout, 5))
    return _finish(word, _ROW_STATUS)


@kernel
def decode_status_word(word, layout):
    """The fields of :class:`Status` (in its order) of a status payload."""
    return (_raw(word, layout, 1), _raw(word, layout, 2), _raw(word, layout, 3), _raw(word, layout, 4),
            _raw(word, layout, 5), _crc_matches(word, _ROW_STATUS))


class MessageLayouts(NamedTuple):
    """The signal layouts (:func:`message_layout`) of the three rig frames."""

    command: np.ndarray
    feedback: np.ndarray
    status: np.ndarray


@lru_cache(maxsize=1)
def layouts() -> MessageLayouts:
    """Layouts of the command, feedback and status frames from the DBC, signal order checked (cached, read-only)."""
    db = load_database()
    out = []
    for mid in (COMMAND_ID, FEEDBACK_ID, STATUS_ID):
        message = db.get_message_by_frame_id(mid)
        names = tuple(sig.name for sig in message.signals)
        if names != SIGNAL_ORDER[mid]:
            raise CodecError(f"frame 0x{mid:03X}: DBC signal order {list(names)} is not {list(SIGNAL_ORDER[mid])}")
        layout = message_layout(message)
        layout.flags.writeable = False
        out.append(layout)
    return MessageLayouts(*out)


def _word(message_id: int, data) -> int:
    if len(data) != FRAME_LENGTH:
        raise CodecError(f"frame 0x{message_id:03X}: expected {FRAME_LENGTH} bytes, got {len(data)}")
    return int.from_bytes(data, "little")


class RigCodec:
    """Fast codec of the three rig frames (see the module docstring); same interface as :class:`CantoolsCodec`.

    Encoders return ``bytes`` of length 8; decoders accept ``bytes``/``bytearray``/``memoryview``. Counters,
    mode, state and fault bits are integers (a float is truncated, as ``int()`` does).
    """

    def __init__(self) -> None:
        self.layouts = lay = layouts()
        # the compiled encoders and decoders on their entry points, the layout bound (hil.fastcall)
        self._enc_cmd = bind_trailing(encode_command_word, (0, 0, 0.0, 0.0), lay.command)
        self._dec_cmd = bind_trailing(decode_command_word, (np.uint64(0),), lay.command)
        self._enc_fb = bind_trailing(encode_feedback_word, (0, 0, 0.0, 0.0, 0.0, 0.0, 0, 0), lay.feedback)
        self._dec_fb = bind_trailing(decode_feedback_word, (np.uint64(0),), lay.feedback)
        self._enc_st = bind_trailing(encode_status_word, (0, 0, 0, 0, 0), lay.status)
        self._dec_st = bind_trailing(decode_status_word, (np.uint64(0),), lay.status)

    # --- command ---------------------------------------------------------------------------
    def encode_command(self, counter: int, mode: int, wheel_angle_rad: float, load_moment_nm: float = 0.0) -> bytes:
        return self._enc_cmd(counter, mode, wheel_angle_rad, load_moment_nm).to_bytes(FRAME_LENGTH, "little")

    def decode_command(self, data) -> Command:
        return Command(*self._dec_cmd(_word(COMMAND_ID, data)))

    # --- feedback --------------------------------------------------------------------------
    def encode_feedback(self, counter: int, command_counter_echo: int, wheel_angle_rad: float, column_angle_rad: float,
                        motor_current_a: float, motor_voltage_v: float, state: int, faults: int) -> bytes:
        word = self._enc_fb(counter, command_counter_echo, wheel_angle_rad, column_angle_rad, motor_current_a,
                            motor_voltage_v, state, faults)
        return word.to_bytes(FRAME_LENGTH, "little")

    def decode_feedback(self, data) -> Feedback:
        return Feedback(*self._dec_fb(_word(FEEDBACK_ID, data)))

    # --- status ----------------------------------------------------------------------------
    def encode_status(self, counter: int, state: int, faults: int, rx_rejected: int, overruns: int) -> bytes:
        return self._enc_st(counter, state, faults, rx_rejected, overruns).to_bytes(FRAME_LENGTH, "little")

    def decode_status(self, data) -> Status:
        return Status(*self._dec_st(_word(STATUS_ID, data)))

    def quantise_command(self, wheel_angle_rad: float) -> float:
        """The angle the rig will decode for ``wheel_angle_rad`` (round trip through the DBC)."""
        return self.decode_command(self.encode_command(0, MODE_POSITION, wheel_angle_rad)).wheel_angle_rad
