"""Fail safe everywhere, in one process: bounded transports, stale frames, faults that must not trip and
faults that must, the variant loop keeping what completed, and signals outside a variant's cycles.

Lock-step simulated time for the HIL runs (no clock, no sleeps); sockets only in the test's tmp dir.
The two timing figures below are generous bounds on calls that do not wait at all (stated where used).
"""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hil import codec as K
from hil.config import load_link_preset
from hil.faults import FaultInjector, parse_fault
from hil.lockstep import run_lockstep
from hil.receiver import LinkState
from hil.rig_step import N_OUT
from hil.transport import FastVirtualBus, LinkUnavailable, LoopbackBus, Port, open_bus
from scenarios.apps.cli import main
from scenarios.apps.hil import VariantOptions, run_variant
from scenarios.runtime.compose import build_closed_loop
from scenarios.runtime.resolve import load_resolved

CFG, _ = load_link_preset()
DT = CFG.cycle_time_s
RX, HX = CFG.rig_receiver, CFG.host_receiver
DEMO = "hil_broadside_demo"
CODEC = K.RigCodec()


# --- transports: nothing waits, nothing stale gets through ----------------------------------------


def test_a_poll_reads_at_most_its_limit_and_leaves_the_rest_for_the_next():
    tx, rx = FastVirtualBus(channel="limit"), FastVirtualBus(channel="limit")
    port, sender = Port(rx, read_limit=10), Port(tx)
    for i in range(25):
        sender.send(K.COMMAND_ID, bytes([i]) * 8)
    got = port.poll(4)
    assert [m.data[0] for m in got] == [0, 1, 2, 3] and port.overflow == 6 and port.rx_frames == 10
    assert [m.data[0] for m in port.poll(4)] == [10, 11, 12, 13]  # the unread ones are still there, in order
    assert Port(rx).read_limit is None and len(Port(rx).poll(2)) == 2  # default limit: 4 x the budget
    tx.shutdown()
    rx.shutdown()


def test_frames_older_than_the_maximum_age_are_stale_and_never_delivered():
    now = [100.0]
    tx = FastVirtualBus(channel="age", preserve_timestamps=True)
    rx = FastVirtualBus(channel="age")
    port = Port(rx, max_age_s=CFG.max_frame_age_s, clock=lambda: now[0])
    sender = Port(tx)
    for i, sent_at in enumerate([99.0, 99.97, 99.985, 99.999]):  # 1 s, 30 ms, 15 ms and 1 ms old at the poll
        sender.send(K.COMMAND_ID, bytes([i]) * 8, timestamp=sent_at)
    assert [m.data[0] for m in port.poll(32)] == [2, 3] and port.stale == 2
    tx.shutdown()
    rx.shutdown()


def test_a_loopback_send_never_waits_and_the_records_stay_whole_when_the_peer_stops_reading(tmp_path):
    """The peer reads nothing while 20000 frames are sent: sends that do not fit are dropped at once (counted);
    what was taken arrives whole and in order, stamped on the sender's monotonic clock."""
    path = tmp_path / "l.sock"
    rig = LoopbackBus(f"unix:{path}", role="listen")
    host = LoopbackBus(f"unix:{path}", role="connect")
    assert rig.connected
    port = Port(host)
    t_before = LoopbackBus.timestamp_clock()
    longest = 0.0
    for i in range(20000):
        start = time.monotonic()
        port.send(K.COMMAND_ID, i.to_bytes(8, "little"))
        longest = max(longest, time.monotonic() - start)
    # a send that does not wait returns in microseconds; 0.5 s only guards against a stalled VM
    assert longest < 0.5 and port.tx_dropped > 0 and port.tx_frames + port.tx_dropped == 20000
    reader = Port(rig, read_limit=100_000)
    got = list(reader.poll(100_000))
    port.send(K.COMMAND_ID, (20000).to_bytes(8, "little"))  # completes a record the socket took in part, if any
    got += reader.poll(100_000)
    seq = [int.from_bytes(m.data, "little") for m in got]
    assert len(seq) == port.tx_frames and seq == sorted(seq) and all(m.arbitration_id == K.COMMAND_ID for m in got)
    assert t_before <= got[0].timestamp <= got[-1].timestamp <= LoopbackBus.timestamp_clock()
    host.shutdown()
    rig.shutdown()


def test_a_poll_against_a_flooding_peer_returns_after_its_read_limit(tmp_path):
    path = tmp_path / "f.sock"
    rig = LoopbackBus(f"unix:{path}", role="listen")
    host = LoopbackBus(f"unix:{path}", role="connect")
    assert rig.connected
    flood = Port(host)
    while flood.send(0x000, bytes(8)):  # until the socket buffers are full
        pass
    port = Port(rig, read_limit=CFG.rx_read_limit_frames_per_cycle)
    got = port.poll(CFG.rx_budget_frames_per_cycle)
    assert len(got) == CFG.rx_budget_frames_per_cycle
    assert port.rx_frames == CFG.rx_read_limit_frames_per_cycle and port.overflow == port.rx_frames - len(got)
    host.shutdown()
    rig.shutdown()


def test_an_unreachable_loopback_peer_is_link_unavailable(tmp_path):
    with pytest.raises(LinkUnavailable):
        open_bus(f"loopback:unix:{tmp_path / 'nobody.sock'}")


# --- the link alone: losses that must never trip, in lock-step ------------------------------------


def test_a_five_percent_random_drop_both_ways_over_10_s_never_trips_either_end():
    host_port, rig_port = Port(open_bus("virtual:drop10")), Port(open_bus("virtual:drop10"))
    n = 10_000
    drop = parse_fault("drop,fraction=0.05")
    rig, host = run_lockstep(CFG, host_port, rig_port, lambda k: 0.02, n,
                             faults=FaultInjector([drop], seed=3, cycle_time_s=DT),
                             rig_faults=FaultInjector([drop], seed=4, cycle_time_s=DT))
    valid = rig.trace[:, N_OUT] == LinkState.VALID
    assert np.all(valid[np.argmax(valid):])  # once VALID, the rig's link never left it
    assert rig.deenergised == {"timeout": 0, "e2e": 0, "range": 0, "disabled": 0}
    counts = host.receiver.counts
    assert counts["initial"] == 1 and counts["ok_some_lost"] > 0  # never re-synchronised: never timed out
    assert counts["wrong_sequence"] == counts["repeated"] == counts["bad_crc"] == 0
    assert host.receiver.state == LinkState.VALID and host.implausible is None
    host_port.close()
    rig_port.close()


# --- the HIL host on the demo, lock-step: what must not trip, what must and why ------------------------


@pytest.fixture(scope="module")
def demo():
    res = load_resolved(DEMO)
    ff = next(v for v in res.variants if v.name == "foma_ff")
    return res, build_closed_loop(res, ff, {}, actuator="rig")


K0 = 300  # the faults start at 0.3 s


def _run(demo, name, faults=(), rig_faults=(), ticks=600):
    res, closed = demo
    opts = VariantOptions(f"virtual:fs-{name}", "emulated", tuple(parse_fault(f, "fault") for f in faults),
                          tuple(parse_fault(f, "rig-fault") for f in rig_faults), seed=1, duration_ticks=ticks,
                          lockstep=True)
    return run_variant(res, closed, CFG, opts)


NEVER_TRIP = {
    "3 lost commands": (["silence@0.3-0.303"], []),
    f"{RX.timeout_cycles - 1} lost commands": ([f"silence@0.3-{0.3 + (RX.timeout_cycles - 1) * DT:.3f}"], []),
    "3 bad command CRCs": (["corrupt_crc@0.3-0.303"], []),
    "4 lost feedback frames": ([], ["silence@0.3-0.304"]),
    f"{HX.timeout_cycles - 1} lost feedback frames": ([], [f"silence@0.3-{0.3 + (HX.timeout_cycles - 1) * DT:.3f}"]),
    f"{HX.fault_after_bad_frames - 1} bad feedback CRCs": ([], [f"corrupt_crc@0.3-{0.3 + 4 * DT:.3f}"]),
    "commands delayed 3 cycles for 10 ms": (["delay@0.3-0.31,cycles=3"], []),
    "feedback delayed 3 cycles for 10 ms": ([], ["delay@0.3-0.31,cycles=3"]),
    "a single frame delayed each way": (["delay@0.3-0.301,cycles=4"], ["delay@0.4-0.401,cycles=5"]),
    "duplicated frames": (["duplicate@0.3-0.4"], ["duplicate@0.3-0.4"]),
    "5 % drop both ways, whole run": (["drop,fraction=0.05"], ["drop,fraction=0.05"]),
}


@pytest.mark.parametrize("name", sorted(NEVER_TRIP))
def test_tolerable_faults_never_trip_the_host_or_the_rig(demo, name):
    faults, rig_faults = NEVER_TRIP[name]
    host, block = _run(demo, f"never-{sorted(NEVER_TRIP).index(name)}", faults, rig_faults,
                       ticks=None if "whole" in name else 600)
    assert not host.aborted, (name, host.abort_reason)
    assert block["rig"]["deenergised"] == {"timeout": 0, "e2e": 0, "range": 0, "disabled": 0}, block["rig"]
    assert block["rig"]["link_state"] == "VALID" and host.link.link_state == LinkState.VALID
    injected = block["faults_injected"]
    assert sum(injected["host_to_rig"].values()) + sum(injected["rig_to_host"].values()) > 0
    assert block["rejected"]["wrong_sequence"] == block["rig"]["rejected"]["wrong_sequence"] == 0


def test_n_bad_command_crcs_are_a_crc_fault_on_the_rig_not_a_timeout(demo):
    host, block = _run(demo, "crc-rig", [f"corrupt_crc@0.3-{0.3 + RX.fault_after_bad_frames * DT:.3f}"])
    # the rig faults at its N-th bad frame (tick K0 + N - 1) and says so in that tick's feedback, which the host
    # reads one cycle later
    assert host.abort_reason == "rig fault: command E2E", host.abort_reason
    assert host.safe_since == K0 + RX.fault_after_bad_frames
    assert block["rig"]["deenergised"]["e2e"] == 1 and block["rig"]["rejected"]["bad_crc"] == RX.fault_after_bad_frames


def test_n_bad_feedback_crcs_are_a_crc_fault_on_the_host_not_a_timeout(demo):
    n = HX.fault_after_bad_frames
    host, block = _run(demo, "crc-host", rig_faults=[f"corrupt_crc@0.3-{0.3 + n * DT:.3f}"])
    # the feedback of rig tick K0 is read in host cycle K0 + 1: the N-th bad one in cycle K0 + N
    assert host.safe_since == K0 + n
    assert host.abort_reason == f"feedback E2E fault: {n} bad frames ({n} CRC, 0 sequence; the fault is at {n})"
    assert host.link.receiver.counts["bad_crc"] == n  # (a status frame in the window adds to rejected)


@pytest.mark.parametrize("spec, words", [
    ("out_of_range@0.3,value_rad=0.81", "measured wheel angle 0.8100 rad beyond 0.75 rad"),
    ("out_of_range@0.3", "0.8191 rad beyond"),  # 1 rad saturates at the field's end
    ("nan@0.3", "not available"),
])
def test_implausible_feedback_trips_the_host_in_the_cycle_it_arrives(demo, spec, words):
    host, block = _run(demo, f"implausible-{spec}", rig_faults=[spec])
    assert host.safe_since == K0 + 1 and host.abort_reason.startswith("implausible feedback"), host.abort_reason
    assert words in host.abort_reason
    assert block["rejected"]["implausible"] >= 1
    kind = spec.split("@")[0]
    assert block["faults_injected"]["rig_to_host"][kind] == host.last_tick - K0 + 1  # feedback frames rewritten


def test_cli_rig_side_nan_exits_3_and_counts_only_what_it_rewrote(tmp_path):
    out = tmp_path / "run"
    assert main(["hil", DEMO, "--bus", "virtual:fs-cli-nan", "--lockstep", "--duration", "0.5", "--rig-fault",
                 "nan@0.3", "--out", str(out), "--no-rrd"]) == 3
    s = json.loads((out / "summary.json").read_text())
    assert "implausible feedback" in s["hil"]["abort_reason"]
    t = s["timing"]["driver_only"]
    assert t["faults_injected"]["rig_to_host"]["nan"] == t["cycles"] - K0  # the rig's feedback of ticks 300..


def test_a_rig_lost_between_variants_ends_the_run_with_exit_3_and_keeps_the_completed_variant(tmp_path, monkeypatch,
                                                                                            capsys):
    """The second variant's link cannot be opened (as LoopbackBus reports a refused connect): the first
    variant's outputs are written, the run is aborted (exit 3, not the bad-input 2)."""
    import scenarios.apps.hil as C

    opened = []
    real = C.open_bus

    def open_bus_then_lose_the_rig(spec, **kw):
        opened.append(spec)
        if len(opened) > 2:  # variant 1 opened the rig's and the host's ends
            raise LinkUnavailable("bus: loopback unix:/tmp/rig.sock (connect): Connection refused")
        return real(spec, **kw)

    monkeypatch.setattr(C, "open_bus", open_bus_then_lose_the_rig)
    out = tmp_path / "run"
    rc = main(["hil", DEMO, "--bus", "virtual:fs-lost", "--lockstep", "--duration", "0.3", "--out", str(out),
               "--no-rrd"])
    assert rc == 3
    s = json.loads((out / "summary.json").read_text())
    assert list(s["hil"]["variants"]) == ["driver_only"] and (out / "traces" / "driver_only.csv").is_file()
    assert s["hil"]["abort_reason"].startswith("foma_ff: rig lost before the variant started")
    assert "aborted" in capsys.readouterr().err


def test_a_stop_while_a_variant_is_being_built_ends_the_run_at_once_keeping_the_completed_variants(tmp_path,
                                                                                                  monkeypatch):
    import scenarios.runtime.compose as compose

    real = compose.build_closed_loop
    calls = []

    def build_and_get_a_sigterm(res, variant, cache, **kw):
        calls.append(variant.name)
        if variant.name == "foma_ff":
            os.kill(os.getpid(), signal.SIGTERM)  # handled by foma hil's handler: raises out of this build
            time.sleep(5)  # never reached in full: the handler runs at the next bytecode
        return real(res, variant, cache, **kw)

    monkeypatch.setattr(compose, "build_closed_loop", build_and_get_a_sigterm)
    out = tmp_path / "run"
    start = time.monotonic()
    rc = main(["hil", DEMO, "--bus", "virtual:fs-stop", "--lockstep", "--duration", "0.3", "--out", str(out),
               "--no-rrd"])
    assert rc == 128 + signal.SIGTERM and time.monotonic() - start < 60  # not the 5 s sleep per call, not a hang
    s = json.loads((out / "summary.json").read_text())
    assert list(s["hil"]["variants"]) == ["driver_only"] and s["hil"]["stopped_by"] == "SIGTERM"
    assert calls.count("foma_ff") == 1 and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("after", ["pydantic", "numba", "hil.config"])
def test_sigint_while_foma_loads_its_modules_is_one_line_and_exit_130(after, tmp_path):
    """SIGINT once the import of ``after`` has finished (``-X importtime`` reports each import as it ends, so
    the signal lands at a known point, not after a guessed delay)."""
    proc = subprocess.Popen(
        [sys.executable, "-X", "importtime", "-m", "scenarios.apps.cli", "hil", DEMO, "--bus", "virtual:x",
         "--lockstep", "--out", str(tmp_path / "o")],
        stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
        # SIGINT as a terminal delivers it: a job started in the background inherits it ignored, and Python
        # then leaves it ignored instead of raising KeyboardInterrupt
        preexec_fn=_default_sigint,
    )
    try:
        lines = []
        deadline = time.monotonic() + 60
        for line in proc.stderr:
            lines.append(line)
            if line.split("|")[-1].strip() == after:
                proc.send_signal(signal.SIGINT)
                break
            assert time.monotonic() < deadline
        rest = proc.communicate(timeout=60)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    err = "".join(lines) + rest
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "foma hil: interrupted" in err
