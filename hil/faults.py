"""Fault injection between host and rig: a seeded filter on the frames one end sends.

:class:`FaultInjector` sits on a sending :class:`~hil.transport.Port`; each cycle the
sender hands it its frames with the time, and it forwards what the fault lets through.
Faults (one :class:`FaultSpec` each, active for ``start_s <= t < end_s``):

- ``drop``: drop each frame with probability ``fraction`` (1.0: silence);
- ``silence``: drop every frame;
- ``delay``: hold every frame for ``cycles`` cycles; frames sent after the window wait behind the
  frames still held, so every frame leaves in the order it was sent;
- ``duplicate``: send every frame twice;
- ``reorder``: swap consecutive frames pairwise (hold one, send it after the next; a frame still held
  when the window ends goes out before the next one);
- ``corrupt_crc``: flip bits of the CRC byte;
- ``freeze_counter``: rewrite the counter to ``counter`` with a *valid* CRC (only the
  sequence check can catch it);
- ``out_of_range``: re-encode command frames with angle ``value_rad``, feedback frames with measured
  wheel angle ``value_rad`` (saturating at the field's 0.8191 rad), with a valid CRC;
- ``nan``: re-encode command frames with the angle SNA, feedback frames with the measured wheel
  angle SNA (both decoded NaN), valid CRC;
- ``flood``: before the real frames, send ``frames_per_cycle`` frames on identifier 0x000
  (the highest priority) with random data.

Random decisions use one ``numpy.random.Generator`` seeded by the injector's ``seed``. The counts
(:attr:`FaultInjector.counts`) are of frames the fault changed (dropped, held, duplicated,
rewritten; swaps for ``reorder``; frames sent for ``flood``): ``out_of_range`` and ``nan`` leave
status frames alone and do not count them.
"""

from __future__ import annotations

from collections import deque
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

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

    @model_validator(mode="after")
    def _window_ends_after_it_starts(self) -> FaultSpec:
        if self.end_s is not None and self.end_s <= self.start_s:
            raise ValueError(f"window ends at {self.end_s:g} s, not after it starts at {self.start_s:g} s")
        return self


def parse_fault(text: str, flag: str = "fault") -> FaultSpec:
    """``KIND[@START[-END]][,key=value...]``, e.g. ``drop,fraction=0.2`` or ``silence@2.0``.

    ``flag``: the option's name in the one-line error (``fault``, ``rig-fault``)."""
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
            raise ParameterError(f"{flag} {text!r}: time window must be START[-END] in seconds") from None
    for item in rest:
        key, eq, value = item.partition("=")
        if not eq:
            raise ParameterError(f"{flag} {text!r}: option {item!r} is not key=value")
        values[key.strip()] = value.strip()
    return validate_model(FaultSpec, values, flag)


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

    def _rewrite(self, f: FaultSpec, mid: int, data: bytes) -> bytes | None:
        """The frame as fault ``f`` rewrites it; None if the fault leaves this frame alone."""
        if f.kind == "corrupt_crc":
            return bytes([data[0] ^ 0xA5]) + data[1:]
        if len(data) != K.FRAME_LENGTH:
            return None
        if mid == K.COMMAND_ID:
            cmd = self.codec.decode_command(data)
            counter = f.counter if f.kind == "freeze_counter" else cmd.counter
            angle = {"freeze_counter": cmd.wheel_angle_rad, "out_of_range": f.value_rad, "nan": float("nan")}[f.kind]
            return self.codec.encode_command(counter, cmd.mode, angle, cmd.load_moment_nm)
        if f.kind == "freeze_counter":
            out = bytearray(data)
            out[1] = (out[1] & 0xF0) | f.counter
            return K.protect(mid, out)
        if mid == K.FEEDBACK_ID:
            fb = self.codec.decode_feedback(data)
            angle = f.value_rad if f.kind == "out_of_range" else float("nan")
            return self.codec.encode_feedback(fb.counter, fb.command_counter_echo, angle, fb.column_angle_rad,
                                              fb.motor_current_a, fb.motor_voltage_v, fb.state, fb.faults)
        return None

    def process(self, t: float, frames: list[tuple[int, bytes]]) -> list[tuple[int, bytes]]:
        """Frames to put on the bus at ``t`` for the frames the sender produced at ``t``."""
        active = self._active(t)
        counts = self.counts
        out: list[tuple[int, bytes]] = []
        for f in active:
            if f.kind == "flood":
                for _ in range(f.frames_per_cycle):
                    out.append((0x000, self.rng.integers(0, 256, K.FRAME_LENGTH, dtype=np.uint8).tobytes()))
                counts["flood"] += f.frames_per_cycle
        reorder = any(f.kind == "reorder" for f in active)
        fresh: list[tuple[int, bytes]] = []
        if not reorder and self._reorder_slot is not None:  # the window ended with a frame held: it goes first
            fresh.append(self._reorder_slot)
            self._reorder_slot = None
        for mid, data in frames:
            keep = [(mid, data)]
            for f in active:
                if f.kind in ("drop", "silence"):
                    if keep and (f.kind == "silence" or self.rng.random() < f.fraction):
                        counts[f.kind] += len(keep)
                        keep = []
                elif f.kind == "duplicate":
                    counts["duplicate"] += len(keep)
                    keep = [item for item in keep for _ in (0, 1)]
                elif f.kind in ("corrupt_crc", "freeze_counter", "out_of_range", "nan"):
                    rewritten = []
                    for m, d in keep:
                        new = self._rewrite(f, m, d)
                        if new is not None:
                            counts[f.kind] += 1
                        rewritten.append((m, d if new is None else new))
                    keep = rewritten
            if reorder:
                swapped = []
                for item in keep:
                    if self._reorder_slot is None:
                        self._reorder_slot = item
                    else:
                        swapped += [item, self._reorder_slot]
                        self._reorder_slot = None
                        counts["reorder"] += 1
                keep = swapped
            fresh.extend(keep)
        delay = next((f for f in active if f.kind == "delay"), None)
        if delay is not None:
            release = t + delay.cycles * self.cycle_time_s
            self._held.extend((release, m, d) for m, d in fresh)
            counts["delay"] += len(fresh)
            fresh = []
        elif self._held:  # the window is over but frames are still held: the fresh ones wait behind them
            self._held.extend((t, m, d) for m, d in fresh)
            fresh = []
        while self._held and self._held[0][0] <= t + 1e-12:
            _, mid, data = self._held.popleft()
            out.append((mid, data))
        out.extend(fresh)
        return out
