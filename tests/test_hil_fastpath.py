"""The HIL per-cycle fast paths change cost, not behaviour.

- :func:`hil.fastcall.bind_trailing`: ``loop_tick`` and ``rig_step`` on their compiled entry points
  write bit-identical traces and state to the dispatcher calls;
- :class:`hil.transport.FastVirtualBus`: delivers what python-can's ``VirtualBus`` delivers (same
  fields, a copy per receiver, the sender's message untouched), and both classes share channels;
  a :class:`~hil.transport.Port` on it sends and polls the same frames as on python-can's bus;
- the unpaced timing mode of ``run_variant`` (``foma bench``) runs the cycles and arms the rig;
- ``foma hil --spin-ms`` reaches the paced loop; bad values are refused (exit 2).
"""

from __future__ import annotations

import can
import numpy as np
import pytest
from can.interfaces.virtual import VirtualBus

from hil.config import load_link_preset
from hil.fastcall import bind_trailing
from hil.rig_step import new_rig_step_state, rig_step
from hil.transport import FastVirtualBus, open_bus
from scenarios.apps.hil import VariantOptions, run_variant
from scenarios.runtime import loop as L
from scenarios.runtime.columns import N_COLUMNS
from scenarios.runtime.compose import build_closed_loop
from scenarios.runtime.resolve import load_resolved

CFG, _ = load_link_preset()


@pytest.fixture(scope="module")
def demo():
    res = load_resolved("hil_broadside_demo")
    ff = next(v for v in res.variants if v.name == "foma_ff")
    return res, build_closed_loop(res, ff, {}, actuator="rig")


def _rig_ws(closed):
    loop = closed.loop
    ws = L.loop_workspace(loop)
    L.loop_start(loop, ws)
    return ws, np.full((loop.n_ticks + 1, N_COLUMNS), np.nan)


def test_bound_loop_tick_is_bit_identical_to_the_dispatcher(demo):
    _, closed = demo
    loop = closed.loop
    ws_a, tr_a = _rig_ws(closed)
    ws_b, tr_b = _rig_ws(closed)
    bound = bind_trailing(L.loop_tick, (0,), loop, ws_b, tr_b)
    for k in range(2300):  # through the shot at 2 s
        wheel = 1e-3 * np.sin(1e-2 * k)
        ws_a.io[L.IO_WHEEL_IN] = ws_b.io[L.IO_WHEEL_IN] = wheel
        L.loop_tick(k, loop, ws_a, tr_a)
        bound(k)
    assert np.array_equal(tr_a[:2300], tr_b[:2300], equal_nan=True)
    for a, b in zip(_arrays(ws_a), _arrays(ws_b), strict=True):
        assert np.array_equal(a, b, equal_nan=True)


def _arrays(record):
    """Every array of a (nested) named record of arrays, in field order."""
    for field in record:
        if isinstance(field, tuple):
            yield from _arrays(field)
        else:
            yield field


def test_bound_rig_step_is_bit_identical_to_the_dispatcher():
    from steering.experiments import mode_setup

    setup = mode_setup(CFG.rig_mode)
    states = [new_rig_step_state(setup.plant.numeric(), setup.control.numeric(setup.plant, compensate=setup.compensate),
                                 setup.sensors, angle_limit_rad=0.7, rate_limit_rad_per_s=1.0, n_substeps=4)
              for _ in range(2)]
    a, b = states
    bound = bind_trailing(rig_step, (0, 0.0, False), b)
    for k in range(600):
        cmd, on = 0.05 * np.sin(0.01 * k), 20 <= k < 400 or k >= 450
        rig_step(k, cmd, on, a)
        bound(k, float(cmd), on)
        assert np.array_equal(a.out, b.out)
    assert np.array_equal(a.actuator.x, b.actuator.x)


def _fields(m: can.Message) -> tuple:
    return (m.arbitration_id, bytes(m.data), m.dlc, m.is_extended_id, m.is_remote_frame, m.is_error_frame, m.is_fd,
            m.is_rx, m.channel, m.bitrate_switch, m.error_state_indicator)


def test_fast_virtual_bus_delivers_what_python_can_delivers():
    ref_tx, ref_rx = VirtualBus("fastpath-ref"), VirtualBus("fastpath-ref")
    fast_tx, fast_rx = open_bus("virtual:fastpath-fast"), open_bus("virtual:fastpath-fast")
    plain_peer = VirtualBus("fastpath-fast")  # a plain python-can bus on the same channel
    assert isinstance(fast_tx, FastVirtualBus)
    try:
        frames = [can.Message(arbitration_id=0x180, data=bytes(range(8)), is_extended_id=False, timestamp=1.5),
                  can.Message(arbitration_id=0x1ABCDE, data=b"\x01\x02", is_extended_id=True),
                  can.Message(arbitration_id=0x100, is_remote_frame=True, dlc=8, is_extended_id=False)]
        for msg in frames:
            before = _fields(msg)
            ref_tx.send(msg)
            fast_tx.send(msg)
            assert _fields(msg) == before
            got_ref, got_fast, got_plain = ref_rx.recv(0.0), fast_rx.recv(0.0), plain_peer.recv(0.0)
            assert _fields(got_fast)[:-3] == _fields(got_ref)[:-3] == _fields(got_plain)[:-3]
            assert got_fast.channel == "fastpath-fast" and got_fast.is_rx
            assert got_fast is not got_plain and got_fast.data is not msg.data
        plain_peer.send(frames[0])
        assert _fields(fast_rx.recv(0.0))[0:2] == (0x180, bytes(range(8)))
        assert fast_rx.recv(0.0) is None and fast_tx.recv(0.0) is not None  # fast_tx hears the plain peer too
        assert fast_rx.recv(0.0) is None
    finally:
        for bus in (ref_tx, ref_rx, fast_tx, fast_rx, plain_peer):
            bus.shutdown()


def test_port_send_and_poll_on_the_fast_bus_deliver_what_python_can_delivers():
    """Port.send without a sender's message (FastVirtualBus.send_frame) and the filter-free poll: same frames."""
    from hil.transport import Port

    ref_tx, ref_rx = Port(VirtualBus("fastpath-port-ref")), Port(VirtualBus("fastpath-port-ref"))
    fast_tx, fast_rx = Port(open_bus("virtual:fastpath-port")), Port(open_bus("virtual:fastpath-port"))
    filtered = open_bus("virtual:fastpath-port", can_filters=[{"can_id": 0x180, "can_mask": 0x7FF}])
    own = open_bus("virtual:fastpath-port", receive_own_messages=True)
    try:
        frames = [(0x100, bytes(range(8)), 0.5), (0x180, b"\x01\x02\x03", 1.5), (0x181, b"", 2.0)]
        for mid, data, t in frames:
            ref_tx.send(mid, data, t)
            fast_tx.send(mid, data, t)
        got_ref, got_fast = ref_rx.poll(2), fast_rx.poll(2)
        assert [_fields(m)[:-3] for m in got_fast] == [_fields(m)[:-3] for m in got_ref]
        assert fast_rx.overflow == ref_rx.overflow == 1 and fast_rx.rx_frames == ref_rx.rx_frames == 3
        assert all(m.channel == "fastpath-port" and m.is_rx for m in got_fast)
        assert fast_rx.poll(2) == [] and fast_tx.tx_frames == 3
        # filters still apply (python-can's poll returns None for a frame they drop)
        assert [m.arbitration_id for m in (filtered.recv(0.0) for _ in range(4)) if m is not None] == [0x180]
        assert [own.recv(0.0).arbitration_id for _ in frames] == [mid for mid, _, _ in frames]
        own.send(can.Message(arbitration_id=0x42, data=b"\x07", is_extended_id=False))
        echo = own.recv(0.0)
        assert echo.arbitration_id == 0x42 and not echo.is_rx and own.recv(0.0) is None
    finally:
        for port in (ref_tx, ref_rx, fast_tx, fast_rx):
            port.close()
        filtered.shutdown()
        own.shutdown()


def test_unpaced_timing_mode_runs_and_arms(demo):
    res, closed = demo
    opts = VariantOptions("virtual:fastpath-unpaced", duration_ticks=199, unpaced=True)
    host, block = run_variant(res, closed, CFG, opts)
    u = block["unpaced"]
    assert u["cycles"] == 200 and host.armed and not host.aborted
    assert u["wall_ns"].shape == u["cpu_ns"].shape == (200, 2) and (u["wall_ns"] > 0).all()
    assert block["frames_sent"] == 200 and block["rig"]["link_state"] == "VALID"


def test_spin_option_reaches_the_paced_loop_and_bad_values_are_refused(tmp_path, capsys):
    import json

    from scenarios.apps.cli import main

    out = tmp_path / "rt"
    assert main(["hil", "hil_broadside_demo", "--bus", "virtual:fastpath-spin", "--duration", "0.05", "--spin-ms", "1",
                 "--out", str(out), "--no-rrd"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert all(b["spin_s"] == 1e-3 for b in s["timing"].values())
    for bad in ("-1", "nan", "2000"):
        assert main(["hil", "hil_broadside_demo", "--bus", "virtual:x", "--duration", "0.05", "--spin-ms", bad]) == 2
    assert "spin: must be between 0 and 1000 ms" in capsys.readouterr().err
