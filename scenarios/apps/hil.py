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
"""

from __future__ import annotations

import math
import signal
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from hil.config import load_link_preset
from hil.emulated import EMULATED_RIGS, describe, emulated_rig
from hil.emulated import rig_setup as bench_setup
from hil.faults import FaultInjector, parse_fault
from hil.hostloop import HilHost
from hil.realtime import (
    DEFAULT_SPIN_S,
    apply_scheduling,
    current_scheduling,
    gc_paused,
    restore_scheduling,
    run_paced,
)
from hil.transport import Port, open_bus, parse_bus_spec
from scenarios.core.parameters import ParameterError

EXIT_OK = 0
EXIT_ABORTED = 3


def _percentiles(a: np.ndarray) -> dict[str, float | None]:
    if a.size == 0:
        return {"p50_s": None, "p99_s": None, "max_s": None}
    return {"p50_s": float(np.percentile(a, 50)), "p99_s": float(np.percentile(a, 99)), "max_s": float(a.max())}


def _run_unpaced(host_half, rig_half, n_cycles: int, done, between=None) -> dict[str, Any]:
    """Cycles 0..n_cycles-1 back to back on tick time, the garbage collector frozen as in a paced run.

    Per cycle, the host half (poll, :meth:`HilHost.cycle`, send) and the rig half (poll, rig tick,
    send) are timed on the wall clock (``perf_counter_ns``) and in this thread's CPU time
    (``thread_time_ns``: without the time other processes hold the core). Returns ns arrays.
    ``between()``, if given, runs untimed before each cycle (``studies.gap_study``: what a paced loop's
    wait does to the next cycle).
    """
    wall = np.zeros((n_cycles, 2), dtype=np.int64)
    cpu = np.zeros((n_cycles, 2), dtype=np.int64)
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    k = 0
    with gc_paused():
        while k < n_cycles and not done():
            if between is not None:
                between()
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


def run_variant(res, closed, cfg, bus: str, rig_kind: str, faults: list, lockstep: bool,
                stop: dict, seed: int = 0, duration_ticks: int | None = None, sink=None, rig_faults: list = (),
                scheduling: str = "default scheduler", rig_setup=None,
                unpaced: bool = False, spin_s: float = DEFAULT_SPIN_S,
                between=None) -> tuple[HilHost, dict[str, Any]]:
    """One variant over the link; returns the host (traces, link) and its timing block.

    ``unpaced`` (``foma bench``): the cycles back to back on tick time, no clock pacing, each half timed
    (:func:`_run_unpaced`, block ``unpaced``, ``between`` run before each cycle); with ``lockstep`` false
    only. ``spin_s``: the paced loop's spin before each deadline (:func:`hil.realtime.run_paced`).

    ``faults`` act on the host's frames (host->rig), ``rig_faults`` on the emulated rig's (rig->host);
    ``rig_setup`` (a :class:`steering.experiments.ModeSetup`) replaces the emulated bench (studies).
    """
    if unpaced and lockstep:
        raise ValueError("run_variant: unpaced timing needs lockstep=False (lock-step runs are not timed)")
    spec = parse_bus_spec(bus)
    emulated = rig_kind in EMULATED_RIGS
    if rig_faults and not emulated:
        raise ParameterError("rig faults act on the emulated rig's frames: use --rig emulated (or foma rig --fault)")
    host = HilHost(closed, cfg)
    HilHost.warm_up(closed, cfg)
    n_cycles = host.n_ticks + 1 if duration_ticks is None else min(host.n_ticks + 1, duration_ticks + 1)
    rig = None
    rig_port = None
    if emulated:
        rig = emulated_rig(res, cfg, rig_kind, setup=rig_setup)
        rig.tick(0, [])  # compile the rig step before time zero; fresh state below
        rig = emulated_rig(res, cfg, rig_kind, setup=rig_setup)
        if spec.interface == "loopback":
            listen = open_bus(spec, role="listen")
            channel = spec.channel
            if channel.startswith("tcp:"):
                channel = f"tcp:127.0.0.1:{listen.address[1]}"
            rig_port = Port(listen)
            host_bus = open_bus(f"loopback:{channel}", role="connect")
        else:
            rig_port = Port(open_bus(spec))
            host_bus = open_bus(spec)
    else:
        host_bus = open_bus(spec)
    host_port = Port(host_bus)
    inj = FaultInjector(faults, seed=seed, cycle_time_s=cfg.cycle_time_s) if faults else None
    rig_inj = FaultInjector(rig_faults, seed=seed + 1, cycle_time_s=cfg.cycle_time_s) if rig_faults else None
    budget = cfg.rx_budget_frames_per_cycle
    dt = cfg.cycle_time_s
    t0 = [None]
    from scenarios.runtime.loop import TRACE_COLUMNS

    n_trace = len(TRACE_COLUMNS)

    def host_half(k: int, t_link: float | None) -> None:
        if stop.get("signal") and host.stop_requested is None:
            host.stop_requested = f"signal {stop['signal']}"
        out = host.cycle(k, host_port.poll(budget), t_link)
        if sink is not None:
            sink.append(host.traces[k, :n_trace])
        if inj is not None:
            out = inj.process(k * dt, out)
        for mid, data in out:
            host_port.send(mid, data, k * dt)

    def rig_half(k: int, t_link: float | None) -> None:
        if lockstep:
            rig_port.sync(host_port.tx_frames)
        rig_out = rig.tick(k, rig_port.poll(budget), t_link)
        if rig_inj is not None:
            rig_out = rig_inj.process(k * dt, rig_out)
        for mid, data in rig_out:
            rig_port.send(mid, data, k * dt)
        if lockstep:
            host_port.sync(rig_port.tx_frames)

    host_compute_ns = np.zeros(n_cycles)  # paced: the host half of each cycle (the rest is the emulated rig)

    def step(k: int) -> None:
        if lockstep:
            t_link = None
        else:
            now = time.perf_counter()
            if t0[0] is None:
                t0[0] = now
            t_link = now - t0[0]
        start = time.perf_counter_ns()
        host_half(k, t_link)
        host_compute_ns[k] = time.perf_counter_ns() - start
        if rig is not None:
            rig_half(k, t_link)

    try:
        if lockstep:
            k = 0
            while k < n_cycles and not host.done:
                step(k)
                k += 1
            timing = None
        elif unpaced:
            timing = None
            unpaced_block = _run_unpaced(host_half, rig_half if rig is not None else None, n_cycles,
                                         lambda: host.done, between)
        else:
            timing = run_paced(step, dt, n_cycles, should_stop=lambda: host.done, scheduling=scheduling,
                               spin_s=spin_s)
    finally:
        if rig is not None:
            for mid, data in rig.safe_stop():
                try:
                    rig_port.send(mid, data, 0.0)
                except Exception:  # the bus may be gone; the rig is de-energised either way
                    pass
        else:
            try:  # a rig on the bus: one last disabled command (its own timeout would follow anyway)
                host_port.send(*host.link.command(0.0, 0.0, enable=False))
            except Exception:
                pass
        if sink is not None:
            sink.flush()
        host_port.close()
        if rig_port is not None:
            rig_port.close()
    block: dict[str, Any] = {
        "mode": "lockstep (simulated time)" if lockstep else "real time",
        "loop_period_s": dt,
        "cycles": host.last_tick + 1,
        "frames_sent": host_port.tx_frames,
        "frames_received": host_port.rx_frames,
        "rx_overflow": host_port.overflow,
        "rejected": dict(host.link.rejected),
        "round_trip_latency": _percentiles(host.link.latencies()),
    }
    if inj is not None or rig_inj is not None:
        block["faults_injected"] = {"host_to_rig": dict(inj.counts) if inj is not None else {},
                                    "rig_to_host": dict(rig_inj.counts) if rig_inj is not None else {}}
    if unpaced:
        block["unpaced"] = unpaced_block
    if timing is not None:
        s = timing.summary()
        block.update({"ticks_paced": s["ticks"], "lateness_p50_s": s["lateness_p50_s"],
                      "lateness_p99_s": s["lateness_p99_s"], "lateness_max_s": s["lateness_max_s"],
                      "overruns": s["overruns"], "overrun_fraction": s["overruns"] / max(1, s["ticks"]),
                      "compute_p50_s": s["compute_p50_s"], "compute_p99_s": s["compute_p99_s"],
                      "scheduling": s["scheduling"], "spin_s": spin_s})
        host_s = host_compute_ns[:s["ticks"]] * 1e-9
        if host_s.size:
            block.update({"host_compute_p50_s": float(np.percentile(host_s, 50)),
                          "host_compute_p99_s": float(np.percentile(host_s, 99))})
    if rig is not None:
        block["rig"] = {"rejected": dict(rig.rejected), "link_state": rig.link_state.name,
                        "frames_received": rig_port.rx_frames, "rx_overflow": rig_port.overflow}
    return host, block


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
    from scenarios.runtime.loop import COL

    n = min(len(hil), len(sil))
    d = hil[:n, COL["yaw_rate_rad_s"]] - sil[:n, COL["yaw_rate_rad_s"]]
    return float(np.sqrt(np.mean(d * d)))


def run_hil(scenario: str, bus: str, rig: str = "emulated", out: str | None = None, duration_s: float | None = None,
            faults: list[str] = (), live: bool = False, lockstep: bool = False, rrd: bool = True,
            report: bool = False, rig_faults: list[str] = (), fifo_priority: int | None = None,
            cpu: int | None = None, live_recording=None, rig_setup=None, stream=sys.stdout,
            spin_s: float = DEFAULT_SPIN_S) -> int:
    """``foma hil`` (see the module docstring); returns the exit status.

    ``rig_setup`` replaces the emulated bench's plant, cascade and sensors (:mod:`studies.rig_study`).
    """
    from scenarios.runtime.compose import build_closed_loop, simulate
    from scenarios.outputs.files import write_outputs
    from scenarios.apps.run import RunResult, VariantResult, acceptance, format_table, limit_checks, reduction, summary_dict
    from scenarios.runtime.resolve import load_resolved

    if rig not in (*EMULATED_RIGS, "none"):
        raise ParameterError(f"rig: must be one of {', '.join((*EMULATED_RIGS, 'none'))}, got {rig!r}")
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
        raise ParameterError(f"duration: must be a positive number of seconds, got {duration_s}")
    if not (math.isfinite(spin_s) and 0.0 <= spin_s <= 1.0):
        raise ParameterError(f"spin: must be between 0 and 1000 ms, got {spin_s * 1e3:g} ms")
    specs = [parse_fault(f) for f in faults]
    rig_specs = [parse_fault(f) for f in rig_faults]
    if rig_specs and rig not in EMULATED_RIGS:
        raise ParameterError("rig-fault: acts on the emulated rig's frames, needs --rig emulated (or use foma rig --fault)")
    if rig_setup is not None and rig not in EMULATED_RIGS:
        raise ParameterError("rig_setup: replaces an emulated bench, needs rig emulated")
    parse_bus_spec(bus)
    cfg, _ = load_link_preset()
    res = load_resolved(scenario)
    variants = [v for v in res.variants if v.actuator == "sil"]
    if not variants:
        raise ParameterError(f"{res.scenario.name}: no variant with a sil actuator to put on the rig")
    dur_ticks = None if duration_s is None else max(1, round(duration_s / res.base_step_s))
    cache: dict = {}
    stop: dict = {"signal": None}

    def on_signal(signum, _frame):
        stop["signal"] = signal.Signals(signum).name

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    from scenarios.runtime.loop import COL, N_COLUMNS

    hil_results, sil_results, timing, hil_info = [], [], {}, {}
    aborted = None
    rec = live_recording  # tests: a recording stream saving to a file
    if live and rec is None:
        import rerun as rr

        rec = rr.RecordingStream("foma_hil")
        rec.connect_grpc()  # a running viewer (never spawned here)
    saved_scheduling = current_scheduling()
    scheduling = "lock-step (none)" if lockstep else apply_scheduling(fifo_priority, cpu)
    try:
        for v in variants:
            sink = None
            if rec is not None:
                from scenarios.outputs.recording import LiveSink

                sink = LiveSink(rec, v.name, base_step_s=res.base_step_s, variant_order=[x.name for x in variants])
            sil_closed = build_closed_loop(res, v, cache)
            sil_tr = simulate(sil_closed)
            closed = build_closed_loop(res, v, cache, actuator="rig")
            host, block = run_variant(res, closed, cfg, bus, rig, specs, lockstep, stop, seed=res.scenario.seed,
                                      duration_ticks=dur_ticks, sink=sink, rig_faults=rig_specs, scheduling=scheduling,
                                      rig_setup=rig_setup, spin_s=spin_s)
            tr = host.kept_traces()
            n = len(tr)
            m = _metrics(tr, res)
            ms = _metrics(sil_tr[:n], res)
            dr = sil_tr[:n, COL["yaw_rate_rad_s"]] - sil_tr[:n, COL["yaw_rate_ref_rad_s"]]
            peak = float(np.abs(dr).max())
            rms = yaw_rms_difference(tr, sil_tr)  # over the rows the HIL run has
            hil_results.append(VariantResult(v.name, m, closed.design, tr, float(block["cycles"] * res.base_step_s)))
            sil_results.append(VariantResult(v.name, ms, sil_closed.design, sil_tr[:n], 0.0))
            timing[v.name] = block
            hil_info[v.name] = {"aborted": host.aborted, "abort_reason": host.abort_reason,
                                "safe_state_cycle": host.safe_since, "rows_written": n, "armed": host.armed,
                                "yaw_rate_rms_difference_vs_sil_rad_s": rms,
                                "sil_peak_yaw_rate_dev_rad_s": peak,
                                "yaw_rate_rms_difference_vs_sil_fraction": rms / peak if peak > 0 else None}
            if host.aborted:
                aborted = f"{v.name}: {host.abort_reason}"
                break
    finally:
        restore_scheduling(saved_scheduling)
        for s, handler in previous.items():
            signal.signal(s, handler)
    hrun = RunResult(res, hil_results)
    hrun.checks = limit_checks(hrun)
    srun = RunResult(res, sil_results)
    base_h, base_s = hrun.by_name().get("driver_only"), srun.by_name().get("driver_only")
    for v in hil_results:
        if (base_h is not None and v.name != "driver_only" and not hil_info[v.name]["aborted"]
                and math.isfinite(base_h.metrics["peak_yaw_rate_dev_rad_s"])):
            key = "peak_yaw_rate_dev_rad_s"
            imp_h = reduction(base_h.metrics[key], v.metrics[key])
            imp_s = reduction(base_s.metrics[key], srun.by_name()[v.name].metrics[key])
            hil_info[v.name]["yaw_rate_dev_reduction_hil"] = imp_h
            hil_info[v.name]["yaw_rate_dev_reduction_sil"] = imp_s
    summary = summary_dict(hrun)
    summary["acceptance"] = acceptance(hrun)
    bench = None
    if rig in EMULATED_RIGS:
        bench = describe(rig_setup if rig_setup is not None else bench_setup(res, rig))
    summary["hil"] = {"bus": bus, "rig": rig, "bench": bench, "faults": list(faults), "rig_faults": list(rig_faults),
                      "scheduling": scheduling, "link": cfg.model_dump(mode="json"),
                      "aborted": aborted is not None, "abort_reason": aborted, "variants": hil_info,
                      "stopped_by": stop["signal"]}
    summary["timing"] = timing
    out_dir = Path(out) if out else Path("out") / f"{res.scenario.name}_hil"
    target = write_outputs(out_dir, summary, {v.name: v.traces for v in hil_results})
    sc = res.scenario
    print(f"{sc.name} over {bus} (rig {rig}, {'lock-step' if lockstep else 'real time'}): "
          f"{res.duration_s:g} s at {res.base_step_s * 1e3:g} ms", file=stream)
    if bench is not None:
        counts = [bench[k] for k in ("column_encoder_counts_per_rev", "wheel_encoder_counts_per_rev")]
        print(f"  bench: backlash {bench['backlash_rad']:g} rad, link friction {bench['link_coulomb_friction_n']:g} N "
              f"+ {bench['link_static_friction_n']:g} N break-away, encoders column/wheel "
              + "/".join("exact" if c is None else f"{c:g}" for c in counts) + " counts/rev, dead time "
              f"{bench['actuation_dead_time_s'] * 1e3:g} ms, ECU cascade inner P {bench['ecu_inner_gains']['p']:g} outer P "
              f"{bench['ecu_outer_gains']['p']:g}"
              + (" + friction compensation" if bench["friction_compensation"] else ""), file=stream)
    print(format_table(hrun), file=stream)
    print("\nHIL vs SIL (same scenario and controller):", file=stream)
    for v in hil_results:
        i = hil_info[v.name]
        frac = i["yaw_rate_rms_difference_vs_sil_fraction"]
        line = (f"  {v.name:<16} yaw-rate RMS difference {math.degrees(i['yaw_rate_rms_difference_vs_sil_rad_s']):.4f} "
                f"deg/s = " + ("n/a" if frac is None else f"{100 * frac:.2f} %") + " of the SIL peak deviation")
        if "yaw_rate_dev_reduction_hil" in i:
            line += (f"; peak r dev reduction HIL {100 * i['yaw_rate_dev_reduction_hil']:.1f} % / "
                     f"SIL {100 * i['yaw_rate_dev_reduction_sil']:.1f} %")
        print(line, file=stream)
    for name, b in timing.items():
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
        print(f"  timing {name}: {extra}round trip p50 {p50} ms p99 {p99} ms, frames sent {b['frames_sent']} "
              f"received {b['frames_received']} rejected {b['rejected']}", file=stream)
    if rrd or live:
        from scenarios.runtime.loop import ALL_COLUMNS
        from scenarios.outputs.recording import write_recording

        traces = {v.name: dict(zip(ALL_COLUMNS, v.traces.T, strict=True)) for v in hil_results}
        write_recording(traces=traces, summary=summary, out=target / "run.rrd")
        print(f"wrote {target}/run.rrd", file=stream)
    if report:
        from scenarios.outputs.report import write_report

        print(f"wrote {write_report(target)}", file=stream)
    print(f"wrote {target}/summary.json and {len(hil_results)} trace file(s) in {target}/traces", file=stream)
    del N_COLUMNS
    if stop["signal"]:
        print(f"foma hil: stopped by {stop['signal']} (safe stop; files written)", file=sys.stderr)
        return 128 + int(signal.Signals[stop["signal"]])
    if aborted is not None:
        print(f"foma hil: aborted: {aborted} (safe state; traces written up to the fault)", file=sys.stderr)
        return EXIT_ABORTED
    return EXIT_OK
