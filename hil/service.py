"""``foma rig``: the emulated rig in real time on a bus, with a safe stop on SIGINT/SIGTERM.

Which rig:

- without ``--scenario``: :class:`hil.rig.RigEmulator` on the link preset's bench (``rig_mode``);
- with ``--scenario SCENARIO.yaml``: :func:`hil.emulated.emulated_rig` of that scenario, i.e. the
  same loaded steering rig (scenario plant and cascade, rig imperfections, load simulator) that
  ``foma hil --rig emulated`` runs in-process (``ideal``: ``--rig emulated-ideal``), so ``foma rig --scenario S --bus loopback:unix:P,role=listen`` and
  ``foma hil S --bus loopback:unix:P --rig none`` are one HIL run in two processes. The rig keeps
  its state between host connections (a real rig does too): the second variant of a ``foma hil``
  run starts from where the first left the wheel, after the rig's command timeout and re-arming.

``faults`` (``--fault``, same SPEC as ``foma hil --fault``) act on the frames the rig sends
(feedback and status), through :class:`hil.faults.FaultInjector` seeded by ``seed``.
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time

from hil.config import load_link_preset
from hil.faults import FaultInjector, parse_fault
from hil.realtime import apply_scheduling, run_paced
from hil.rig import RigEmulator
from hil.transport import Port, open_bus
from scenarios.core.parameters import ParameterError

EXIT_OK = 0


def run_rig(
    bus: str,
    duration_s: float | None = None,
    preset: str = "default",
    fifo_priority: int | None = None,
    cpu: int | None = None,
    json_out: bool = False,
    scenario: str | None = None,
    faults: list[str] = (),
    seed: int = 0,
    ideal: bool = False,
    stream=sys.stdout,
) -> int:
    """Run the emulated rig for ``duration_s`` (None: until a signal); returns the exit status."""
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0.0):
        raise ParameterError(f"duration: must be a positive number of seconds, got {duration_s}")
    cfg, _ = load_link_preset(preset)
    specs = [parse_fault(f) for f in faults]
    if ideal and scenario is None:
        raise ParameterError("ideal: selects the ideal bench of a scenario's rig, needs --scenario")
    bench = "emulated-ideal" if ideal else "emulated"
    if scenario is not None:
        from hil.emulated import emulated_rig
        from scenarios.runtime.resolve import load_resolved

        res = load_resolved(scenario)
        if abs(res.base_step_s - cfg.cycle_time_s) > 1e-12:
            raise ParameterError(f"scenario {res.scenario.name}: base_step_s {res.base_step_s} must equal the link "
                                 f"cycle {cfg.cycle_time_s} s")

        def make_rig():
            return emulated_rig(res, cfg, bench)
    else:
        def make_rig():
            return RigEmulator(cfg)
    rig = make_rig()
    rig.tick(0, [])  # compile and warm up before the first deadline; state re-made below
    rig = make_rig()
    inj = FaultInjector(specs, seed=seed, cycle_time_s=cfg.cycle_time_s) if specs else None
    port = Port(open_bus(bus))
    stop = {"signal": None}

    def on_signal(signum, _frame):
        stop["signal"] = signum

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    n_ticks = round(duration_s / cfg.cycle_time_s) if duration_s is not None else 10**12
    capacity = min(n_ticks, 10**7)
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

    try:
        scheduling = apply_scheduling(fifo_priority, cpu)
        report = run_paced(step, dt, capacity, should_stop=lambda: stop["signal"] is not None, scheduling=scheduling)
    finally:
        for mid, data in rig.safe_stop():
            try:
                port.send(mid, data, time.time())
            except Exception:  # the bus may be gone; the motor is off either way
                pass
        port.close()
        for s, handler in previous.items():
            signal.signal(s, handler)
    summary = report.summary()
    summary.update(
        {
            "stopped_by": signal.Signals(stop["signal"]).name if stop["signal"] else "duration",
            "frames_rx": port.rx_frames,
            "frames_tx": port.tx_frames,
            "rx_overflow": port.overflow,
            "rejected": rig.rejected,
            "rig": f"scenario {res.scenario.name} ({bench})" if scenario is not None else f"bench ({cfg.rig_mode})",
            "faults_injected": dict(inj.counts) if inj is not None else {},
            "link_state": rig.link_state.name,
            "motor": "de-energised",
            "latency_note": "round-trip latency is measured by the host from the echoed counter",
        }
    )
    if json_out:
        print(json.dumps(summary), file=stream)
    else:
        us = 1e6
        print(
            f"rig: {summary['ticks']} ticks of {dt * 1e3:g} ms ({summary['scheduling']}), "
            f"stopped by {summary['stopped_by']}, motor de-energised\n"
            f"  lateness p50 {summary['lateness_p50_s'] * us:.1f} us  p99 {summary['lateness_p99_s'] * us:.1f} us  "
            f"max {summary['lateness_max_s'] * us:.1f} us; overruns {summary['overruns']}\n"
            f"  compute  p50 {summary['compute_p50_s'] * us:.1f} us  p99 {summary['compute_p99_s'] * us:.1f} us\n"
            f"  frames rx {port.rx_frames} tx {port.tx_frames} overflow {port.overflow}; "
            f"rejected {rig.rejected}; link {rig.link_state.name}",
            file=stream,
        )
    return EXIT_OK if stop["signal"] is None else 128 + int(stop["signal"])
