"""foma hil host: HIL vs SIL on the emulated rig, every fault to the host's safe state, two transports.

Lock-step simulated time (no clock, no sleeps): the host's cycle, then the rig's tick, with
``Port.sync`` so that socket delivery is deterministic. Sockets only in the test's tmp dir.
"""

import json
import math

import numpy as np
import pytest

from hil.config import load_link_preset
from hil.faults import FaultSpec
from scenarios.apps.cli import main
from scenarios.apps.hil import VariantOptions, run_variant
from scenarios.core.parameters import ParameterError
from scenarios.runtime.columns import COL
from scenarios.runtime.compose import build_closed_loop
from scenarios.runtime.resolve import load_resolved

CFG, _ = load_link_preset()
RX = CFG.rig_receiver
DT = CFG.cycle_time_s
DEMO = "hil_broadside_demo"


@pytest.fixture(scope="module")
def demo():
    res = load_resolved(DEMO)
    cache = {}
    ff = next(v for v in res.variants if v.name == "foma_ff")
    return res, build_closed_loop(res, ff, cache, actuator="rig")


# (--rig, bound on the RMS difference as a fraction of the SIL peak deviation, on the improvement in pp).
# emulated: the bounds (measured 3.4 / 5.2 % and 4.4 pp, hil/NOTES.md); emulated-ideal: the link
# alone (one cycle of transport latency, measured 0.65 / 0.38 % and 0.4 pp), so a tenth of the bounds.
BENCHES = {"emulated": (0.10, 0.10), "emulated-ideal": (0.01, 0.01)}


@pytest.mark.parametrize("rig", sorted(BENCHES))
def test_demo_hil_matches_sil_and_keeps_the_foma_improvement(tmp_path, rig):
    """HIL acceptance on the emulated rig (lock-step, the whole 6 s demo)."""
    rms_bound, pp_bound = BENCHES[rig]
    out = tmp_path / "run"
    assert main(["hil", DEMO, "--bus", f"virtual:hil-accept-{rig}", "--rig", rig, "--lockstep", "--out", str(out),
                 "--no-rrd"]) == 0
    s = json.loads((out / "summary.json").read_text())
    v = s["hil"]["variants"]
    for name in ("driver_only", "foma_ff"):
        assert v[name]["yaw_rate_rms_difference_vs_sil_fraction"] < rms_bound, name
        assert not v[name]["aborted"]
    assert abs(v["foma_ff"]["yaw_rate_dev_reduction_hil"] - v["foma_ff"]["yaw_rate_dev_reduction_sil"]) < pp_bound
    assert v["foma_ff"]["yaw_rate_dev_reduction_hil"] > 0.2
    bench = s["hil"]["bench"]
    assert (bench["actuation_dead_time_s"] > 0.0) == (rig == "emulated")
    t = s["timing"]["foma_ff"]
    assert t["frames_sent"] == 6001 and sum(t["rejected"].values()) == 0
    # lock-step: feedback of rig tick k is read in host cycle k+1, so the round trip is one cycle
    lat = t["round_trip_latency"]
    assert lat["p50_s"] == pytest.approx(DT) and lat["p99_s"] == pytest.approx(DT)
    header = (out / "traces" / "foma_ff.csv").read_text().splitlines()[0]
    assert header.startswith("time_s,") and len((out / "traces" / "foma_ff.csv").read_text().splitlines()) == 6002


def test_default_emulated_rig_is_the_scenario_loop_on_the_imperfect_plant():
    """--rig emulated: the scenario's cascade gains and plant plus every rig imperfection; ideal: none."""
    from hil.emulated import rig_setup

    res = load_resolved(DEMO)
    imperfect, ideal = rig_setup(res, "emulated"), rig_setup(res, "emulated-ideal")
    for setup in (imperfect, ideal):
        assert (setup.control.inner, setup.control.outer) == (res.cascade.inner, res.cascade.outer)
        assert setup.plant.wheel_damping_nm_s_per_rad == res.plant.wheel_damping_nm_s_per_rad  # the scenario's damper
    p = imperfect.plant
    assert p.backlash_rad > 0.0 and p.link_coulomb_friction_n > 0.0 and p.link_static_friction_n > 0.0
    assert imperfect.sensors.column_counts_per_rev > 0 and imperfect.sensors.wheel_counts_per_rev > 0
    assert imperfect.sensors.dead_ticks >= 1 and imperfect.compensate
    assert ideal.plant == res.plant and tuple(ideal.sensors) == (0.0, 0.0, 0) and not ideal.compensate
    with pytest.raises(ParameterError):
        rig_setup(res, "paper")


FAULT_AT_S = 0.3
# the rig detects (contract suite), reports in its feedback, the host reads it one cycle later
FAULTS = {
    "corrupt_crc": (FaultSpec(kind="corrupt_crc", start_s=FAULT_AT_S), RX.fault_after_bad_frames + 2),
    "freeze_counter": (FaultSpec(kind="freeze_counter", start_s=FAULT_AT_S, counter=0), RX.fault_after_bad_frames + 3),
    "silence": (FaultSpec(kind="silence", start_s=FAULT_AT_S), RX.timeout_cycles + 2),
    "drop_all": (FaultSpec(kind="drop", start_s=FAULT_AT_S, fraction=1.0), RX.timeout_cycles + 2),
    "delay": (FaultSpec(kind="delay", start_s=FAULT_AT_S, cycles=RX.timeout_cycles + 3), RX.timeout_cycles + 2),
    "reorder": (FaultSpec(kind="reorder", start_s=FAULT_AT_S), RX.fault_after_bad_frames + 3),
    "out_of_range": (FaultSpec(kind="out_of_range", start_s=FAULT_AT_S, value_rad=1.0), 2),
    "nan": (FaultSpec(kind="nan", start_s=FAULT_AT_S), 2),
    "flood": (FaultSpec(kind="flood", start_s=FAULT_AT_S, frames_per_cycle=100), RX.timeout_cycles + 2),
}


@pytest.mark.parametrize("name", sorted(FAULTS))
def test_each_fault_reaches_the_host_safe_state_within_the_configured_cycles(demo, name):
    res, closed = demo
    spec, within = FAULTS[name]
    n = round((FAULT_AT_S + 0.3) / DT)
    opts = VariantOptions(f"virtual:fault-{name}", "emulated", (spec,), seed=1, duration_ticks=n, lockstep=True)
    host, block = run_variant(res, closed, CFG, opts)
    k0 = round(FAULT_AT_S / DT)
    assert host.aborted and host.abort_reason, name
    assert k0 <= host.safe_since <= k0 + within, (name, host.safe_since - k0, host.abort_reason)
    tr = host.kept_traces()
    # every row up to the end of the ramp-out is complete; the correction ramps to zero
    assert len(tr) == host.safe_since + host.ramp_ticks + 1
    assert np.all(np.isfinite(tr[:, COL["yaw_rate_rad_s"]])) and np.all(np.isfinite(tr[:, COL["wheel_angle_rad"]]))
    assert tr[-1, COL["foma_correction_rad"]] == 0.0
    assert block["cycles"] == len(tr)


def test_feedback_silence_times_out_on_the_host(demo, monkeypatch):
    """Faults on the rig's side: no feedback -> host timeout within its configured cycles."""
    import scenarios.apps.hil as C

    res, closed = demo
    real = C.emulated_rig

    class SilentAfter:
        def __init__(self, rig, k_stop):
            self.rig, self.k_stop = rig, k_stop

        def tick(self, k, frames, t=None):
            out = self.rig.tick(k, frames, t)
            return out if k < self.k_stop else []

        def __getattr__(self, name):
            return getattr(self.rig, name)

    k0 = round(FAULT_AT_S / DT)
    monkeypatch.setattr(C, "emulated_rig", lambda *a, **kw: SilentAfter(real(*a, **kw), k0))
    # lock-step needs a frame count to sync on; a silent rig sends none, so run paced on a fake clock
    from hil.realtime import SimulatedClock

    clock = SimulatedClock()
    real_paced = C.run_paced
    monkeypatch.setattr(C, "run_paced", lambda step, dt, n, should_stop, **kw: real_paced(
        step, dt, n, clock_ns=clock.clock_ns, sleep=clock.sleep, should_stop=should_stop, **kw))
    monkeypatch.setattr(C.time, "perf_counter", lambda: clock.now_ns * 1e-9)
    host, _ = run_variant(res, closed, CFG, VariantOptions("virtual:fb-silence", duration_ticks=k0 + 100))
    assert host.aborted and "timeout" in host.abort_reason
    assert host.safe_since - k0 <= CFG.host_receiver.timeout_cycles + 1


def test_loopback_transport_gives_the_same_run_as_virtual(demo, tmp_path):
    res, closed = demo
    n = 800
    spec = FaultSpec(kind="silence", start_s=0.6)
    a, b, c = (run_variant(res, closed, CFG, VariantOptions(bus, faults=(spec,), duration_ticks=n, lockstep=True))[0]
               for bus in ("virtual:same", f"loopback:unix:{tmp_path / 'rig.sock'}", "loopback:tcp:127.0.0.1:0"))
    np.testing.assert_array_equal(a.kept_traces(), b.kept_traces())
    np.testing.assert_array_equal(a.kept_traces(), c.kept_traces())
    assert a.abort_reason == b.abort_reason == c.abort_reason and a.safe_since == b.safe_since


def test_cli_fault_exits_3_with_the_traces_up_to_the_fault(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["hil", DEMO, "--bus", "virtual:cli-fault", "--lockstep", "--duration", "0.5", "--fault", "nan@0.2",
               "--out", str(out), "--no-rrd"])
    assert rc == 3
    s = json.loads((out / "summary.json").read_text())
    assert s["hil"]["aborted"] and "range" in s["hil"]["abort_reason"]
    rows = (out / "traces" / "driver_only.csv").read_text().splitlines()
    k = s["hil"]["variants"]["driver_only"]["safe_state_cycle"]
    assert 200 <= k <= 202 and len(rows) == 1 + s["hil"]["variants"]["driver_only"]["rows_written"]
    assert "aborted" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["--bus", "nosuch:x"], ["--bus", "virtual:x", "--fault", "bogus"], ["--bus", "virtual:x", "--duration", "-1"],
    ["--bus", "udp_multicast:239.0.0.1"],
])
def test_bad_input_is_one_line_and_exit_2(argv, capsys, tmp_path):
    assert main(["hil", DEMO, *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("foma hil: error:")
    assert not (tmp_path / "o").exists()


def test_real_time_smoke(tmp_path):
    """One short paced run (0.3 s): the timing block is there; figures are reported, not asserted."""
    out = tmp_path / "rt"
    assert main(["hil", DEMO, "--bus", "virtual:rt", "--duration", "0.3", "--out", str(out), "--no-rrd"]) == 0
    t = json.loads((out / "summary.json").read_text())["timing"]["driver_only"]
    assert t["loop_period_s"] == DT and t["ticks_paced"] == 301 and t["overruns"] >= 0
    assert math.isfinite(t["lateness_p99_s"]) and t["round_trip_latency"]["p50_s"] > 0
    # the host's half is timed inside each cycle's compute (which adds the emulated rig's half): never more
    assert 0 < t["host_compute_p50_s"] <= t["compute_p50_s"] and 0 < t["host_compute_p99_s"] <= t["compute_p99_s"]


HX = CFG.host_receiver
# faults on the rig's frames (feedback and status): the host's own receiver catches them
RIG_FAULTS = {
    "corrupt_crc": (FaultSpec(kind="corrupt_crc", start_s=FAULT_AT_S), HX.fault_after_bad_frames + 1),
    "freeze_counter": (FaultSpec(kind="freeze_counter", start_s=FAULT_AT_S, counter=0), HX.fault_after_bad_frames + 2),
    "silence": (FaultSpec(kind="silence", start_s=FAULT_AT_S), HX.timeout_cycles + 1),
    "delay": (FaultSpec(kind="delay", start_s=FAULT_AT_S, cycles=50), HX.timeout_cycles + 1),
}


@pytest.mark.parametrize("name", sorted(RIG_FAULTS))
def test_each_rig_side_fault_reaches_the_host_safe_state(demo, name):
    res, closed = demo
    spec, within = RIG_FAULTS[name]
    n = round((FAULT_AT_S + 0.3) / DT)
    opts = VariantOptions(f"virtual:rigfault-{name}", rig_faults=(spec,), seed=1, duration_ticks=n, lockstep=True)
    host, block = run_variant(res, closed, CFG, opts)
    k0 = round(FAULT_AT_S / DT)
    assert host.aborted and k0 <= host.safe_since <= k0 + within, (name, host.safe_since - k0, host.abort_reason)
    assert "feedback" in host.abort_reason
    assert len(host.kept_traces()) == host.safe_since + host.ramp_ticks + 1
    assert sum(block["faults_injected"]["rig_to_host"].values()) > 0 and not block["faults_injected"]["host_to_rig"]


def test_cli_rig_fault_exits_3_and_needs_the_emulated_rig(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["hil", DEMO, "--bus", "virtual:cli-rigfault", "--lockstep", "--duration", "0.5",
               "--rig-fault", "silence@0.2", "--out", str(out), "--no-rrd"])
    assert rc == 3
    s = json.loads((out / "summary.json").read_text())
    assert "feedback timeout" in s["hil"]["abort_reason"] and s["hil"]["rig_faults"] == ["silence@0.2"]
    capsys.readouterr()
    assert main(["hil", DEMO, "--bus", "virtual:x", "--rig", "none", "--rig-fault", "silence",
                 "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.strip().startswith("foma hil: error:")


def test_fifo_and_cpu_refusals_are_reported_not_raised(tmp_path):
    """Out-of-range requests are refused by the kernel on any machine: reported in the summary."""
    import os

    before = os.sched_getaffinity(0), os.sched_getscheduler(0)
    out = tmp_path / "rt"
    assert main(["hil", DEMO, "--bus", "virtual:sched", "--duration", "0.05", "--fifo", "100", "--cpu", "4096",
                 "--out", str(out), "--no-rrd"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert "affinity refused" in s["hil"]["scheduling"] and "SCHED_FIFO refused" in s["hil"]["scheduling"]
    assert s["timing"]["driver_only"]["scheduling"] == s["hil"]["scheduling"]
    assert (os.sched_getaffinity(0), os.sched_getscheduler(0)) == before  # restored after the run


def test_live_sink_run_saved_to_a_file(tmp_path):
    """``--live`` path with the recording stream saving to a file instead of a viewer."""
    from rerun.chunk import RrdReader

    from scenarios.apps.hil import HilOptions, run_hil
    from scenarios.outputs.recording import new_recording, variant_root

    rec = new_recording()
    rec.save(tmp_path / "live.rrd")
    opts = HilOptions(DEMO, "virtual:live", duration_s=0.35, live=True, lockstep=True, out=str(tmp_path / "run"),
                      rrd=False)
    rc = run_hil(opts, live_recording=rec)
    rec.flush()
    rec.disconnect()
    assert rc == 0
    entities = {c.entity_path for c in RrdReader(tmp_path / "live.rrd").stream() if not c.is_static}
    for name in ("driver_only", "foma_ff"):
        assert any(e.startswith(variant_root(name)) for e in entities), (name, sorted(entities)[:5])
    assert (tmp_path / "run" / "run.rrd").is_file()  # --live also writes the whole-run recording
