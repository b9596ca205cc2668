"""Host and rig over a real bus in simulated time: one cycle at a time, no clock, no sleeps.

Cycle k (t = k * cycle): the host's frames go out (through the fault injector if any);
the rig's port waits until they have all arrived (:meth:`hil.transport.Port.sync`, so
socket transports are deterministic), the rig ticks and sends feedback; the host's
port waits for that and the host receives it. Latency on the wire is therefore zero
cycles: the rig acts on command k in tick k, and the host sees feedback k in cycle k.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hil import codec as K
from hil.config import LinkConfig
from hil.faults import FaultInjector
from hil.host import HostLink
from hil.rig import RigEmulator
from hil.transport import Port


def run_lockstep(
    cfg: LinkConfig,
    host_port: Port,
    rig_port: Port,
    command_rad: Callable[[int], float] | np.ndarray,
    n_ticks: int,
    *,
    faults: FaultInjector | None = None,
    rig_faults: FaultInjector | None = None,
    rig: RigEmulator | None = None,
    host: HostLink | None = None,
    raw_commands: bool = False,
) -> tuple[RigEmulator, HostLink]:
    """Run ``n_ticks`` cycles; returns the rig (with its trace) and the host link.

    ``raw_commands`` sends ``command_rad[k]`` unlimited (bypassing the host-side limits),
    to exercise the rig's own limits. ``faults`` act on the host's frames, ``rig_faults`` on the rig's.
    """
    rig = rig if rig is not None else RigEmulator(cfg, trace_ticks=n_ticks)
    host = host if host is not None else HostLink(cfg, max_samples=n_ticks)
    dt = cfg.cycle_time_s
    for k in range(n_ticks):
        t = k * dt
        value = command_rad(k) if callable(command_rad) else float(command_rad[k])
        if raw_commands:
            frame = (K.COMMAND_ID, host.codec.encode_command(host.counter, K.MODE_POSITION, value))
            host.counter = (host.counter + 1) % K.COUNTER_MODULO
        else:
            frame = host.command(t, value)
        frames = [frame] if faults is None else faults.process(t, [frame])
        for mid, data in frames:
            host_port.send(mid, data, t)
        rig_port.sync(host_port.tx_frames)
        rig_out = rig.tick(k, rig_port.poll(cfg.rx_budget_frames_per_cycle))
        for mid, data in rig_out if rig_faults is None else rig_faults.process(t, rig_out):
            rig_port.send(mid, data, t)
        host_port.sync(rig_port.tx_frames)
        host.receive(t, host_port.poll(cfg.rx_budget_frames_per_cycle))
    return rig, host
