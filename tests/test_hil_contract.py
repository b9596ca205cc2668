"""One protocol and safety suite over every transport (virtual, loopback Unix socket, loopback TCP).

Lock-step simulated time (hil.lockstep): no clock, no sleeps; sockets only on 127.0.0.1
or in the test's tmp dir.
"""

import math

import numpy as np
import pytest

from hil import codec as K
from hil.config import load_link_preset
from hil.faults import FaultInjector, FaultSpec, parse_fault
from hil.lockstep import run_lockstep
from hil.receiver import LinkState
from hil.rig_step import N_OUT, OUT_VOLTAGE
from hil.transport import Port, open_bus
from steering.experiments import mode_setup
from steering.simulate import N_TRACE, simulate_tracking

CFG, _ = load_link_preset()
RX = CFG.rig_receiver
DT = CFG.cycle_time_s


@pytest.fixture(params=["virtual", "unix", "tcp"])
def ports(request, tmp_path):
    kind = request.param
    if kind == "virtual":
        host = open_bus(f"virtual:contract-{id(tmp_path)}")
        rig = open_bus(f"virtual:contract-{id(tmp_path)}")
    elif kind == "unix":
        path = tmp_path / "rig.sock"
        rig = open_bus(f"loopback:unix:{path},role=listen")
        host = open_bus(f"loopback:unix:{path},role=connect")
    else:
        rig = open_bus("loopback:tcp:127.0.0.1:0,role=listen")
        host = open_bus(f"loopback:tcp:127.0.0.1:{rig.address[1]},role=connect")
    hp, rp = Port(host), Port(rig)
    yield hp, rp
    hp.close()
    rp.close()


def expected_reference(commands):
    """Independent model of what the rig tracks: DBC quantisation, then its rate and angle limits."""
    codec = K.RigCodec()
    step = CFG.limits.wheel_rate_limit_rad_per_s * DT
    limit = CFG.limits.wheel_angle_limit_rad
    r, out = 0.0, []  # the rig starts at the measured angle: encoder(0) = 0 at the neutral state
    for c in commands:
        q = codec.quantise_command(float(c))
        r = max(-limit, min(limit, r + max(-step, min(step, q - r))))
        out.append(r)
    return np.array(out)


def test_closed_loop_over_the_bus_is_identical_to_steering_simulate_tracking(ports):
    n = 1200
    t = np.arange(n) * DT
    commands = np.where(t >= 0.1, math.radians(4.5), 0.0)
    rig, host = run_lockstep(CFG, *ports, commands, n, raw_commands=True)
    setup = mode_setup(CFG.rig_mode)
    ref = expected_reference(commands)
    cascade = setup.control.numeric(setup.plant, compensate=setup.compensate)
    traces = simulate_tracking(ref, setup.plant.numeric(), cascade, setup.sensors)
    expected = np.column_stack([traces[name] for name in list(traces)[:N_TRACE]])
    # tolerance zero: the same compiled functions get the same doubles in the same order
    # (no fastmath, no reassociation); any difference is a wiring bug, not round-off
    np.testing.assert_array_equal(rig.trace[:, :N_TRACE], expected)
    assert np.all(rig.trace[:, N_OUT] == LinkState.VALID)
    # and it does track: the wheel moves most of the way to 4.5 deg within the run
    assert rig.trace[-1, 2] > 0.6 * math.radians(4.5)
    # lock-step delivers in the same cycle: echoed-counter round trip is 0 s
    assert np.all(host.latencies() == 0.0) and host.receiver.state == LinkState.VALID
    assert host.feedback.wheel_angle_rad == pytest.approx(rig.trace[-1, 3], abs=0.5e-4 + 1e-12)  # DBC half-LSB


FAULT_START_S = 0.2
SAFE_WITHIN = min(RX.fault_after_bad_frames, RX.timeout_cycles)  # one frame per cycle: the first to trip
CASES = {
    "corrupt_crc": (FaultSpec(kind="corrupt_crc", start_s=FAULT_START_S), SAFE_WITHIN),
    # the first frozen frame may still pass (if the frozen value is the next counter)
    "freeze_counter": (FaultSpec(kind="freeze_counter", start_s=FAULT_START_S, counter=0), SAFE_WITHIN + 1),
    "silence": (FaultSpec(kind="silence", start_s=FAULT_START_S), RX.timeout_cycles),
    "drop_all": (FaultSpec(kind="drop", start_s=FAULT_START_S, fraction=1.0), RX.timeout_cycles),
    "delay": (FaultSpec(kind="delay", start_s=FAULT_START_S, cycles=RX.timeout_cycles + 3), RX.timeout_cycles),
    "reorder": (FaultSpec(kind="reorder", start_s=FAULT_START_S), SAFE_WITHIN + 1),  # +1: the held frame
    "out_of_range": (FaultSpec(kind="out_of_range", start_s=FAULT_START_S, value_rad=1.0), 0),  # same tick
    "nan": (FaultSpec(kind="nan", start_s=FAULT_START_S), 0),
    # 100 top-priority frames ahead of each command overflow the 32-frame receive budget
    "flood": (FaultSpec(kind="flood", start_s=FAULT_START_S, frames_per_cycle=100), RX.timeout_cycles),
}


def ramp(k):
    return min(0.05, 0.5 * k * DT)


@pytest.mark.parametrize("name", sorted(CASES))
def test_each_fault_reaches_the_safe_state_within_the_configured_cycles(ports, name):
    spec, within = CASES[name]
    n = round((FAULT_START_S + 0.05) / DT)
    rig, host = run_lockstep(CFG, *ports, ramp, n, faults=FaultInjector([spec], seed=1, cycle_time_s=DT))
    tr = rig.trace
    k0 = round(FAULT_START_S / DT)
    assert np.all(tr[:k0, N_OUT] == LinkState.VALID) and tr[k0 - 1, OUT_VOLTAGE] != 0.0  # energised before
    safe = np.flatnonzero((tr[k0:, N_OUT + 1] != 0) & (tr[k0:, OUT_VOLTAGE] == 0.0))
    assert safe.size, f"{name}: never reached the safe state"
    assert safe[0] <= within, f"{name}: safe after {safe[0]} cycles, allowed {within}"
    if name == "delay":
        # a constant delay is latency: once the held frames arrive (in sequence) the link
        # recovers; the host sees it in the echoed-counter round trip instead
        assert host.latencies()[-1] == pytest.approx(spec.cycles * DT, abs=1e-12)
        return
    # it stays safe while the fault lasts, and the host is told
    assert np.all(tr[k0 + safe[0] :, OUT_VOLTAGE] == 0.0)
    assert host.feedback.state == K.STATE_FAULT and host.feedback.faults != 0


@pytest.mark.parametrize(
    "spec", ["duplicate@0.1", "drop@0.1,fraction=0.3", "delay@0.1,cycles=2", "flood@0.1,frames_per_cycle=10"]
)
def test_tolerable_faults_raise_nothing_and_the_motor_is_off_whenever_the_link_is_not_valid(ports, spec):
    n = 300
    rig, _ = run_lockstep(CFG, *ports, ramp, n, faults=FaultInjector([parse_fault(spec)], seed=7, cycle_time_s=DT))
    tr = rig.trace
    not_valid = tr[:, N_OUT] != LinkState.VALID
    assert np.all(tr[not_valid, OUT_VOLTAGE] == 0.0)
    assert np.all(np.isfinite(tr[:, :N_OUT]))


def test_recovery_after_a_silence_needs_the_configured_good_frames(ports):
    spec = FaultSpec(kind="silence", start_s=0.1, end_s=0.15)
    rig, _ = run_lockstep(CFG, *ports, ramp, 250, faults=FaultInjector([spec], seed=0, cycle_time_s=DT))
    tr = rig.trace
    back = np.flatnonzero(tr[150:, N_OUT] == LinkState.VALID)
    # frames resume at k = 150: the first is INITIAL, VALID after clear_after_good_frames good ones
    assert back[0] == RX.clear_after_good_frames - 1
    assert tr[-1, OUT_VOLTAGE] != 0.0


def test_the_rig_enforces_its_rate_limit_on_raw_commands(ports):
    n = 100
    rig, _ = run_lockstep(CFG, *ports, lambda k: 0.3 if k >= 10 else 0.0, n, raw_commands=True)
    ref = rig.trace[:, 1]
    step = CFG.limits.wheel_rate_limit_rad_per_s * DT
    assert np.max(np.abs(np.diff(ref))) <= step * (1 + 1e-12)  # relative 1e-12: float round-off of the sum
    assert ref[-1] == pytest.approx(90 * step, rel=1e-9)  # still ramping after 90 ticks
