"""Fail safe across processes, in real time over a Unix socket in the test's tmp dir.

- ``foma rig`` against a host (this test) that stops sending and reading: the rig de-energises within its
  command timeout, keeps ticking with its send buffer full, and SIGTERM ends it at once;
- ``foma hil --rig none`` against a rig (this test, :class:`hil.rig.RigEmulator` paced by
  :func:`hil.realtime.run_paced`): SIGSTOP of the host de-energises the rig within its timeout, and the
  resumed host takes none of its buffered feedback as fresh (stale) and ends in its safe state (exit 3,
  files written); a rig that stops reading while its feedback looks fine fills the host's send buffer,
  and SIGTERM still ends the host within its ramp.

Real time on a shared 2-core VM: what is asserted is counted in rig ticks or read from the programs'
own summaries, never a measured duration; every wait has a generous bound (first runs compile for a
minute or more) and every process is killed on the way out.
"""

from __future__ import annotations

import contextlib
import json
import signal
import subprocess
import sys
import time

import pytest

from hil import codec as K
from hil.config import load_link_preset
from hil.host import HostLink
from hil.realtime import run_paced
from hil.rig import RigEmulator
from hil.transport import LoopbackBus, Port

CFG, _ = load_link_preset()
DT = CFG.cycle_time_s
RX = CFG.rig_receiver
CODEC = K.RigCodec()
FOMA = [sys.executable, "-m", "scenarios.apps.cli"]
START_S = 240.0  # a first run compiles the rig step or the host cycle (1-2 min each on this VM)


def _wait_for(predicate, timeout_s: float, what: str, proc=None) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"{what}: process ended early ({proc.returncode}): {proc.stderr.read()[-2000:]}")
        assert time.monotonic() < deadline, f"{what}: not within {timeout_s} s"
        time.sleep(0.02)  # waiting for another process, not pacing a unit


@contextlib.contextmanager
def _process(argv):
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                proc.send_signal(signal.SIGCONT)
                proc.kill()
        with contextlib.suppress(ValueError, OSError):  # already collected
            proc.communicate(timeout=30)


def test_foma_rig_de_energises_within_its_timeout_when_the_host_stops_and_sigterm_ends_it_while_it_cannot_send(
        tmp_path):
    path = tmp_path / "rig.sock"
    with _process([*FOMA, "rig", "--bus", f"loopback:unix:{path},role=listen", "--json"]) as proc:
        _wait_for(path.exists, START_S, "foma rig listening", proc)
        bus = LoopbackBus(f"unix:{path}", role="connect")
        port = Port(bus, read_limit=1000)
        host = HostLink(CFG)
        feedback: list[K.Feedback] = []
        sends: list[float] = []
        t0 = time.monotonic()

        def settled() -> bool:
            """50 active feedback frames in a row, our last 50 commands each within 2 ms of the one before."""
            recent = feedback[-50:]
            gaps = [b - a for a, b in zip(sends[-51:], sends[-50:], strict=False)]
            return (len(recent) == 50 and all(f.state == K.STATE_ACTIVE for f in recent) and len(gaps) == 50
                    and max(gaps) < 2e-3)

        while not settled():
            assert proc.poll() is None, "the rig ended"
            if time.monotonic() - t0 > 60.0:
                assert any(f.state == K.STATE_ACTIVE for f in feedback), "the rig never went active on our commands"
                pytest.skip("the rig went active, but this test's own 1 ms command stream never held 50 gaps under "
                            "2 ms in 60 s (machine load)")
            now = time.monotonic()
            port.send(*host.command(now - t0, 0.02))
            sends.append(now)
            feedback += [CODEC.decode_feedback(m.data) for m in port.poll(1000) if m.arbitration_id == K.FEEDBACK_ID]
            while time.monotonic() < now + DT:
                pass  # a 1 ms command stream (spin: a sleep here stalls for milliseconds on this VM)
        last_counter = (host.counter - 1) % K.COUNTER_MODULO
        mark = len(feedback)
        time.sleep(1.5)  # the host stops: no commands, nothing read; the rig's 278-record socket buffer fills
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)  # the rig cannot send, yet it ends
        assert proc.returncode == 128 + signal.SIGTERM, err
        for _ in range(100):  # what the rig sent after our last command is still in the socket
            batch = port.poll(1000)
            if not batch:
                break
            feedback += [CODEC.decode_feedback(m.data) for m in batch if m.arbitration_id == K.FEEDBACK_ID]
        port.close()
    after = feedback[mark:]
    first = next(i for i, f in enumerate(after) if f.command_counter_echo == last_counter)  # the tick that took it
    assert after[first].state == K.STATE_ACTIVE
    off = next(i for i, f in enumerate(after[first:]) if f.state != K.STATE_ACTIVE)
    # rig ticks from the last command to the motor off: its timeout on schedule, fewer if the rig ran late,
    # more if it caught up early afterwards; the bound that holds on any machine is in clock time, the
    # command age below (the rig de-energises on the age of its last good command)
    assert off >= 1, off
    assert all(f.state == K.STATE_FAULT and f.faults & K.FAULT_TIMEOUT and f.motor_voltage_v == 0.0
               for f in after[first + off:])
    s = json.loads(out.strip().splitlines()[-1])
    assert s["stopped_by"] == "SIGTERM" and s["motor"] == "de-energised" and s["link_state"] == "TIMEOUT"
    assert s["tx_dropped"] > 0  # it kept ticking with its send buffer full
    assert s["deenergised"]["timeout"] >= 1
    assert s["max_command_age_energised_s"] <= (RX.timeout_cycles - 0.5) * DT + 1e-9


class RigPeer:
    """The bench rig on the listening end of a Unix socket, paced at 1 ms by :func:`hil.realtime.run_paced`.

    ``mode(k)`` chooses each tick: ``"run"`` (poll, tick, send), ``"mute-reader"`` (read nothing, send
    feedback that looks fine: active, no faults, the wheel where it was) or ``"stop"``.
    """

    def __init__(self, path, trace_ticks: int) -> None:
        self.bus = LoopbackBus(f"unix:{path}", role="listen")
        self.port = Port(self.bus, read_limit=CFG.rx_read_limit_frames_per_cycle, max_age_s=CFG.max_frame_age_s)
        self.rig = RigEmulator(CFG)
        self.rig.tick(0, [])  # compile before the first deadline
        self.rig = RigEmulator(CFG)
        self.t0: float | None = None
        self.energised: list[bool] = []
        self.t_last_good: list[float] = []
        self.times: list[float] = []
        self._fb_counter = 0

    def step(self, k: int, mode: str) -> None:
        now = time.monotonic()
        if self.t0 is None:
            self.t0 = now
        t = now - self.t0
        if mode == "run":
            out = self.rig.tick(k, self.port.poll(CFG.rx_budget_frames_per_cycle), t)
        else:
            fb = self.rig.state.out
            wheel = float(fb[3])
            out = [(K.FEEDBACK_ID, CODEC.encode_feedback(self.rig.tx_counter, self.rig.echo, wheel, 0.0, 0.0, 0.0,
                                                         K.STATE_ACTIVE, 0))]
            self.rig.tx_counter = (self.rig.tx_counter + 1) % K.COUNTER_MODULO
        for mid, data in out:
            self.port.send(mid, data)
        self.times.append(t)
        self.energised.append(self.rig.energised)
        self.t_last_good.append(self.rig.receiver.t_last_good or -1.0)

    def run(self, mode, limit_s: float) -> None:
        """Tick until ``mode(k)`` says stop (or ``limit_s`` of ticks); one paced run (see :class:`Script`)."""
        modes = []

        def step(k):
            modes.append(mode(k))
            if modes[-1] != "stop":
                self.step(k, modes[-1])

        # spin through the whole period (never sleep): on this VM a sleeping 1 ms loop stalls for several ms
        # now and then (hil/NOTES.md), more than the host's 6-cycle timeout
        run_paced(step, DT, round(limit_s / DT), should_stop=lambda: bool(modes) and modes[-1] == "stop", spin_s=DT)

    def energised_run(self, n: int) -> bool:
        return len(self.energised) >= n and all(self.energised[-n:])

    def close(self) -> None:
        self.port.close()


def _hil(path, out):
    return [*FOMA, "hil", "hil_broadside_demo", "--bus", f"loopback:unix:{path}", "--rig", "none", "--duration", "60",
            "--out", str(out), "--no-rrd"]


class Script:
    """Phases of a :class:`RigPeer` run in one paced loop (a second run_paced would pause the rig for its
    garbage collection): each phase is (mode, until) and ``until()`` ends it; ``at_end`` runs as a phase ends."""

    def __init__(self, rig: RigPeer, host, phases) -> None:
        self.rig, self.host, self.phases = rig, host, list(phases)
        self.marks: list[int] = []  # the tick each phase ended at

    def __call__(self, k: int) -> str:
        while self.phases:
            mode, until, at_end = self.phases[0]
            if not until():
                return mode
            self.marks.append(len(self.rig.energised))
            self.phases.pop(0)
            if at_end is not None:
                at_end()
        return "stop"


def test_sigstop_of_foma_hil_de_energises_the_rig_within_its_timeout_and_the_resumed_host_ends_safely(tmp_path):
    path, out = tmp_path / "rig.sock", tmp_path / "hil"
    rig = RigPeer(path, trace_ticks=0)
    try:
        with _process(_hil(path, out)) as host:
            def ticks_since(phase, n):
                return lambda: len(rig.energised) >= script.marks[phase] + n

            script = Script(rig, host, [
                # until the host has run the rig for 50 ms (or gave up): the host compiles first
                ("run", lambda: rig.energised_run(50) or host.poll() is not None,
                 lambda: rig.energised_run(50) and host.send_signal(signal.SIGSTOP)),
                ("run", ticks_since(0, 1000), lambda: host.send_signal(signal.SIGCONT)),  # 1 s stopped
                ("run", lambda: host.poll() is not None, None),
            ])
            rig.run(script, START_S + 120.0)
            _armed_or_skip_after(rig, script, host)
            _, host_err = host.communicate(timeout=60)
    finally:
        rig.close()
    k_stop, k_cont = script.marks[0], script.marks[1]
    # the last command the rig took before the stop, and the first tick de-energised after it
    t_last = max(rig.t_last_good[k_stop:k_cont])
    k_last = rig.t_last_good.index(t_last)
    k_off = next(k for k in range(k_last, k_cont) if not rig.energised[k])
    # off at the rig's first tick (T - 0.5) cycles or more after the last command (clock time): the safety
    # bound is in clock time; in rig ticks that is T later on schedule, T + 1 if the tick that took the command
    # ran late, fewer if the rig ran late afterwards, more if it then caught up early (a loaded machine)
    limit = t_last + (RX.timeout_cycles - 0.5) * DT
    assert rig.times[k_off - 1] < limit <= rig.times[k_off] + 1e-9 and k_off > k_last
    assert not any(rig.energised[k_off:])  # never again: the resumed host sent no command it took as fresh
    assert rig.rig.max_command_age_energised_s <= (RX.timeout_cycles - 0.5) * DT + 1e-9
    assert rig.rig.deenergised["timeout"] >= 1
    assert host.returncode == 3, host_err
    s = json.loads((out / "summary.json").read_text())
    assert "timeout" in s["hil"]["abort_reason"], s["hil"]["abort_reason"]
    t = s["timing"]["driver_only"]
    assert t["rx_stale"] > 0  # its buffered feedback, a second old when it resumed, was not taken as fresh


def _armed_or_skip_after(rig: RigPeer, script: Script, host) -> None:
    """The first phase must have ended with the host running the rig; a host that aborted on its own first
    (this machine missed its 1 ms deadlines by more than the timeout) skips the test."""
    first = script.marks[0]
    if all(rig.energised[first - 50:first]) and first >= 50:
        return
    host.wait(60)
    if host.returncode == 3:
        pytest.skip("the host aborted on its own before the test could act (this machine missed 1 ms deadlines "
                    "by more than the timeout)")
    raise AssertionError(f"the host never armed the rig (exit {host.returncode})")


def test_sigterm_ends_foma_hil_whose_rig_stopped_reading(tmp_path):
    path, out = tmp_path / "rig.sock", tmp_path / "hil"
    rig = RigPeer(path, trace_ticks=0)
    try:
        with _process(_hil(path, out)) as host:
            sigterm = []
            script = Script(rig, host, [
                ("run", lambda: rig.energised_run(50) or host.poll() is not None, None),
                # the rig reads nothing for 0.5 s (the host's commands fill the socket's 278 records in about
                # 0.3 s) but its feedback looks fine; then SIGTERM, still not reading, until the host is gone
                ("mute-reader", lambda: len(rig.energised) >= script.marks[0] + 500 or host.poll() is not None,
                 lambda: host.poll() is None and (sigterm.append(True) or host.send_signal(signal.SIGTERM))),
                ("mute-reader", lambda: host.poll() is not None, None),
            ])
            rig.run(script, START_S + 120.0)
            _armed_or_skip_after(rig, script, host)
            _, host_err = host.communicate(timeout=60)
    finally:
        rig.close()
    s = json.loads((out / "summary.json").read_text())
    if s["hil"]["abort_reason"] != "driver_only: signal SIGTERM":
        # then the SIGTERM (if sent) came while it wrote its files or exited
        pytest.skip(f"the host aborted on its own before the SIGTERM (missed deadlines): {s['hil']['abort_reason']}")
    assert host.returncode == 128 + signal.SIGTERM, host_err  # ended by the SIGTERM, not killed by it
    assert s["hil"]["stopped_by"] == "SIGTERM"
    t = s["timing"]["driver_only"]
    assert t["frames_dropped"] > 0  # it went on cycling with its send buffer full
    info = s["hil"]["variants"]["driver_only"]
    assert info["rows_written"] == info["safe_state_cycle"] + 101  # the 100-cycle ramp, then the end
