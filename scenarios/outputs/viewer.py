"""``foma view``: a recording in the native Rerun viewer, or in the web viewer on 127.0.0.1 without a display.

The native viewer needs an X11 or Wayland display it can reach (:func:`display_problem` checks the
socket first, so the viewer never starts only to panic). Without one, or when the native viewer
fails, ``rerun --serve-web`` serves the recording on loopback ports; the address is printed once
the web server answers. Every wait is bounded: :data:`STARTUP_TIMEOUT_S` for the server to answer,
:data:`STOP_TIMEOUT_S` for it to stop, ``serve_for_s`` (or Ctrl+C) for serving.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import IO
from urllib.parse import quote

from scenarios.core.parameters import ParameterError

RRD_NAME = "run.rrd"
LOOPBACK = "127.0.0.1"
STARTUP_TIMEOUT_S = 30.0
STOP_TIMEOUT_S = 5.0
_POLL_S = 0.1
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def resolve_rrd(path: str | os.PathLike[str]) -> Path:
    """``DIR`` -> ``DIR/run.rrd``; a file is taken as it is. Missing -> :class:`ParameterError`."""
    p = Path(path)
    if p.is_dir():
        p = p / RRD_NAME
    if not p.is_file():
        raise ParameterError(f"{p}: no such recording (run 'foma run' first, or give a .rrd file)")
    return p


def display_problem(env: Mapping[str, str] | None = None) -> str | None:
    """None when a Wayland or X11 display is reachable, else why not (one phrase)."""
    env = os.environ if env is None else env
    problems = []
    wayland = env.get("WAYLAND_DISPLAY")
    if wayland:
        sock = Path(wayland) if os.path.isabs(wayland) else Path(env.get("XDG_RUNTIME_DIR") or "/nonexistent") / wayland
        if sock.exists():
            return None
        problems.append(f"WAYLAND_DISPLAY={wayland} has no socket {sock}")
    display = env.get("DISPLAY")
    if display:
        match = re.fullmatch(r"(?P<host>[^:]*):(?P<number>\d+)(\.\d+)?", display)
        if match is None:
            problems.append(f"DISPLAY={display!r} is not HOST:NUMBER")
        elif match["host"] in ("", "unix"):
            sock = Path(f"/tmp/.X11-unix/X{match['number']}")
            if sock.exists():
                return None
            problems.append(f"DISPLAY={display} has no X server socket {sock}")
        else:
            try:
                socket.create_connection((match["host"], 6000 + int(match["number"])), timeout=1.0).close()
                return None
            except OSError as exc:
                problems.append(f"DISPLAY={display} is not reachable ({exc.strerror or exc})")
    return "; ".join(problems) or "no display (DISPLAY and WAYLAND_DISPLAY are unset)"


def rerun_command() -> list[str]:
    """The ``rerun`` executable of this environment: the binary the ``rerun-cli`` package ships (not its
    Python launcher, which would leave the binary running when stopped), else the launcher."""
    try:
        import rerun_cli

        binary = Path(rerun_cli.__file__).with_name("rerun")
        if binary.is_file() and os.access(binary, os.X_OK):
            return [str(binary)]
    except ImportError:
        pass
    exe = Path(sys.executable).with_name("rerun")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "rerun"]


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((LOOPBACK, 0))
        return int(s.getsockname()[1])


def _answers(port: int) -> bool:
    try:
        socket.create_connection((LOOPBACK, port), timeout=0.5).close()
        return True
    except OSError:
        return False


def _last_line(log: IO[bytes]) -> str:
    """The last error (or else last) line of a log, without colour codes."""
    log.seek(0)
    lines = [_ANSI.sub("", line).strip() for line in log.read().decode("utf-8", "replace").splitlines()]
    lines = [line for line in lines if line]
    errors = [line for line in lines if "panicked" in line or "error" in line.lower()]
    return (errors or lines)[-1][:300] if lines else "no output"


def _stop(proc: subprocess.Popen) -> None:
    """SIGINT to the server's process group, SIGKILL after :data:`STOP_TIMEOUT_S`."""
    for sig in (signal.SIGINT, signal.SIGKILL):
        if proc.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=STOP_TIMEOUT_S)


def serve_web(rrd: Path, why: str, serve_for_s: float | None = None, out: IO[str] | None = None) -> int:
    """Serve ``rrd`` to the web viewer on loopback, print its address; stop after ``serve_for_s`` or Ctrl+C."""
    out = out or sys.stdout
    grpc_port, web_port = _free_port(), _free_port()
    cmd = [*rerun_command(), "--serve-web", "--bind", LOOPBACK, "--port", str(grpc_port),
           "--web-viewer-port", str(web_port), str(rrd)]  # fmt: skip
    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)  # fmt: skip
        try:
            deadline = time.monotonic() + STARTUP_TIMEOUT_S
            while not _answers(web_port):
                if proc.poll() is not None:
                    print(f"foma view: {why}; the web viewer did not start: {_last_line(log)}", file=sys.stderr)
                    return 1
                if time.monotonic() > deadline:
                    print(f"foma view: {why}; the web viewer did not answer within {STARTUP_TIMEOUT_S:g} s",
                          file=sys.stderr)  # fmt: skip
                    return 1
                time.sleep(_POLL_S)
            proxy = quote(f"rerun+http://{LOOPBACK}:{grpc_port}/proxy", safe="")
            until = "Ctrl+C stops it" if serve_for_s is None else f"stops after {serve_for_s:g} s or Ctrl+C"
            print(f"foma view: {why}; web viewer at http://{LOOPBACK}:{web_port}/?url={proxy} ({until})",
                  file=out, flush=True)  # fmt: skip
            try:
                proc.wait(timeout=serve_for_s)
            except subprocess.TimeoutExpired:
                return 0
            except KeyboardInterrupt:
                return 0
            print(f"foma view: the web viewer stopped: {_last_line(log)}", file=sys.stderr)
            return 1
        finally:
            _stop(proc)


def open_viewer(path: str | os.PathLike[str], serve_for_s: float | None = None) -> int:
    """Open a recording: the native viewer on a reachable display, else the web viewer on loopback."""
    rrd = resolve_rrd(path)
    why = display_problem()
    if why is None:
        with tempfile.TemporaryFile() as log:
            rc = subprocess.call([*rerun_command(), "--bind", LOOPBACK, str(rrd)], stdin=subprocess.DEVNULL, stderr=log)
            if rc == 0:
                return 0
            why = f"the native viewer failed ({_last_line(log)})"
    return serve_web(rrd, why, serve_for_s)
