"""Progress of the long commands on stderr, drawn by tqdm.

A :class:`Steps` is a bar over named steps (variants, experiments, stages, evaluations or runs): on
a terminal it redraws in place, and each finished step leaves one line above it with its elapsed
time (``  foma_pid  1.3 s``). Progress is shown only when the stream is a terminal and the command
was not given ``--quiet`` (:func:`set_quiet`, called by :func:`scenarios.apps.cli.main`), so a
pipe, a log file or CI sees only the command's own output, and stdout's tables stay clean.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

_QUIET = False
#: bar size on a terminal that does not tell its size (tqdm would draw nothing there)
DEFAULT_COLUMNS, DEFAULT_ROWS = 80, 24
#: seconds between redraws while a step runs (the elapsed time goes on)
REFRESH_S = 1.0


def set_quiet(quiet: bool) -> None:
    """Silence every progress bar of this process (``--quiet``)."""
    global _QUIET
    _QUIET = bool(quiet)


def is_quiet() -> bool:
    return _QUIET


def shown(stream: TextIO | None = None) -> bool:
    """True when progress goes to ``stream`` (default stderr): a terminal, and not ``--quiet``."""
    s = sys.stderr if stream is None else stream
    isatty = getattr(s, "isatty", None)
    try:
        return not _QUIET and bool(isatty and isatty())
    except (OSError, ValueError):  # a closed or detached stream
        return False


def _columns(stream: TextIO) -> int:
    """The terminal's width, 0 when it does not say (a new pseudo-terminal)."""
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        return 0


def format_seconds(seconds: float) -> str:
    return f"{seconds:.1f} s" if seconds < 60 else f"{int(seconds // 60)} min {seconds % 60:04.1f} s"


class Steps:
    """A progress bar over ``total`` steps on ``stream`` (default stderr); silent unless :func:`shown`.

    ``initial`` steps count as done already (a resumed sweep); ``unit`` names a step in the rate.
    Use it as a context manager, and :meth:`step` around each step (or :meth:`advance` after one).
    """

    def __init__(self, total: int | None, desc: str, unit: str = "step", initial: int = 0,
                 stream: TextIO | None = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = shown(self.stream)
        self.bar = None
        if self.enabled:  # tqdm is imported only to draw
            from tqdm import tqdm

            width = _columns(self.stream)
            self.bar = tqdm(total=total, initial=initial, desc=desc, unit=unit, file=self.stream, leave=True,
                            dynamic_ncols=width > 0, ncols=None if width > 0 else DEFAULT_COLUMNS,
                            nrows=None if width > 0 else DEFAULT_ROWS, mininterval=0.2)
            self._start_ticker()

    def _start_ticker(self) -> None:
        """tqdm redraws on updates only: a thread redraws every :data:`REFRESH_S`, or a long step would freeze
        the elapsed time."""
        self._stop = threading.Event()
        self._ticker = threading.Thread(target=self._tick, name="foma-progress", daemon=True)
        self._ticker.start()

    def _stop_ticker(self) -> None:
        self._stop.set()
        self._ticker.join()

    def _tick(self) -> None:
        while not self._stop.wait(REFRESH_S):
            with contextlib.suppress(Exception):  # a redraw must never break the command
                self.bar.refresh()

    @contextmanager
    def still(self) -> Iterator[None]:
        """No redraw while the block runs (a real-time phase: the redraw thread would take the GIL from a
        paced loop); the bar is redrawn again afterwards."""
        if self.bar is None:
            yield
            return
        self._stop_ticker()
        try:
            yield
        finally:
            self._start_ticker()

    def __enter__(self) -> Steps:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def note(self, text: str) -> None:
        """A short note after the bar (the running step's name, a failure count)."""
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=True)

    def write(self, line: str) -> None:
        """One line above the bar (nothing when progress is not shown)."""
        if self.bar is not None:
            self.bar.write(line, file=self.stream)

    @contextmanager
    def step(self, name: str) -> Iterator[None]:
        """Around one step: the bar names it while it runs, then a line with its elapsed time."""
        self.note(name)
        t0 = time.perf_counter()
        yield
        if self.bar is not None:
            self.bar.set_postfix_str("", refresh=False)
        self.advance(f"  {name}  {format_seconds(time.perf_counter() - t0)}")

    def advance(self, line: str | None = None, n: int = 1) -> None:
        """``n`` steps done, with an optional line above the bar."""
        if self.bar is not None:
            if line is not None:
                self.write(line)
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self._stop_ticker()
            self.bar.close()


def note(progress: Steps | None, text: str) -> None:
    """``progress.note(text)``; nothing without a progress bar."""
    if progress is not None:
        progress.note(text)
