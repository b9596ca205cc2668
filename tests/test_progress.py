"""Progress on stderr: drawn on a terminal, silent in a pipe or a file and with ``--quiet``.

The bar itself is tqdm's (:mod:`scenarios.apps.progress`); these tests hold the rule of when it is
shown, that a finished step leaves a line with its elapsed time, and that stdout carries none of it:
in-process on a stream that says it is a terminal, and end to end with ``foma check`` on a
pseudo-terminal (:func:`pty.openpty`).
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from scenarios.apps import progress as P
from scenarios.apps.cli import main

ROOT = Path(__file__).resolve().parent.parent
FLAGSHIP = ROOT / "scenarios" / "library" / "broadside_105mm_8x8.yaml"


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(autouse=True)
def _not_quiet():
    P.set_quiet(False)
    yield
    P.set_quiet(False)


def _steps(stream, names=("driver_only", "foma_pid")) -> None:
    with P.Steps(len(names), "foma run demo", unit="variant", stream=stream) as steps:
        for name in names:
            with steps.step(name):
                pass


def test_a_terminal_gets_a_bar_and_a_line_per_step():
    tty = FakeTerminal()
    _steps(tty)
    text = tty.getvalue()
    assert "foma run demo" in text and "2/2" in text and "variant" in text
    lines = [x.strip() for x in text.replace("\r", "\n").splitlines()]
    for name in ("driver_only", "foma_pid"):
        assert any(x.startswith(name) and x.endswith(" s") for x in lines), (name, lines)


def test_not_a_terminal_or_quiet_gets_nothing():
    pipe = io.StringIO()
    _steps(pipe)
    assert pipe.getvalue() == ""
    P.set_quiet(True)
    tty = FakeTerminal()
    _steps(tty)
    assert tty.getvalue() == ""


def test_a_failed_step_leaves_no_done_line():
    tty = FakeTerminal()
    with pytest.raises(RuntimeError), P.Steps(2, "demo", stream=tty) as steps, steps.step("breaks"):
        raise RuntimeError("x")
    assert not any(x.strip().startswith("breaks") for x in tty.getvalue().replace("\r", "\n").splitlines())


def test_the_sweep_bar_counts_resumed_runs_and_failures():
    from scenarios.apps.sweep import Progress

    tty = FakeTerminal()
    bar = Progress(4, 1, tty)
    bar.update(failed=True)
    bar.update()
    bar.close()
    text = tty.getvalue()
    assert "3/4" in text and "1 failed" in text and "run" in text


def _small_scenario(tmp_path: Path) -> Path:
    data = yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))
    data["variants"] = ["driver_only", "foma_pid"]
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _on_pty(argv: list[str]) -> tuple[int, str, str]:
    """``foma ARGV`` with stderr on a new pseudo-terminal; returns (exit status, stdout, what the terminal got)."""
    controller, terminal = os.openpty()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    try:
        proc = subprocess.Popen([sys.executable, "-m", "scenarios.apps.cli", *argv], stdout=subprocess.PIPE,
                                stderr=terminal, stdin=subprocess.DEVNULL, cwd=ROOT, env=env)
    finally:
        os.close(terminal)
    seen = bytearray()
    while True:
        try:
            chunk = os.read(controller, 65536)
        except OSError:  # EIO: every writer of the terminal has closed it
            break
        if not chunk:
            break
        seen += chunk
    os.close(controller)
    out, _ = proc.communicate(timeout=300)
    return proc.returncode, out.decode(), seen.decode(errors="replace")


def test_check_on_a_terminal_shows_progress_and_quiet_does_not(tmp_path):
    path = _small_scenario(tmp_path)
    code, out, terminal = _on_pty(["check", str(path)])
    assert code == 0, terminal
    assert "foma check" in terminal and "2/2" in terminal
    lines = [x.strip() for x in terminal.replace("\r", "\n").splitlines()]
    assert any(x.startswith("foma_pid") and x.endswith(" s") for x in lines), lines
    assert out.strip().endswith("ok (2 variant(s), 1 round(s), 10 s at 1 ms)")  # stdout: the result alone
    assert "foma check" not in out

    code, out, terminal = _on_pty(["check", str(path), "--quiet"])
    assert code == 0 and terminal.strip() == "" and "ok (2 variant(s)" in out


def test_check_in_a_pipe_shows_no_progress(tmp_path, capsys):
    assert main(["check", str(_small_scenario(tmp_path))]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "ok (2 variant(s)" in captured.out


@pytest.mark.parametrize("command", ["validate", "run", "check", "bench", "tune", "actuator", "sweep", "hil"])
def test_every_long_command_takes_quiet(command):
    from scenarios.apps.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    options = {s for action in sub.choices[command]._actions for s in action.option_strings}
    assert "--quiet" in options


def test_run_gives_a_line_per_variant(tmp_path):
    from scenarios.apps.run import run_resolved
    from scenarios.runtime.resolve import load_resolved

    data = yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))
    data.update(duration_s=0.5, variants=["driver_only", "foma_pid"])
    data["firing"]["events"][0]["time_s"] = 0.2
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    res = load_resolved(str(path))
    tty = FakeTerminal()
    with P.Steps(len(res.variants), "foma run short", unit="variant", stream=tty) as steps:
        run = run_resolved(res, steps)
    lines = [x.strip() for x in tty.getvalue().replace("\r", "\n").splitlines()]
    assert [v.name for v in run.variants] == ["driver_only", "foma_pid"]
    for name in ("driver_only", "foma_pid"):
        assert any(x.startswith(f"{name}  ") and x.endswith(" s") for x in lines), lines
    assert any("2/2" in x for x in lines)


def _redraw_threads() -> int:
    import threading

    return sum(t.name == "foma-progress" for t in threading.enumerate())


def test_still_stops_the_redraws_for_a_real_time_phase():
    tty = FakeTerminal()
    with P.Steps(1, "foma hil demo", unit="phase", stream=tty) as steps:
        assert _redraw_threads() == 1
        with steps.still():
            assert _redraw_threads() == 0  # nothing takes the GIL from the paced loop
        assert _redraw_threads() == 1
        with steps.step("driver_only rig"):
            pass
    assert _redraw_threads() == 0
    with P.Steps(1, "quiet", stream=io.StringIO()) as steps, steps.still():  # no bar: nothing to stop
        pass
