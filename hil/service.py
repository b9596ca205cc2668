"""``foma rig``: the emulated rig in real time on a bus, with a safe stop on SIGINT/SIGTERM.

Which rig:

- without ``--scenario``: :class:`hil.rig.RigEmulator` on the link preset's bench (``rig_mode``);
- with ``--scenario SCENARIO.yaml``: :func:`hil.emulated.emulated_rig` of that scenario, i.e. the
  same loaded steering rig (scenario plant and cascade, rig imperfections, load simulator) that
  ``foma hil --rig emulated`` runs in-process (``ideal``: ``--rig emulated-ideal``), so
  ``foma rig --scenario S --bus loopback:unix:P,role=listen`` and
  ``foma hil S --bus loopback:unix:P --rig none`` are one HIL run in two processes. The rig keeps
  its state between host connections (a real rig does too): the second variant of a ``foma hil``
  run starts from where the first left the wheel, after the rig's command timeout and re-arming.

``faults`` (``--fault``, same SPEC as ``foma hil --fault``) act on the frames the rig sends
(feedback and status), through :class:`hil.faults.FaultInjector` seeded by ``seed``.

Fail safe on its own: the rig ticks whatever the host does. Its sends never wait (a frame the
transport cannot take is dropped, ``tx_dropped``), a poll reads at most the link's read limit and
discards frames older than ``max_frame_age_s`` (``rx_stale``), so a host that stops (SIGSTOP, a crash,
a full socket buffer) costs the rig its commands and nothing else: its receiver times out after
``rig_receiver.timeout_cycles`` and the motor is de-energised. SIGINT/SIGTERM end the run at the next
tick (the motor de-energised, its last frames sent without waiting).

:func:`run_rig` takes a :class:`RigOptions`: checks and rig (:func:`prepare_rig`), the paced run with
its safe stop (:func:`run_paced_rig`), the summary (:func:`rig_summary`), printed as text or JSON.
"""

from __future__ import annotations

import contextlib
import json
import math
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

from hil.config import LinkConfig, load_link_preset
from hil.faults import FaultInjector, FaultSpec, parse_fault
from hil.realtime import TimingReport, apply_scheduling, run_paced
from hil.rig import RigEmulator
from hil.transport import Port, open_bus
from scenarios.core.parameters import ParameterError

EXIT_OK = 0


@dataclass(frozen=True)
class RigOptions:
    """The settings of ``foma rig`` (its command-line options).

    ``duration_s`` [s]: how long to run (None: until SIGINT/SIGTERM); ``preset``: the link preset
    ``hil/presets/link_<preset>.yaml``; ``fifo_priority``/``cpu``: SCHED_FIFO and affinity to try;
    ``json_out``: the summary as one JSON line; ``scenario``: that scenario's emulated rig instead of the
    preset's bench (``ideal``: its ideal bench); ``faults``: fault SPECs on the rig's frames, seeded ``seed``.
    """

    bus: str
    duration_s: float | None = None
    preset: str = "default"
    fifo_priority: int | None = None
    cpu: int | None = None
    json_out: bool = False
    scenario: str | None = None
    faults: tuple[str, ...] = ()
    seed: int = 0
    ideal: bool = False


@dataclass(frozen=True)
class RigPlan:
    """What :func:`prepare_rig` checked and loaded: the link, the parsed faults, a maker of fresh rigs and
    the rig's description for the summary."""

    cfg: LinkConfig
    faults: tuple[FaultSpec, ...]
    make_rig: Callable[[], RigEmulator]
    label: str


def prepare_rig(opts: RigOptions) -> RigPlan:
    """Check the options (ParameterError on bad input) and load the link preset and the rig's scenario."""
    if opts.duration_s is not None and not (math.isfinite(opts.duration_s) and opts.duration_s > 0.0):
        raise ParameterError(f"duration: must be a positive number of seconds, got {opts.duration_s}")
    cfg, _ = load_link_preset(opts.preset)
    specs = tuple(parse_fault(f) for f in opts.faults)
    if opts.ideal and opts.scenario is None:
        raise ParameterError("ideal: selects the ideal bench of a scenario's rig, needs --scenario")
    if opts.scenario is None:
        return RigPlan(cfg, specs, lambda: RigEmulator(cfg), f"bench ({cfg.rig_mode})")
    from hil.emulated import emulated_rig
    from scenarios.runtime.resolve import load_resolved

    bench = "emulated-ideal" if opts.ideal else "emulated"
    res = load_resolved(opts.scenario)
    if abs(res.base_step_s - cfg.cycle_time_s) > 1e-12:
        raise ParameterError(f"scenario {res.scenario.name}: base_step_s {res.base_step_s} must equal the link "
                             f"cycle {cfg.cycle_time_s} s")
    return RigPlan(cfg, specs, lambda: emulated_rig(res, cfg, bench), f"scenario {res.scenario.name} ({bench})")


def rig_port(bus, cfg: LinkConfig) -> Port:
    """The rig's port in real time: the link's read limit, frames older than ``max_frame_age_s`` stale."""
    return Port(bus, read_limit=cfg.rx_read_limit_frames_per_cycle, max_age_s=cfg.max_frame_age_s)


def _paced_step(cfg: LinkConfig, rig, port: Port, inj: FaultInjector | None) -> Callable[[int], None]:
    """Tick ``k`` of the rig on the clock since the first tick (see :meth:`RigEmulator.tick`), faults, send."""
    dt = cfg.cycle_time_s
    t0 = [None]

    def step(k: int) -> None:
        now = time.perf_counter()
        if t0[0] is None:
            t0[0] = now
        out = rig.tick(k, port.poll(cfg.rx_budget_frames_per_cycle), now - t0[0])  # clock time: see RigEmulator.tick
        if inj is not None:
            out = inj.process(k * dt, out)
        for mid, data in out:
            port.send(mid, data, k * dt)

    return step


def run_paced_rig(opts: RigOptions, cfg: LinkConfig, rig, port: Port, inj: FaultInjector | None,
                  stop: dict) -> TimingReport:
    """The rig paced in real time for ``opts.duration_s`` or until SIGINT/SIGTERM (its number in ``stop``).

    Afterwards, errors included: the rig de-energised and its last frames sent (bus errors ignored), the
    port closed and the signal handlers restored.
    """
    def on_signal(signum, _frame):
        stop["signal"] = signum

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    n_ticks = round(opts.duration_s / cfg.cycle_time_s) if opts.duration_s is not None else 10**12
    capacity = min(n_ticks, 10**7)
    step = _paced_step(cfg, rig, port, inj)
    try:
        scheduling = apply_scheduling(opts.fifo_priority, opts.cpu)
        return run_paced(step, cfg.cycle_time_s, capacity, should_stop=lambda: stop["signal"] is not None,
                         scheduling=scheduling)
    finally:
        for mid, data in rig.safe_stop():
            with contextlib.suppress(Exception):  # the bus may be gone; the motor is off either way
                port.send(mid, data, time.time())
        port.close()
        for s, handler in previous.items():
            signal.signal(s, handler)


def rig_summary(report: TimingReport, rig, port: Port, inj: FaultInjector | None, label: str,
                signum: int | None) -> dict:
    """The run's summary: pacing figures [s], how it stopped, frame counts, rejections, faults, link state."""
    summary = report.summary()
    summary.update(
        {
            "stopped_by": signal.Signals(signum).name if signum else "duration",
            "frames_rx": port.rx_frames,
            "frames_tx": port.tx_frames,
            "tx_dropped": port.tx_dropped,
            "rx_overflow": port.overflow,
            "rx_stale": port.stale,
            "rejected": rig.rejected,
            "deenergised": dict(rig.deenergised),
            "max_command_age_energised_s": rig.max_command_age_energised_s,
            "rig": label,
            "faults_injected": dict(inj.counts) if inj is not None else {},
            "link_state": rig.link_state.name,
            "motor": "de-energised",
            "latency_note": "round-trip latency is measured by the host from the echoed counter",
        }
    )
    return summary


def format_rig_summary(summary: dict) -> str:
    """The summary as the lines ``foma rig`` prints (times in µs)."""
    us = 1e6
    return (
        f"rig: {summary['ticks']} ticks of {summary['period_s'] * 1e3:g} ms ({summary['scheduling']}), "
        f"stopped by {summary['stopped_by']}, motor de-energised\n"
        f"  lateness p50 {summary['lateness_p50_s'] * us:.1f} us  p99 {summary['lateness_p99_s'] * us:.1f} us  "
        f"max {summary['lateness_max_s'] * us:.1f} us; overruns {summary['overruns']}\n"
        f"  compute  p50 {summary['compute_p50_s'] * us:.1f} us  p99 {summary['compute_p99_s'] * us:.1f} us\n"
        f"  frames rx {summary['frames_rx']} tx {summary['frames_tx']} (dropped {summary['tx_dropped']}) overflow "
        f"{summary['rx_overflow']} stale {summary['rx_stale']}; rejected {summary['rejected']}; link "
        f"{summary['link_state']}\n"
        f"  de-energised {summary['deenergised']}; oldest command while energised "
        f"{summary['max_command_age_energised_s'] * 1e3:.2f} ms"
    )


def run_rig(opts: RigOptions, stream=sys.stdout) -> int:
    """Run the emulated rig (see the module docstring); returns the exit status (128 + the signal after one)."""
    plan = prepare_rig(opts)
    rig = plan.make_rig()
    rig.tick(0, [])  # compile and warm up before the first deadline; state re-made below
    rig = plan.make_rig()
    inj = FaultInjector(plan.faults, seed=opts.seed, cycle_time_s=plan.cfg.cycle_time_s) if plan.faults else None
    port = rig_port(open_bus(opts.bus), plan.cfg)
    stop = {"signal": None}
    report = run_paced_rig(opts, plan.cfg, rig, port, inj, stop)
    summary = rig_summary(report, rig, port, inj, plan.label, stop["signal"])
    print(json.dumps(summary) if opts.json_out else format_rig_summary(summary), file=stream)
    return EXIT_OK if stop["signal"] is None else 128 + int(stop["signal"])
