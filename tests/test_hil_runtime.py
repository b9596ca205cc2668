"""Paced runner on a simulated clock, bus SPEC parsing, ``foma rig`` errors and a two-process run."""

import json
import signal
import subprocess
import sys
import time

import pytest

from hil import codec as K
from hil.config import load_link_preset
from hil.host import HostLink
from hil.realtime import SimulatedClock, run_paced
from hil.transport import BusSpec, Port, open_bus, parse_bus_spec
from scenarios.apps.cli import main
from scenarios.core.parameters import ParameterError


def test_paced_loop_on_a_simulated_clock_counts_overruns_and_never_drifts():
    clock = SimulatedClock(spin_step_ns=1000)
    starts = []

    def step(k):
        starts.append(clock.now_ns)
        clock.advance(2.5e-3 if k == 5 else 0.2e-3)  # tick 5 takes 2.5 periods

    rep = run_paced(step, 1e-3, 20, clock_ns=clock.clock_ns, sleep=clock.sleep, spin_s=1e-4)
    # tick 5 ends 1.5 ms after deadline 6; the catch-up tick 6 then ends 0.7 ms after deadline 7
    assert rep.ticks == 20 and rep.overruns == 2
    # ticks 6 and 7 start late (catch-up), later ticks are back on their absolute deadlines
    assert rep.lateness_s[6] > 1e-3 and rep.lateness_s[7] > 0
    # on time: within two clock readings (2 us) of the deadline, the spin's granularity
    assert max(rep.lateness_s[:5]) <= 2e-6 and max(rep.lateness_s[9:]) <= 2e-6
    assert starts[19] - starts[0] == pytest.approx(19e6, abs=3000)  # no drift: absolute deadlines


@pytest.mark.parametrize(
    ("text", "spec"),
    [
        ("virtual:rig", BusSpec("virtual", "rig")),
        ("socketcan:vcan0,bitrate=500000", BusSpec("socketcan", "vcan0", 500000)),
        ("loopback:unix:/tmp/a.sock,role=listen", BusSpec("loopback", "unix:/tmp/a.sock", None, {"role": "listen"})),
        ("loopback:tcp:127.0.0.1:29536", BusSpec("loopback", "tcp:127.0.0.1:29536")),
    ],
)
def test_bus_spec_parser(text, spec):
    assert parse_bus_spec(text) == spec


@pytest.mark.parametrize(
    "text",
    ["", ":x", "virtual:a,bitrate=fast", "virtual:a,junk", "udp_multicast:239.0.0.1", "nosuch:a",
     "loopback:tcp:10.0.0.1:5"],
)
def test_bad_bus_specs_are_parameter_errors(text):
    with pytest.raises(ParameterError):
        open_bus(text)


def test_socketcan_only_when_present():
    try:
        bus = open_bus("socketcan:vcan0")
    except ParameterError:
        pytest.skip("no socketcan vcan0 on this machine")
    bus.shutdown()


@pytest.mark.parametrize("argv", [["rig", "--bus", "nosuch:x"], ["rig", "--bus", "virtual:x", "--duration", "-1"],
                                  ["rig", "--bus", "virtual:x", "--duration", "0.1", "--ideal"]])
def test_foma_rig_input_errors_are_one_line_and_exit_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("foma rig: error:")


def test_foma_rig_in_another_process_answers_over_a_unix_socket_and_stops_safely_on_sigterm(tmp_path):
    cfg, _ = load_link_preset()
    path = tmp_path / "rig.sock"
    proc = subprocess.Popen(
        [sys.executable, "-m", "scenarios.apps.cli", "rig", "--bus", f"loopback:unix:{path},role=listen", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60.0  # first start may compile (numba cache per source digest)
        while not path.exists():
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline
            time.sleep(0.05)  # integration test: waiting for another process, not pacing a unit
        port = Port(open_bus(f"loopback:unix:{path},role=connect"))
        host = HostLink(cfg, max_samples=10000)
        t0 = time.monotonic()
        energised = False
        # generous: on a loaded 2-core CI machine the rig process may still be compiling its step
        while time.monotonic() - t0 < 30.0 and not energised:
            t = time.monotonic() - t0
            mid, data = host.command(t, 0.02)
            port.send(mid, data, t)
            msg = port.bus.recv(timeout=0.05)
            host.receive(time.monotonic() - t0, [msg] if msg is not None else [])
            energised = host.feedback is not None and host.feedback.state == K.STATE_ACTIVE
        assert energised, "the rig never went active on our commands"
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
        port.close()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["stopped_by"] == "SIGTERM" and summary["motor"] == "de-energised"
    assert summary["frames_rx"] > 0 and summary["ticks"] > 0


def test_foma_rig_with_a_scenario_and_foma_hil_run_as_two_processes(tmp_path):
    """``foma rig --scenario`` + ``foma hil --rig none`` over a Unix socket, each its own process.

    Real time on a shared 2-core machine: the host must reach the rig (arm on its active
    feedback) and write its outputs; the run may still end in the safe state if the machine
    stalls one side for longer than its timeout (rig 5, host 6 cycles) (exit 3, reported, not a failure here).
    """
    path = tmp_path / "rig.sock"
    out = tmp_path / "hil"
    demo = "hil_broadside_demo"
    rig = subprocess.Popen(
        [sys.executable, "-m", "scenarios.apps.cli", "rig", "--scenario", demo,
         "--bus", f"loopback:unix:{path},role=listen", "--json", "--duration", "120"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        deadline = time.monotonic() + 90.0  # the rig compiles before it listens
        while not path.exists():
            assert rig.poll() is None, rig.stderr.read()
            assert time.monotonic() < deadline
            time.sleep(0.05)  # waiting for another process, not pacing a unit
        host = subprocess.run(
            [sys.executable, "-m", "scenarios.apps.cli", "hil", demo, "--bus", f"loopback:unix:{path}", "--rig", "none",
             "--duration", "0.5", "--out", str(out), "--no-rrd"],
            capture_output=True, text=True, timeout=180, check=False,
        )
        rig.send_signal(signal.SIGTERM)
        rig_out, rig_err = rig.communicate(timeout=30)
    finally:
        if rig.poll() is None:
            rig.kill()
    assert host.returncode in (0, 3), host.stderr
    summary = json.loads((out / "summary.json").read_text())
    for name, info in summary["hil"]["variants"].items():
        assert info["armed"], (name, info["abort_reason"])  # the host reached the rig and it went active
        assert info["rows_written"] > 0 and (out / "traces").is_dir()
        t = summary["timing"][name]
        assert t["frames_received"] > 0 and t["round_trip_latency"]["p50_s"] > 0
    assert summary["hil"]["rig"] == "none"
    assert rig.returncode == 128 + signal.SIGTERM, rig_err
    rs = json.loads(rig_out.strip().splitlines()[-1])
    assert rs["rig"] == f"scenario {demo} (emulated)" and rs["frames_rx"] > 0 and rs["motor"] == "de-energised"
