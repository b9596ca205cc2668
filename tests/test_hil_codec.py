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
