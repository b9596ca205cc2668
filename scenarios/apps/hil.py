"""``foma hil``: every rig-capable variant of a scenario over the rig link, in real time or lock-step.

Per variant: the composition root builds the closed loop with ``actuator="rig"``; a
:class:`~hil.hostloop.HilHost` runs it, one host cycle per link cycle. The rig:

- ``--rig emulated`` (the imperfect bench, default) or ``--rig emulated-ideal`` (exact encoders, no dead
  time; :mod:`hil.emulated`) on ``virtual``: :class:`hil.emulated.LoadedRig` in this process, ticked in the
  host's paced step right after the host has sent (one Python thread: a second thread at 1 kHz would
  contend for the GIL and its spin would delay the host by up to the interpreter's switch interval);
- ``--rig emulated[-ideal]`` on ``loopback``: the same rig in this process on the listening end of the
  socket;
- ``--rig none``: a rig already on the bus (a real one, or ``foma rig --scenario SCENARIO`` in
  another process, which runs the same loaded rig as ``--rig emulated``, or with ``--ideal`` as
  ``--rig emulated-ideal``).

``--fault`` acts on the host's frames, ``--rig-fault`` on the in-process emulated rig's frames
(``foma rig --fault`` for a rig process). ``--fifo``/``--cpu`` are tried before the variants run;
the outcome (granted or refused) is in ``hil.scheduling`` and each timing block, and the previous
scheduling is restored afterwards. ``--spin-ms`` sets the paced loop's spin before each deadline (the
period or more: it never sleeps; not with ``--fifo`` while the kernel's RT throttling is on, which then
takes 50 ms per second). Measured figures: ``hil/NOTES.md``.

Real-time pacing by :func:`hil.realtime.run_paced`; ``lockstep=True`` (tests) runs cycle by cycle
without a clock (``Port.sync`` makes socket delivery deterministic). Outputs are those of ``foma run``
plus ``timing`` and ``hil`` blocks; the comparison table and the HIL-vs-SIL yaw-rate difference are
printed. A run that enters the safe state is written up to that point and exits with status 3.

Steps, each usable on its own (studies build their own rig or loop from them):

- one variant: :func:`build_setup` (host, in-process rig, ports, fault injectors: a :class:`HilSetup`
  with the cycle's host and rig halves), :func:`run_cycles` (lock-step, unpaced or paced),
  :func:`timing_block`; :func:`run_variant` is the three in a row, :func:`compare_variant` adds the
  SIL run and the HIL-vs-SIL figures;
- the command: :func:`prepare` (checks and loads, from a :class:`HilOptions`), :func:`run_variants`
  (signals, scheduling, live recording, every variant), :func:`summarise`, :func:`print_report`,
  :func:`write_extras`; :func:`run_hil` is all of them.
"""

from __future__ import annotations

import contextlib
import math
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hil.config import LinkConfig, load_link_preset
from hil.emulated import EMULATED_RIGS, describe, emulated_rig
from hil.emulated import rig_setup as bench_setup
from hil.faults import FaultInjector, FaultSpec, parse_fault
from hil.hostloop import HilHost
from hil.realtime import (
    DEFAULT_SPIN_S,
    TimingReport,
    apply_scheduling,
    current_scheduling,
    gc_paused,
    restore_scheduling,
    run_paced,
)
from hil.transport import BusSpec, LinkUnavailable, Port, open_bus, parse_bus_spec
from scenarios.apps.progress import note
from scenarios.core.parameters import ParameterError
from scenarios.runtime.columns import COL, TRACE_COLUMNS

if TYPE_CHECKING:
    from scenarios.apps.progress import Steps
    from scenarios.apps.run import RunResult, VariantResult
    from scenarios.runtime.resolve import Resolved

EXIT_OK = 0
EXIT_ABORTED = 3
#: columns of a host trace row that a live sink receives each cycle
N_TRACE = len(TRACE_COLUMNS)
#: share of a variant's paced cycles above which the overruns are warned about: ten times the real-time
#: target (< 0.1 %, hil/NOTES.md), beyond which lateness is no longer a rare event of the run
OVERRUN_WARNING_FRACTION = 0.01
#: how the timing line names a ``rejected`` count (any other key: its words)
REJECTED_LABELS = {"bad_crc": "bad CRC"}


@dataclass(frozen=True)
class HilOptions:
    """The settings of one ``foma hil`` command (its command-line options, see the module docstring).

    ``rig``: a name of :data:`hil.emulated.EMULATED_RIGS` or ``"none"``; ``duration_s`` [s]: only the first
    seconds of each variant (None: the whole scenario); ``faults`` and ``rig_faults``: fault SPECs
    (:func:`hil.faults.parse_fault`) on the host's and on the emulated rig's frames; ``spin_s`` [s]: the
    paced loop's spin before each deadline; ``out``: the output folder (None: ``out/<scenario>_hil``).
    """

    scenario: str
    bus: str
    rig: str = "emulated"
    out: str | None = None
    duration_s: float | None = None
    faults: tuple[str, ...] = ()
    rig_faults: tuple[str, ...] = ()
    lockstep: bool = False
    live: bool = False
    rrd: bool = True
    report: bool = False
    fifo_priority: int | None = None
    cpu: int | None = None
    spin_s: float = DEFAULT_SPIN_S


@dataclass(frozen=True)
class VariantOptions:
    """How one variant runs over the link.

    ``rig``: a name of :data:`hil.emulated.EMULATED_RIGS` (that bench in this process) or ``"none"`` (a rig
    already on the bus); ``faults`` act on the host's frames (host->rig), ``rig_faults`` on the in-process
    rig's (rig->host), their injectors seeded ``seed`` and ``seed + 1``; ``duration_ticks``: cycles
    0..duration_ticks (None: the whole run); ``lockstep``: cycle by cycle without a clock; ``unpaced``: the
    cycles back to back on tick time, each half timed (not with ``lockstep``); ``scheduling``: the label in
    the timing block; ``spin_s`` [s]: the paced loop's spin before each deadline.
    """

    bus: str
    rig: str = "emulated"
    faults: tuple[FaultSpec, ...] = ()
    rig_faults: tuple[FaultSpec, ...] = ()
    seed: int = 0
    duration_ticks: int | None = None
    lockstep: bool = False
    unpaced: bool = False
    scheduling: str = "default scheduler"
    spin_s: float = DEFAULT_SPIN_S

    def __post_init__(self) -> None:
        if self.unpaced and self.lockstep:
            raise ValueError("VariantOptions: unpaced timing needs lockstep=False (lock-step runs are not timed)")


def _percentiles(a: np.ndarray) -> dict[str, float | None]:
    if a.size == 0:
        return {"p50_s": None, "p99_s": None, "max_s": None}
    return {"p50_s": float(np.percentile(a, 50)), "p99_s": float(np.percentile(a, 99)), "max_s": float(a.max())}


def _run_unpaced(host_half, rig_half, n_cycles: int, done: Callable[[], bool]) -> dict[str, Any]:
    """Cycles 0..n_cycles-1 back to back on tick time, the garbage collector frozen as in a paced run.

    Per cycle, the host half (poll, :meth:`HilHost.cycle`, send) and the rig half (poll, rig tick,
    send; None: no rig in this process) are timed on the wall clock (``perf_counter_ns``) and in this
    thread's CPU time (``thread_time_ns``: without the time other processes hold the core). Returns
    ``cycles`` and (cycles, 2) ns arrays ``wall_ns`` and ``cpu_ns`` (host, rig).
    """
    wall = np.zeros((n_cycles, 2), dtype=np.int64)
    cpu = np.zeros((n_cycles, 2), dtype=np.int64)
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    k = 0
    with gc_paused():
        while k < n_cycles and not done():
            w0, c0 = clock(), cpu_clock()
            host_half(k, None)
            w1, c1 = clock(), cpu_clock()
            if rig_half is not None:
                rig_half(k, None)
            w2, c2 = clock(), cpu_clock()
            wall[k] = w1 - w0, w2 - w1
            cpu[k] = c1 - c0, c2 - c1
            k += 1
    return {"cycles": k, "wall_ns": wall[:k], "cpu_ns": cpu[:k]}


@dataclass(eq=False)
class HilSetup:
    """One variant's HIL set-up (:func:`build_setup`): the host, the in-process rig if any, ports and injectors.

    Cycle ``k`` is :meth:`host_half` then :meth:`rig_half`, with ``t_link`` [s] the link clock since the first
    cycle (None: tick time); :meth:`step` is one whole cycle as the lock-step and paced runs do it (the host
    half's wall time [ns] into ``host_compute_ns``); :meth:`close` ends the set-up safely.
    """

    host: HilHost
    host_port: Port
    n_cycles: int
    cycle_s: float
    rx_budget: int
    lockstep: bool
    rig: Any = None
    rig_port: Port | None = None
    inj: FaultInjector | None = None
    rig_inj: FaultInjector | None = None
    sink: Any = None
    stop: dict = field(default_factory=dict)
    host_compute_ns: np.ndarray = field(init=False)
    t0: float | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self.host_compute_ns = np.zeros(self.n_cycles)

    def host_half(self, k: int, t_link: float | None) -> None:
        """Host cycle ``k``: a stop request, poll, :meth:`HilHost.cycle`, the live sink, the host's faults, send."""
        host, port, dt = self.host, self.host_port, self.cycle_s
        if self.stop.get("signal") and host.stop_requested is None:
            host.stop_requested = f"signal {self.stop['signal']}"
        out = host.cycle(k, port.poll(self.rx_budget), t_link)
        if self.sink is not None:
            self.sink.append(host.traces[k, :N_TRACE])
        if self.inj is not None:
            out = self.inj.process(k * dt, out)
        for mid, data in out:
            port.send(mid, data, k * dt)

    def rig_half(self, k: int, t_link: float | None) -> None:
        """Rig tick ``k``: poll, tick, the rig's faults, send (lock-step: synced to the host's frames both ways)."""
        rig_port, dt = self.rig_port, self.cycle_s
        if self.lockstep:
            rig_port.sync(self.host_port.tx_frames)
        rig_out = self.rig.tick(k, rig_port.poll(self.rx_budget), t_link)
        if self.rig_inj is not None:
            rig_out = self.rig_inj.process(k * dt, rig_out)
        for mid, data in rig_out:
            rig_port.send(mid, data, k * dt)
        if self.lockstep:
            self.host_port.sync(rig_port.tx_frames)

    def step(self, k: int) -> None:
        """Cycle ``k`` on the link clock (lock-step: on tick time), the host half timed."""
        if self.lockstep:
            t_link = None
        else:
            now = time.perf_counter()
            if self.t0 is None:
                self.t0 = now
            t_link = now - self.t0
        start = time.perf_counter_ns()
        self.host_half(k, t_link)
        self.host_compute_ns[k] = time.perf_counter_ns() - start
        if self.rig is not None:
            self.rig_half(k, t_link)

    def close(self) -> None:
        """Safe stop, then the live sink flushed and the ports closed; bus errors here are ignored.

        The in-process rig is de-energised and sends its last frames; a rig on the bus gets one last
        disabled command (its own timeout would follow anyway).
        """
        if self.rig is not None:
            for mid, data in self.rig.safe_stop():
                with contextlib.suppress(Exception):  # the bus may be gone; the rig is de-energised either way
                    self.rig_port.send(mid, data, 0.0)
        else:
            with contextlib.suppress(Exception):
                self.host_port.send(*self.host.link.command(0.0, 0.0, enable=False))
        if self.sink is not None:
            self.sink.flush()
        self.host_port.close()
        if self.rig_port is not None:
            self.rig_port.close()


def warmed_rig(make: Callable[[], Any]):
    """A fresh rig from ``make()``, after one tick of a first one (compiles the rig step before time zero)."""
    make().tick(0, [])
    return make()


def _open_ports(spec: BusSpec, in_process: bool, **port) -> tuple[Port, Port | None]:
    """(host port, rig port) on bus ``spec``; the rig's only with a rig in this process (loopback: it listens).

    ``port``: the :class:`~hil.transport.Port` settings of both (read limit, frame age)."""
    if not in_process:
        return Port(open_bus(spec), **port), None
    if spec.interface == "loopback":
        listen = open_bus(spec, role="listen")
        channel = spec.channel
        if channel.startswith("tcp:"):
            channel = f"tcp:127.0.0.1:{listen.address[1]}"
        rig_port = Port(listen, **port)
        host_bus = open_bus(f"loopback:{channel}", role="connect")
    else:
        rig_port = Port(open_bus(spec), **port)
        host_bus = open_bus(spec)
    return Port(host_bus, **port), rig_port


def build_setup(res: Resolved, closed, cfg: LinkConfig, opts: VariantOptions, rig=None, *, sink=None,
                stop: dict | None = None) -> HilSetup:
    """The HIL set-up of ``closed`` (a variant of ``res`` built with ``actuator="rig"``) on link ``cfg``.

    ``rig``: the rig to run in this process, fresh and its step compiled (:func:`warmed_rig`); default: the
    ``opts.rig`` bench of ``res`` (:func:`hil.emulated.emulated_rig`), none for ``"none"``. ``sink``: the
    variant's live recording sink; ``stop``: a dict whose ``"signal"`` names a requested stop (its
    ``"interruptible"`` is cleared before the ports open: from then on a signal is a safe stop of the run).

    Ports: every poll reads at most ``cfg.rx_read_limit_frames_per_cycle`` frames; in real time (not
    lock-step, whose time stamps are not clock times) frames older than ``cfg.max_frame_age_s`` are stale.
    """
    spec = parse_bus_spec(opts.bus)
    in_process = rig is not None or opts.rig in EMULATED_RIGS
    if opts.rig_faults and not in_process:
        raise ParameterError("rig faults act on the emulated rig's frames: use --rig emulated (or foma rig --fault)")
    host = HilHost(closed, cfg)
    HilHost.warm_up(closed, cfg)
    n_cycles = host.n_ticks + 1 if opts.duration_ticks is None else min(host.n_ticks + 1, opts.duration_ticks + 1)
    if in_process and rig is None:
        rig = warmed_rig(lambda: emulated_rig(res, cfg, opts.rig))
    if stop is not None:
        stop["interruptible"] = False
    port = {"read_limit": cfg.rx_read_limit_frames_per_cycle,
            "max_age_s": None if opts.lockstep else cfg.max_frame_age_s}
    host_port, rig_port = _open_ports(spec, in_process, **port)
    dt = cfg.cycle_time_s
    inj = FaultInjector(opts.faults, seed=opts.seed, cycle_time_s=dt) if opts.faults else None
    rig_inj = FaultInjector(opts.rig_faults, seed=opts.seed + 1, cycle_time_s=dt) if opts.rig_faults else None
    return HilSetup(host, host_port, n_cycles, dt, cfg.rx_budget_frames_per_cycle, opts.lockstep, rig=rig,
                    rig_port=rig_port, inj=inj, rig_inj=rig_inj, sink=sink, stop={} if stop is None else stop)


def run_cycles(setup: HilSetup, opts: VariantOptions) -> tuple[TimingReport | None, dict[str, Any] | None]:
    """Run the set-up's cycles until the host is done, then close it (errors too); returns (paced, unpaced).

    Lock-step: :meth:`HilSetup.step` cycle by cycle (neither figure); unpaced: :func:`_run_unpaced`;
    otherwise in real time by :func:`hil.realtime.run_paced`.
    """
    host = setup.host
    try:
        if opts.lockstep:
            k = 0
            while k < setup.n_cycles and not host.done:
                setup.step(k)
                k += 1
            return None, None
        if opts.unpaced:
            rig_half = setup.rig_half if setup.rig is not None else None
            return None, _run_unpaced(setup.host_half, rig_half, setup.n_cycles, lambda: host.done)
        return run_paced(setup.step, setup.cycle_s, setup.n_cycles, should_stop=lambda: host.done,
                         scheduling=opts.scheduling, spin_s=opts.spin_s), None
    finally:
        setup.close()


def _paced_figures(timing: TimingReport, host_compute_ns: np.ndarray, spin_s: float) -> dict[str, Any]:
    """Lateness, overruns and compute [s] of a paced run; the host half's compute over the ticks paced."""
    s = timing.summary()
    out: dict[str, Any] = {
        "ticks_paced": s["ticks"], "lateness_p50_s": s["lateness_p50_s"], "lateness_p99_s": s["lateness_p99_s"],
        "lateness_max_s": s["lateness_max_s"], "overruns": s["overruns"],
        "overrun_fraction": s["overruns"] / max(1, s["ticks"]), "compute_p50_s": s["compute_p50_s"],
        "compute_p99_s": s["compute_p99_s"], "scheduling": s["scheduling"], "spin_s": spin_s}
    host_s = host_compute_ns[:s["ticks"]] * 1e-9
    if host_s.size:
        out.update({"host_compute_p50_s": float(np.percentile(host_s, 50)),
                    "host_compute_p99_s": float(np.percentile(host_s, 99))})
    return out


def timing_block(setup: HilSetup, opts: VariantOptions, timing: TimingReport | None,
                 unpaced: dict[str, Any] | None) -> dict[str, Any]:
    """The variant's ``timing`` entry: link counts and round trip, faults injected, run figures, the rig's side."""
    host, port = setup.host, setup.host_port
    block: dict[str, Any] = {
        "mode": "lockstep (simulated time)" if opts.lockstep else "real time",
        "loop_period_s": setup.cycle_s,
        "cycles": host.last_tick + 1,
        "frames_sent": port.tx_frames,
        "frames_dropped": port.tx_dropped,
        "frames_received": port.rx_frames,
        "rx_overflow": port.overflow,
        "rx_stale": port.stale,
        "rejected": dict(host.link.rejected),
        "round_trip_latency": _percentiles(host.link.latencies()),
    }
    inj, rig_inj = setup.inj, setup.rig_inj
    if inj is not None or rig_inj is not None:
        block["faults_injected"] = {"host_to_rig": dict(inj.counts) if inj is not None else {},
                                    "rig_to_host": dict(rig_inj.counts) if rig_inj is not None else {}}
    if opts.unpaced:
        block["unpaced"] = unpaced
    if timing is not None:
        block.update(_paced_figures(timing, setup.host_compute_ns, opts.spin_s))
    if setup.rig is not None:
        rig, rig_port = setup.rig, setup.rig_port
        block["rig"] = {"rejected": dict(rig.rejected), "link_state": rig.link_state.name,
                        "frames_received": rig_port.rx_frames, "rx_overflow": rig_port.overflow,
                        "rx_stale": rig_port.stale, "frames_dropped": rig_port.tx_dropped,
                        "deenergised": dict(rig.deenergised),
                        "max_command_age_energised_s": rig.max_command_age_energised_s}
    return block


def run_variant(res: Resolved, closed, cfg: LinkConfig, opts: VariantOptions, rig=None, *, sink=None,
                stop: dict | None = None, progress: Steps | None = None) -> tuple[HilHost, dict[str, Any]]:
    """One variant over the link: :func:`build_setup`, :func:`run_cycles`, :func:`timing_block`.

    ``progress``: a bar that names the phase (set-up, cycles) and is not redrawn during the cycles.
    Returns the host (traces, link) and its timing block.
    """
    name = closed.variant.name
    note(progress, f"{name}: compiling")
    setup = build_setup(res, closed, cfg, opts, rig, sink=sink, stop=stop)
    mode = "lock-step" if opts.lockstep else "real time"
    note(progress, f"{name}: {(setup.n_cycles - 1) * setup.cycle_s:g} s {mode}")
    with progress.still() if progress is not None else contextlib.nullcontext():
        timing, unpaced = run_cycles(setup, opts)
    return setup.host, timing_block(setup, opts, timing, unpaced)


def _metrics(tr: np.ndarray, res) -> dict[str, Any]:
    """The metrics of ``foma run``; those of the window after the shot are NaN if the run ended before it."""
    from scenarios.runtime.metrics import compute_metrics, window_start_tick

    shot = float(res.shot_times_s[0])
    lead = res.foma.feedforward.lead_s
    if len(tr) > max(window_start_tick(shot, lead, res.base_step_s), int(round(shot / res.base_step_s))):
        return compute_metrics(tr, shot, lead, res.base_step_s, res.foma_ticks, res.settling_band_rad_s, None)
    m = compute_metrics(tr, 0.0, 0.0, res.base_step_s, res.foma_ticks, res.settling_band_rad_s, None)
    keep = ("peak_correction_rad", "peak_correction_rate_rad_s")
    return {k: (v if k in keep else math.nan) for k, v in m.items()}  # NaN: "n/a" in the table, null in JSON


def yaw_rms_difference(hil: np.ndarray, sil: np.ndarray) -> float:
    """RMS [rad/s] of the HIL-minus-SIL yaw rate over the rows both traces have."""
    n = min(len(hil), len(sil))
    d = hil[:n, COL["yaw_rate_rad_s"]] - sil[:n, COL["yaw_rate_rad_s"]]
    return float(np.sqrt(np.mean(d * d)))


@dataclass(frozen=True)
class VariantOutcome:
    """One variant of ``foma hil`` (:func:`compare_variant`): HIL and SIL results over the rows the HIL run
    has, its timing block and its ``hil.variants`` entry (safety outcome, HIL-vs-SIL figures)."""

    hil: VariantResult
    sil: VariantResult
    timing: dict[str, Any]
    info: dict[str, Any]


def _hil_info(host: HilHost, tr: np.ndarray, sil_tr: np.ndarray) -> dict[str, Any]:
    """Safety outcome and HIL-vs-SIL yaw-rate figures [rad/s] of a HIL run with traces ``tr``."""
    n = len(tr)
    dr = sil_tr[:n, COL["yaw_rate_rad_s"]] - sil_tr[:n, COL["yaw_rate_ref_rad_s"]]
    peak = float(np.abs(dr).max())
    rms = yaw_rms_difference(tr, sil_tr)  # over the rows the HIL run has
    return {"aborted": host.aborted, "abort_reason": host.abort_reason, "safe_state_cycle": host.safe_since,
            "rows_written": n, "armed": host.armed, "yaw_rate_rms_difference_vs_sil_rad_s": rms,
            "sil_peak_yaw_rate_dev_rad_s": peak,
            "yaw_rate_rms_difference_vs_sil_fraction": rms / peak if peak > 0 else None}


def compare_variant(res: Resolved, variant, cache: dict, cfg: LinkConfig, opts: VariantOptions, rig=None, *,
                    sink=None, stop: dict | None = None, progress: Steps | None = None) -> VariantOutcome:
    """``variant`` of ``res`` in SIL and over the link (``opts``, ``rig``, ``sink``, ``stop``: :func:`build_setup`).

    ``cache``: :func:`scenarios.runtime.compose.build_closed_loop`'s, shared between the variants;
    ``progress``: a bar with two steps per variant, the SIL run and the run over the link.
    """
    from scenarios.apps.run import VariantResult
    from scenarios.runtime.compose import build_closed_loop, simulate

    with progress.step(f"{variant.name} SIL") if progress is not None else contextlib.nullcontext():
        note(progress, f"{variant.name}: SIL")
        sil_closed = build_closed_loop(res, variant, cache)
        sil_tr = simulate(sil_closed)
    with progress.step(f"{variant.name} rig") if progress is not None else contextlib.nullcontext():
        closed = build_closed_loop(res, variant, cache, actuator="rig")
        host, block = run_variant(res, closed, cfg, opts, rig, sink=sink, stop=stop, progress=progress)
    tr = host.kept_traces()
    n = len(tr)
    hil = VariantResult(variant.name, _metrics(tr, res), closed.design, tr, float(block["cycles"] * res.base_step_s))
    sil = VariantResult(variant.name, _metrics(sil_tr[:n], res), sil_closed.design, sil_tr[:n], 0.0)
    return VariantOutcome(hil, sil, block, _hil_info(host, tr, sil_tr))


def variant_infos(outcomes: list[VariantOutcome]) -> dict[str, dict[str, Any]]:
    """The ``hil.variants`` entries: each outcome's ``info``, completed in place with the peak yaw-rate
    deviation reductions on the rig and in SIL against ``driver_only`` (for each other variant that did not
    abort, when driver_only ran and its peak is finite)."""
    from scenarios.apps.run import reduction

    key = "peak_yaw_rate_dev_rad_s"
    base = next((o for o in outcomes if o.hil.name == "driver_only"), None)
    for o in outcomes:
        if (base is not None and o.hil.name != "driver_only" and not o.info["aborted"]
                and math.isfinite(base.hil.metrics[key])):
            o.info["yaw_rate_dev_reduction_hil"] = reduction(base.hil.metrics[key], o.hil.metrics[key])
            o.info["yaw_rate_dev_reduction_sil"] = reduction(base.sil.metrics[key], o.sil.metrics[key])
    return {o.hil.name: o.info for o in outcomes}


def hil_variants(res: Resolved) -> list:
    """The variants of ``res`` that go on the rig (those with a SIL actuator); ParameterError if there is none."""
    variants = [v for v in res.variants if v.actuator == "sil"]
    if not variants:
        raise ParameterError(f"{res.scenario.name}: no variant with a sil actuator to put on the rig")
    return variants


@dataclass(frozen=True)
class HilPlan:
    """What :func:`prepare` checked and loaded: scenario, link configuration, the variants for the rig and
    their link options (the scheduling label still the default)."""

    res: Resolved
    cfg: LinkConfig
    variants: list
    link: VariantOptions


def prepare(opts: HilOptions) -> HilPlan:
    """Check the options (ParameterError on bad input, before anything runs) and load scenario and link."""
    from scenarios.runtime.resolve import load_resolved

    if opts.rig not in (*EMULATED_RIGS, "none"):
        raise ParameterError(f"rig: must be one of {', '.join((*EMULATED_RIGS, 'none'))}, got {opts.rig!r}")
    if opts.duration_s is not None and not (math.isfinite(opts.duration_s) and opts.duration_s > 0):
        raise ParameterError(f"duration: must be a positive number of seconds, got {opts.duration_s}")
    if not (math.isfinite(opts.spin_s) and 0.0 <= opts.spin_s <= 1.0):
        raise ParameterError(f"spin: must be between 0 and 1000 ms, got {opts.spin_s * 1e3:g} ms")
    specs = tuple(parse_fault(f, "fault") for f in opts.faults)
    rig_specs = tuple(parse_fault(f, "rig-fault") for f in opts.rig_faults)
    if rig_specs and opts.rig not in EMULATED_RIGS:
        raise ParameterError("rig-fault: acts on the emulated rig's frames, needs --rig emulated "
                             "(or use foma rig --fault)")
    parse_bus_spec(opts.bus)
    cfg, _ = load_link_preset()
    res = load_resolved(opts.scenario)
    variants = hil_variants(res)
    ticks = None if opts.duration_s is None else max(1, round(opts.duration_s / res.base_step_s))
    link = VariantOptions(opts.bus, opts.rig, specs, rig_specs, seed=res.scenario.seed, duration_ticks=ticks,
                          lockstep=opts.lockstep, spin_s=opts.spin_s)
    return HilPlan(res, cfg, variants, link)


@dataclass(frozen=True)
class HilRun:
    """What :func:`run_variants` ran: the plan, the scheduling obtained, each variant's outcome (up to an
    abort), the abort (``"variant: reason"``) and the signal that stopped the run, if any."""

    plan: HilPlan
    scheduling: str
    outcomes: list[VariantOutcome]
    aborted: str | None
    stopped_by: str | None


def _recording(opts: HilOptions, live_recording):
    """The recording stream of the live sinks: ``live_recording`` if given, else with ``live`` a running viewer."""
    if live_recording is not None or not opts.live:
        return live_recording
    import rerun as rr

    rec = rr.RecordingStream("foma_hil")
    rec.connect_grpc()  # a running viewer (never spawned here)
    return rec


class StopRequested(BaseException):
    """SIGINT/SIGTERM outside a variant's cycles (build, compile, SIL run): ends the variant loop at once.

    A BaseException, so that no ``except Exception`` on the way swallows it."""


def _each_variant(plan: HilPlan, link: VariantOptions, rec, stop: dict,
                  progress: Steps | None = None) -> tuple[list[VariantOutcome], str | None]:
    """:func:`compare_variant` of each variant in turn, up to the first that aborts; returns (outcomes, abort).

    A stop request ends the loop: before a variant starts, or at once while one is being built (the
    signal handler raises :class:`StopRequested` while ``stop["interruptible"]``; :func:`build_setup`
    clears it before the ports open, after which the request is the host's safe stop). A link that
    cannot be opened after a completed variant (the rig lost between variants) aborts the run there,
    the completed variants kept.
    """
    res = plan.res
    cache: dict = {}
    outcomes: list[VariantOutcome] = []
    for v in plan.variants:
        stop["interruptible"] = True
        try:
            if stop.get("signal"):
                break
            sink = None
            if rec is not None:
                from scenarios.outputs.recording import LiveSink

                sink = LiveSink(rec, v.name, base_step_s=res.base_step_s,
                                variant_order=[x.name for x in plan.variants])
            outcome = compare_variant(res, v, cache, plan.cfg, link, sink=sink, stop=stop, progress=progress)
        except StopRequested:
            break
        except LinkUnavailable as exc:
            if not outcomes:
                raise  # no rig there at all: the bus SPEC is the problem (exit 2, nothing written)
            return outcomes, f"{v.name}: rig lost before the variant started ({exc})"
        finally:
            stop["interruptible"] = False
        outcomes.append(outcome)
        if outcome.info["aborted"]:
            return outcomes, f"{v.name}: {outcome.info['abort_reason']}"
    return outcomes, None


def run_variants(opts: HilOptions, plan: HilPlan, live_recording=None) -> HilRun:
    """Every variant of the plan, SIGINT/SIGTERM turned into a safe stop and the scheduling asked for tried.

    Signal handlers and scheduling are restored afterwards, errors included. ``live_recording``: see
    :func:`run_hil`. Progress on stderr (:class:`scenarios.apps.progress.Steps`, two phases per variant:
    SIL and rig), not redrawn while the cycles run.
    """
    stop: dict = {"signal": None, "interruptible": False}

    def on_signal(signum, _frame):
        stop["signal"] = signal.Signals(signum).name
        if stop["interruptible"]:
            stop["interruptible"] = False
            raise StopRequested(stop["signal"])

    from scenarios.apps.progress import Steps

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    rec = _recording(opts, live_recording)
    saved_scheduling = current_scheduling()
    scheduling = "lock-step (none)" if opts.lockstep else apply_scheduling(opts.fifo_priority, opts.cpu)
    try:
        with Steps(2 * len(plan.variants), f"foma hil {plan.res.scenario.name}", unit="phase") as progress:
            outcomes, aborted = _each_variant(plan, replace(plan.link, scheduling=scheduling), rec, stop, progress)
    finally:
        restore_scheduling(saved_scheduling)
        for s, handler in previous.items():
            signal.signal(s, handler)
    return HilRun(plan, scheduling, outcomes, aborted, stop["signal"])


def _hil_result(run: HilRun) -> RunResult:
    """The HIL results as a ``foma run`` result, with its limit checks."""
    from scenarios.apps.run import RunResult, limit_checks

    hrun = RunResult(run.plan.res, [o.hil for o in run.outcomes])
    hrun.checks = limit_checks(hrun)
    return hrun


def summarise(opts: HilOptions, run: HilRun) -> dict[str, Any]:
    """The run's ``summary.json``: that of ``foma run`` over the HIL results plus the ``hil`` and ``timing`` blocks."""
    from scenarios.apps.run import summary_dict

    res = run.plan.res
    summary = summary_dict(_hil_result(run))
    bench = describe(bench_setup(res, opts.rig)) if opts.rig in EMULATED_RIGS else None
    summary["hil"] = {"bus": opts.bus, "rig": opts.rig, "bench": bench, "faults": list(opts.faults),
                      "rig_faults": list(opts.rig_faults), "scheduling": run.scheduling,
                      "link": run.plan.cfg.model_dump(mode="json"), "aborted": run.aborted is not None,
                      "abort_reason": run.aborted, "variants": variant_infos(run.outcomes),
                      "stopped_by": run.stopped_by}
    summary["timing"] = {o.hil.name: o.timing for o in run.outcomes}
    return summary


def _bench_line(bench: dict[str, Any]) -> str:
    counts = [bench[k] for k in ("column_encoder_counts_per_rev", "wheel_encoder_counts_per_rev")]
    return (f"  bench: backlash {bench['backlash_rad']:g} rad, link friction {bench['link_coulomb_friction_n']:g} N "
            f"+ {bench['link_static_friction_n']:g} N break-away, encoders column/wheel "
            + "/".join("exact" if c is None else f"{c:g}" for c in counts) + " counts/rev, dead time "
            f"{bench['actuation_dead_time_s'] * 1e3:g} ms, ECU cascade inner P {bench['ecu_inner_gains']['p']:g} "
            f"outer P {bench['ecu_outer_gains']['p']:g}"
            + (" + friction compensation" if bench["friction_compensation"] else ""))


def _comparison_line(name: str, i: dict[str, Any]) -> str:
    frac = i["yaw_rate_rms_difference_vs_sil_fraction"]
    line = (f"  {name:<16} yaw-rate RMS difference {math.degrees(i['yaw_rate_rms_difference_vs_sil_rad_s']):.4f} "
            f"deg/s = " + ("n/a" if frac is None else f"{100 * frac:.2f} %") + " of the SIL peak deviation")
    if "yaw_rate_dev_reduction_hil" in i:
        line += (f"; peak r dev reduction HIL {100 * i['yaw_rate_dev_reduction_hil']:.1f} % / "
                 f"SIL {100 * i['yaw_rate_dev_reduction_sil']:.1f} %")
    return line


def rejected_text(counts: dict[str, int]) -> str:
    """``counts`` (frames refused, by reason) as ``"0"`` or ``"3 (bad CRC 2, wrong sequence 1)"``, zero counts
    left out."""
    total = sum(counts.values())
    if total == 0:
        return "0"
    parts = [f"{REJECTED_LABELS.get(k, k.replace('_', ' '))} {n}" for k, n in counts.items() if n]
    return f"{total} ({', '.join(parts)})"


def _timing_line(name: str, b: dict[str, Any]) -> str:
    lat = b["round_trip_latency"]
    extra = ""
    if "lateness_p99_s" in b:
        extra = (f"lateness p50 {b['lateness_p50_s'] * 1e6:.0f} us p99 {b['lateness_p99_s'] * 1e6:.0f} us "
                 f"max {b['lateness_max_s'] * 1e6:.0f} us, overruns {b['overruns']} "
                 f"({100 * b['overrun_fraction']:.3f} %) [{b['scheduling']}, spin {b['spin_s'] * 1e3:g} ms], ")
        if "host_compute_p99_s" in b:
            extra += (f"host compute p50 {b['host_compute_p50_s'] * 1e6:.0f} us "
                      f"p99 {b['host_compute_p99_s'] * 1e6:.0f} us, ")
    p50 = "n/a" if lat["p50_s"] is None else f"{lat['p50_s'] * 1e3:.3f}"
    p99 = "n/a" if lat["p99_s"] is None else f"{lat['p99_s'] * 1e3:.3f}"
    rig = f", rig rejected {rejected_text(b['rig']['rejected'])}" if "rig" in b else ""
    return (f"  timing {name}: {extra}round trip p50 {p50} ms p99 {p99} ms, frames sent {b['frames_sent']} "
            f"received {b['frames_received']} rejected {rejected_text(b['rejected'])}{rig}")


def overrun_warnings(summary: dict[str, Any]) -> list[str]:
    """One line per variant whose paced cycles overran their deadline more often than
    :data:`OVERRUN_WARNING_FRACTION` (lock-step and unpaced runs have no deadlines)."""
    lines = []
    for name, b in summary["timing"].items():
        if b.get("overrun_fraction", 0.0) > OVERRUN_WARNING_FRACTION:
            lines.append(f"{name}: {b['overruns']} of {b['ticks_paced']} cycles ({100 * b['overrun_fraction']:.1f} %) "
                         f"overran their deadline, more than {100 * OVERRUN_WARNING_FRACTION:g} %: the run did not "
                         f"keep real time (--spin-ms 1 keeps a core; hil/NOTES.md)")
    return lines


def run_duration_s(plan: HilPlan) -> float:
    """The seconds of the scenario each variant runs: the scenario's, or fewer with ``--duration``."""
    res, ticks = plan.res, plan.link.duration_ticks
    return (res.n_ticks if ticks is None else min(ticks, res.n_ticks)) * res.base_step_s


def header_line(opts: HilOptions, plan: HilPlan) -> str:
    """The report's first line: scenario, bus, rig, mode and the duration actually run."""
    res = plan.res
    run_s = run_duration_s(plan)
    span = f"{run_s:g} s of the scenario's {res.duration_s:g} s" if run_s < res.duration_s else f"{run_s:g} s"
    return (f"{res.scenario.name} over {opts.bus} (rig {opts.rig}, {'lock-step' if opts.lockstep else 'real time'}): "
            f"{span} at {res.base_step_s * 1e3:g} ms")


def print_report(opts: HilOptions, run: HilRun, summary: dict[str, Any], stream) -> None:
    """The run's header, bench, comparison table, HIL-vs-SIL lines and timing lines, on ``stream``; the
    overrun warnings (:func:`overrun_warnings`) on stderr."""
    from scenarios.apps.run import format_table

    print(header_line(opts, run.plan), file=stream)
    bench = summary["hil"]["bench"]
    if bench is not None:
        print(_bench_line(bench), file=stream)
    if not run.outcomes:
        print("no variant ran (stopped before the first)", file=stream)
        return
    print(format_table(_hil_result(run)), file=stream)
    print("\nHIL vs SIL (same scenario and controller):", file=stream)
    for name, info in summary["hil"]["variants"].items():
        print(_comparison_line(name, info), file=stream)
    for name, block in summary["timing"].items():
        print(_timing_line(name, block), file=stream)
    for line in overrun_warnings(summary):
        print(f"foma hil: warning: {line}", file=sys.stderr)


def write_extras(opts: HilOptions, run: HilRun, summary: dict[str, Any], target: Path, stream) -> None:
    """After summary and traces in ``target``: the recording (``rrd`` or ``live``) and the report, each announced
    (neither when no variant ran)."""
    if (opts.rrd or opts.live) and run.outcomes:
        from scenarios.outputs.recording import write_recording
        from scenarios.runtime.columns import ALL_COLUMNS

        traces = {o.hil.name: dict(zip(ALL_COLUMNS, o.hil.traces.T, strict=True)) for o in run.outcomes}
        write_recording(traces=traces, summary=summary, out=target / "run.rrd")
        print(f"wrote {target}/run.rrd", file=stream)
    if opts.report and run.outcomes:
        from scenarios.outputs.report import write_report

        print(f"wrote {write_report(target)}", file=stream)
    print(f"wrote {target}/summary.json and {len(run.outcomes)} trace file(s) in {target}/traces", file=stream)


def exit_status(run: HilRun) -> int:
    """0; 128 + the signal after a signal's safe stop; :data:`EXIT_ABORTED` after a safe state (said on stderr)."""
    if run.stopped_by:
        print(f"foma hil: stopped by {run.stopped_by} (safe stop; files written)", file=sys.stderr)
        return 128 + int(signal.Signals[run.stopped_by])
    if run.aborted is not None:
        print(f"foma hil: aborted: {run.aborted} (safe state; traces written up to the fault)", file=sys.stderr)
        return EXIT_ABORTED
    return EXIT_OK


def run_hil(opts: HilOptions, *, live_recording=None, stream=sys.stdout) -> int:
    """``foma hil`` (see the module docstring); returns the exit status.

    ``live_recording``: the recording stream of the live sinks instead of a viewer connection (tests);
    ``stream``: where the report is printed (errors and the exit reason go to stderr).

    From the first variant until the files are written, SIGINT/SIGTERM never kill the program: during
    the variants they are :func:`run_variants`' safe stop; after them (writing) they are noted, the files
    completed, and the exit status is 128 + the signal.
    """
    from scenarios.outputs.files import check_output_location, write_outputs

    plan = prepare(opts)
    out_dir = check_output_location(Path(opts.out) if opts.out else Path("out") / f"{plan.res.scenario.name}_hil")
    late: dict = {"signal": None}

    def note(signum, _frame):
        late["signal"] = signal.Signals(signum).name

    previous = {s: signal.signal(s, note) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        run = run_variants(opts, plan, live_recording)
        summary = summarise(opts, run)
        target = write_outputs(out_dir, summary, {o.hil.name: o.hil.traces for o in run.outcomes},
                               written_by="foma hil")
        print_report(opts, run, summary, stream)
        write_extras(opts, run, summary, target, stream)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if late["signal"] and not run.stopped_by:
        run = replace(run, stopped_by=late["signal"])
    return exit_status(run)
