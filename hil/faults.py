"""Fault injection between host and rig: a seeded filter on the frames one end sends.

:class:`FaultInjector` sits on a sending :class:`~hil.transport.Port`; each cycle the
sender hands it its frames with the time, and it forwards what the fault lets through.
Faults (one :class:`FaultSpec` each, active for ``start_s <= t < end_s``):

- ``drop``: drop each frame with probability ``fraction`` (1.0: silence);
- ``silence``: drop every frame;
- ``delay``: hold every frame for ``cycles`` cycles (released in order);
- ``duplicate``: send every frame twice;
- ``reorder``: swap consecutive frames pairwise (hold one, send it after the next);
- ``corrupt_crc``: flip bits of the CRC byte;
- ``freeze_counter``: rewrite the counter to ``counter`` with a *valid* CRC (only the
  sequence check can catch it);
- ``out_of_range``: re-encode command frames with angle ``value_rad`` and a valid CRC;
- ``nan``: re-encode command frames with the angle SNA (decoded NaN), valid CRC;
- ``flood``: before the real frames, send ``frames_per_cycle`` frames on identifier 0x000
  (the highest priority) with random data.

Random decisions use one ``numpy.random.Generator`` seeded by the injector's ``seed``.
"""

from __future__ import annotations

from collections import deque
from typing import Literal

import numpy as np
from pydantic import Field

from hil import codec as K
from scenarios.core.parameters import FrozenParams, ParameterError, validate_model

FAULT_KINDS = (
    "drop",
    "silence",
    "delay",
    "duplicate",
    "reorder",
    "corrupt_crc",
    "freeze_counter",
    "out_of_range",
    "nan",
    "flood",
)


class FaultSpec(FrozenParams):
    kind: Literal[
        "drop", "silence", "delay", "duplicate", "reorder", "corrupt_crc", "freeze_counter", "out_of_range", "nan",
        "flood",
    ]
    start_s: float = Field(default=0.0, ge=0.0)
    end_s: float | None = Field(default=None, ge=0.0)
    fraction: float = Field(default=1.0, ge=0.0, le=1.0)
    cycles: int = Field(default=1, ge=1, le=100000)
    counter: int = Field(default=0, ge=0, le=15)
    value_rad: float = Field(default=1.0)
    frames_per_cycle: int = Field(default=100, ge=1, le=100000)


def parse_fault(text: str) -> FaultSpec:
    """``KIND[@START[-END]][,key=value...]``, e.g. ``drop,fraction=0.2`` or ``silence@2.0``."""
    head, *rest = text.split(",")
    kind, _, when = head.partition("@")
    values: dict[str, object] = {"kind": kind.strip()}
    if when:
        start, _, end = when.partition("-")
        try:
            values["start_s"] = float(start)
            if end:
                values["end_s"] = float(end)
        except ValueError:
            raise ParameterError(f"fault {text!r}: time window must be START[-END] in seconds") from None
    for item in rest:
        key, eq, value = item.partition("=")
        if not eq:
            raise ParameterError(f"fault {text!r}: option {item!r} is not key=value")
        values[key.strip()] = value.strip()
    return validate_model(FaultSpec, values, "fault")


class FaultInjector:
    """Applies ``faults`` to (identifier, payload) frames of a cycle; deterministic for a seed."""

    def __init__(self, faults: list[FaultSpec] | tuple[FaultSpec, ...], seed: int, cycle_time_s: float):
        self.faults = tuple(faults)
        self.rng = np.random.default_rng(seed)
        self.cycle_time_s = cycle_time_s
        self.codec = K.RigCodec()
        self._held: deque[tuple[float, int, bytes]] = deque()  # (release time, id, data)
        self._reorder_slot: tuple[int, bytes] | None = None
        self.counts = {kind: 0 for kind in FAULT_KINDS}

    def _active(self, t: float):
        return [f for f in self.faults if f.start_s <= t + 1e-12 and (f.end_s is None or t < f.end_s - 1e-12)]

    def _rewrite(self, f: FaultSpec, mid: int, data: bytes) -> bytes:
        if f.kind == "corrupt_crc":
            return bytes([data[0] ^ 0xA5]) + data[1:]
        if mid == K.COMMAND_ID and f.kind in ("freeze_counter", "out_of_range", "nan"):
            cmd = self.codec.decode_command(data)
            counter = f.counter if f.kind == "freeze_counter" else cmd.counter
            angle = {"freeze_counter": cmd.wheel_angle_rad, "out_of_range": f.value_rad, "nan": float("nan")}[f.kind]
            return self.codec.encode_command(counter, cmd.mode, angle)
        if f.kind == "freeze_counter":
            out = bytearray(data)
            out[1] = (out[1] & 0xF0) | f.counter
            return K.protect(mid, out)
        return data

    def process(self, t: float, frames: list[tuple[int, bytes]]) -> list[tuple[int, bytes]]:
        """Frames to put on the bus at ``t`` for the frames the sender produced at ``t``."""
        active = self._active(t)
        out: list[tuple[int, bytes]] = []
        for f in active:
            if f.kind == "flood":
                for _ in range(f.frames_per_cycle):
                    out.append((0x000, self.rng.integers(0, 256, K.FRAME_LENGTH, dtype=np.uint8).tobytes()))
                self.counts["flood"] += f.frames_per_cycle
        while self._held and self._held[0][0] <= t + 1e-12:
            _, mid, data = self._held.popleft()
            out.append((mid, data))
        for mid, data in frames:
            keep = [(mid, data)]
            for f in active:
                if f.kind in ("drop", "silence"):
                    if f.kind == "silence" or self.rng.random() < f.fraction:
                        self.counts[f.kind] += len(keep)
                        keep = []
                elif f.kind == "duplicate":
                    keep = [item for item in keep for _ in (0, 1)]
                    self.counts["duplicate"] += 1
                elif f.kind in ("corrupt_crc", "freeze_counter", "out_of_range", "nan"):
                    keep = [(m, self._rewrite(f, m, d)) for m, d in keep]
                    self.counts[f.kind] += 1
            for f in active:
                if f.kind == "delay" and keep:
                    for m, d in keep:
                        self._held.append((t + f.cycles * self.cycle_time_s, m, d))
                    self.counts["delay"] += len(keep)
                    keep = []
                elif f.kind == "reorder" and keep:
                    swapped = []
                    for item in keep:
                        if self._reorder_slot is None:
                            self._reorder_slot = item
                        else:
                            swapped += [item, self._reorder_slot]
                            self._reorder_slot = None
                            self.counts["reorder"] += 1
                    keep = swapped
            out.extend(keep)
        return out
