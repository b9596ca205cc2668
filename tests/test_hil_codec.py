"""Rig codec: DBC round trip and AUTOSAR E2E profile-2 CRC/counter vectors."""

import math

import pytest

from hil import codec as K


def crc8_autosar_bitwise(data: bytes) -> int:
    """Independent CRC-8/AUTOSAR: poly 0x2F, init 0xFF, no reflection, xorout 0xFF."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x2F) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def test_crc8_autosar_catalogue_check_value():
    # CRC catalogue (reveng) CRC-8/AUTOSAR check value for "123456789" is 0xDF
    assert crc8_autosar_bitwise(b"123456789") == 0xDF


@pytest.mark.parametrize("counter", range(16))
def test_profile2_crc_over_bytes_1_to_7_and_the_data_id_of_the_counter(counter):
    codec = K.RigCodec()
    data = codec.encode_command(counter, K.MODE_POSITION, 0.0123)
    assert data[1] & 0x0F == counter
    expected = crc8_autosar_bitwise(data[1:] + bytes([K.DATA_ID_LISTS[K.COMMAND_ID][counter]]))
    assert data[0] == expected
    assert codec.decode_command(data).crc_ok


def test_every_single_bit_flip_is_detected():
    # CRC-8 with a non-trivial polynomial detects all single-bit errors
    data = K.RigCodec().encode_feedback(3, 7, 0.1, -2.0, 5.0, -6.0, K.STATE_ACTIVE, 0)
    for bit in range(64):
        bad = bytearray(data)
        bad[bit // 8] ^= 1 << (bit % 8)
        assert not K.crc_ok(K.FEEDBACK_ID, bad), bit


def test_a_frame_under_the_wrong_identifier_fails_the_crc():
    data = K.RigCodec().encode_status(5, K.STATE_ACTIVE, 0, 0, 0)
    assert K.crc_ok(K.STATUS_ID, data)
    assert not K.crc_ok(K.FEEDBACK_ID, data)  # different DataIDList per message


def test_command_round_trip_within_half_a_bit():
    codec = K.RigCodec()
    for angle in (0.0, 1e-6, -0.3, 0.7, math.radians(4.5), -2.147):
        cmd = codec.decode_command(codec.encode_command(9, K.MODE_POSITION, angle))
        # DBC scale 1e-6 rad: rounding to the nearest count, error <= half a count (+ float round-off)
        assert abs(cmd.wheel_angle_rad - angle) <= 0.5e-6 + 1e-12
        assert (cmd.counter, cmd.mode, cmd.crc_ok) == (9, K.MODE_POSITION, True)


@pytest.mark.parametrize("angle", [math.nan, math.inf, -math.inf, 3.0])
def test_non_finite_or_unencodable_commands_travel_as_sna_and_decode_as_nan(angle):
    codec = K.RigCodec()
    cmd = codec.decode_command(codec.encode_command(1, K.MODE_POSITION, angle))
    assert math.isnan(cmd.wheel_angle_rad) and cmd.crc_ok


def test_feedback_round_trip_and_saturation():
    codec = K.RigCodec()
    fb = codec.decode_feedback(codec.encode_feedback(17, 18, 0.1234, -3.0, 12.0, -10.0, K.STATE_FAULT, 0b0101))
    assert fb.counter == 1 and fb.command_counter_echo == 2  # 4-bit counters wrap
    # half of each DBC scale: 1e-4 rad, 8e-3 rad, 1 A, 0.4 V
    assert fb.wheel_angle_rad == pytest.approx(0.1234, abs=0.5e-4 + 1e-12)
    assert fb.column_angle_rad == pytest.approx(-3.0, abs=4e-3 + 1e-12)
    assert fb.motor_current_a == 12.0 and fb.motor_voltage_v == pytest.approx(-10.0, abs=0.2 + 1e-12)
    assert (fb.state, fb.faults, fb.crc_ok) == (K.STATE_FAULT, 0b0101, True)
    sat = codec.decode_feedback(codec.encode_feedback(0, 0, 5.0, 0.0, 1e4, 1e3, 0, 0))
    assert sat.wheel_angle_rad == pytest.approx(0.8191) and sat.motor_current_a == 255.0


def test_wrong_length_is_a_codec_error():
    with pytest.raises(K.CodecError):
        K.RigCodec().decode_command(b"\x00" * 7)


# --- fast codec against the cantools reference ----------------------------------------------------

N_RANDOM = 3000


def _random_in(rng, sig):
    """A value over the signal's range, including its ends and exact multiples of the scale."""
    lo, hi = sig.minimum, sig.maximum
    pick = rng.random()
    if pick < 0.05:
        return lo
    if pick < 0.10:
        return hi
    if pick < 0.30:  # exact counts, and half counts (rounding ties)
        raw = rng.integers(round((lo - sig.offset) / sig.scale), round((hi - sig.offset) / sig.scale) + 1)
        value = raw * sig.scale + sig.offset + (0.5 * sig.scale if pick < 0.2 else 0.0)
        return min(max(value, lo), hi)
    return lo + (hi - lo) * rng.random()


def test_fast_crc_table_is_the_cantools_profile2_crc():
    import numpy as np

    rng = np.random.default_rng(1)
    for _ in range(N_RANDOM):
        data = rng.integers(0, 256, 8, dtype=np.uint8).tobytes()
        data_id = int(rng.integers(0, 256))
        word = int.from_bytes(data, "little")
        assert K.crc_of_word(np.uint64(word), data_id) == K.compute_profile2_crc(data, data_id)


@pytest.mark.parametrize("message_id", [K.COMMAND_ID, K.FEEDBACK_ID, K.STATUS_ID])
def test_fast_codec_frames_are_byte_identical_to_cantools_for_random_values(message_id):
    import numpy as np

    rng = np.random.default_rng(message_id)
    fast, ref = K.RigCodec(), K.CantoolsCodec()
    msg = K.load_database().get_message_by_frame_id(message_id)
    sig = {s.name: s for s in msg.signals}
    for _ in range(N_RANDOM):
        v = {name: _random_in(rng, s) for name, s in sig.items()}
        ints = {name: round(v[name]) for name in sig}
        if message_id == K.COMMAND_ID:
            angle = v["WheelAngleCmd"] if rng.random() > 0.02 else float(rng.choice([math.nan, math.inf, 5.0]))
            moment = v["LoadMomentCmd"] if rng.random() > 0.02 else float(rng.choice([math.nan, 1e6, -1e6]))
            args = (ints["E2E_Counter"] + 16 * int(rng.integers(0, 3)), ints["Mode"], angle, moment)
            a, b = fast.encode_command(*args), ref.encode_command(*args)
            da, db = fast.decode_command(a), ref.decode_command(b)
        elif message_id == K.FEEDBACK_ID:
            over = 1.5 if rng.random() < 0.05 else 1.0  # beyond the field: both saturate
            args = (ints["E2E_Counter"], ints["CmdCounterEcho"], over * v["WheelAngle"], over * v["ColumnAngle"],
                    over * v["MotorCurrent"], over * v["MotorVoltage"], ints["State"], ints["Faults"])
            a, b = fast.encode_feedback(*args), ref.encode_feedback(*args)
            da, db = fast.decode_feedback(a), ref.decode_feedback(b)
        else:
            rejected = ints["RxRejected"] + int(rng.integers(0, 2)) * 70000
            args = (ints["E2E_Counter"], ints["State"], ints["Faults"], rejected, ints["Overruns"])
            a, b = fast.encode_status(*args), ref.encode_status(*args)
            da, db = fast.decode_status(a), ref.decode_status(b)
        assert a == b, (args, a.hex(), b.hex())
        assert _same(da, db), (args, da, db)


def _same(a, b) -> bool:
    return type(a) is type(b) and all((x == y and type(x) is type(y)) or
                                      (isinstance(x, float) and math.isnan(x) and math.isnan(y))
                                      for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("message_id", [K.COMMAND_ID, K.FEEDBACK_ID, K.STATUS_ID])
def test_fast_codec_decodes_random_payloads_like_cantools(message_id):
    """Any 8 bytes (bad CRC, SNA, every raw value): the same decoded values and CRC verdict."""
    import numpy as np

    rng = np.random.default_rng(100 + message_id)
    fast, ref = K.RigCodec(), K.CantoolsCodec()
    name = {K.COMMAND_ID: "command", K.FEEDBACK_ID: "feedback", K.STATUS_ID: "status"}[message_id]
    for i in range(N_RANDOM):
        data = bytearray(rng.integers(0, 256, 8, dtype=np.uint8).tobytes())
        if i % 3 == 0:
            data = bytearray(K.protect(message_id, data))  # a valid CRC too
        if message_id == K.COMMAND_ID and i % 7 == 0:
            data[2:6] = (-(2**31)).to_bytes(4, "little", signed=True)
            data = bytearray(K.protect(message_id, data))
        da = getattr(fast, f"decode_{name}")(bytes(data))
        db = getattr(ref, f"decode_{name}")(bytes(data))
        assert _same(da, db), (data.hex(), da, db)


def test_the_compiled_codec_refuses_layouts_it_does_not_support():
    from cantools.database.can import Message, Signal
    from cantools.database.conversion import BaseConversion

    scaled = BaseConversion.factory(scale=2, offset=0)
    for sig, why in ((Signal("Big", 7, 8, byte_order="big_endian"), "little-endian"),
                     (Signal("Wide", 0, 64), "63 bits"), (Signal("State", 0, 8, conversion=scaled), "scale 1")):
        with pytest.raises(K.CodecError, match=why):
            K.message_layout(Message(0x1, "M", 8, [sig]))


def test_a_nan_wheel_angle_travels_as_sna_and_other_nan_measurements_cannot_be_encoded():
    """A failed wheel encoder is reported as SNA (decoded NaN, byte-identical in both codecs); the
    field's most negative raw value is SNA, so a measurement saturates at -0.8191 rad."""
    for codec in (K.RigCodec(), K.CantoolsCodec()):
        data = codec.encode_feedback(3, 0, math.nan, 0.0, 0.0, 0.0, K.STATE_ACTIVE, 0)
        assert data == K.CantoolsCodec().encode_feedback(3, 0, math.nan, 0.0, 0.0, 0.0, K.STATE_ACTIVE, 0)
        fb = codec.decode_feedback(data)
        assert math.isnan(fb.wheel_angle_rad) and fb.crc_ok and fb.counter == 3
        low = codec.decode_feedback(codec.encode_feedback(0, 0, -5.0, 0.0, 0.0, 0.0, K.STATE_ACTIVE, 0))
        assert low.wheel_angle_rad == pytest.approx(-0.8191)
    with pytest.raises(ValueError):
        K.RigCodec().encode_feedback(0, 0, 0.0, math.nan, 0.0, 0.0, K.STATE_ACTIVE, 0)
