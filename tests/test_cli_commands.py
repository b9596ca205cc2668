"""The command line as a whole: ``foma list`` names files and sweeps, ``check`` and ``report`` take
sweeps, ``sweep --out`` has a default, and the README lists every sub-command and option that
:func:`scenarios.apps.cli.build_parser` defines (read from the parser, so a new flag without a line
in the README fails here)."""

from __future__ import annotations

import argparse
import json
import os
import re
from pathlib import Path

from scenarios.apps.cli import build_parser, main

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = ROOT / "scenarios" / "library"
SHORT = {"duration_s": 0.5, "firing.events.0.time_s": 0.2, "variants": ["driver_only"]}


def _sweep(tmp_path: Path, name: str = "tiny_sweep") -> Path:
    doc = {"schema_version": 1, "name": name, "base": str(LIBRARY / "broadside_105mm_8x8.yaml"),
           "overrides": SHORT, "parameters": [{"path": "turret.azimuth_deg", "values": [0, 90]}]}
    path = tmp_path / f"{name}.yaml"
    path.write_text(json.dumps(doc), encoding="utf-8")  # JSON is YAML
    return path


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_list_names_every_file_and_the_sweeps_in_their_own_section(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    scenarios, _, sweeps = out.partition("\nsweeps")
    assert scenarios.startswith("scenarios")
    for path in sorted(LIBRARY.glob("*.yaml")):
        assert re.search(rf"^  {path.stem}\s+\S*{re.escape(path.name)}$", scenarios, re.M), path.name
    for path in sorted((LIBRARY / "sweeps").glob("*.yaml")):
        assert re.search(rf"^  {path.stem}\s+\S*sweeps{re.escape(os.sep + path.name)}$", sweeps, re.M), path.name
        assert path.stem not in scenarios
    assert "INVALID" not in out


def test_check_accepts_a_sweep_and_names_a_bad_run(tmp_path, capsys):
    path = _sweep(tmp_path)
    assert main(["check", str(path)]) == 0
    assert capsys.readouterr().out.strip() == (f"{path.resolve()}: ok (2 run(s) of broadside_105mm_8x8.yaml x 1 "
                                                f"variant(s), grid sampling)")
    doc = json.loads(path.read_text())
    doc["parameters"] = [{"path": "speed_km_h", "values": [40, 500]}]
    path.write_text(json.dumps(doc))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "run 1 (speed_km_h=500)" in err and "speed_km_h" in err


def test_check_takes_a_bundled_sweep_by_name(capsys, monkeypatch):
    from scenarios.apps import sweep as sweep_module

    checked = []
    monkeypatch.setattr(sweep_module, "check_every_run", lambda plan, **kw: checked.append(plan.sweep.name))
    assert main(["check", "pid_tune"]) == 0
    assert checked == ["pid_tune"] and "ok (4 run(s)" in capsys.readouterr().out


def test_sweep_out_defaults_under_out_and_report_reads_the_sweep_folder(tmp_path, capsys, monkeypatch):
    path = _sweep(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", str(path), "--workers", "0"]) == 0
    out = tmp_path / "out" / "tiny_sweep"
    assert (out / "results.parquet").is_file()
    capsys.readouterr()
    assert main(["report", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out / "report.html")
    text = (out / "report.html").read_text(encoding="utf-8")
    assert "FOMA sweep report: tiny_sweep" in text and "turret.azimuth_deg" in text and "driver_only" in text
    assert text.count("<tr>") == 3  # the header and two runs
    assert 'src="data:image/png;base64,' in text  # the sweep's figure, embedded


def test_report_of_another_folder_says_what_it_reads(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "foma report reads a run folder" in err and "results.parquet" in err
    (tmp_path / "results.parquet").write_bytes(b"mine")  # a user's table, not a sweep foma wrote
    assert main(["report", str(tmp_path)]) == 2
    assert "not a folder foma sweep wrote" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.parquet"]


def test_out_defaults_are_under_out():
    for name, parser in _subcommands().items():
        out = next((a for a in parser._actions if "--out" in a.option_strings), None)
        if out is None:
            continue
        assert out.default is None or str(out.default).startswith("out/"), name
        assert not out.required, name
        assert "default" in (out.help or ""), name


def test_readme_lists_every_command_and_option():
    """The README's options table is the parser's (regenerate: python -m scenarios.apps.reference --write), and
    every sub-command has a row in the commands table that says what it does."""
    from scenarios.apps.reference import OPTIONS_BEGIN, OPTIONS_END, options_markdown

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme[readme.index(OPTIONS_BEGIN):readme.index(OPTIONS_END) + len(OPTIONS_END)]
    assert block == options_markdown(), "README.md's options table is stale: python -m scenarios.apps.reference --write"
    commands = readme[:readme.index(OPTIONS_BEGIN)]
    for name, parser in _subcommands().items():
        assert re.search(rf"^\| [^|]*`foma {name}\b", commands, re.M), f"no row for foma {name} in the commands table"
        row = next(line for line in block.splitlines() if line.startswith(f"| `foma {name}` |"))
        for action in parser._actions:
            for option in action.option_strings:
                assert option in ("-h", "--help", "--debug") or option in row, (name, option)


def _named(option: str, text: str) -> bool:
    """``option`` appears in ``text`` as a whole flag (``--fault`` is not found in ``--rig-fault``)."""
    return re.search(rf"(?<![\w-]){re.escape(option)}(?![\w-])", text) is not None


def test_the_commands_table_shows_every_option_in_its_synopsis():
    """The hand-written commands table (first column: the synopsis) names every option of its command."""
    from scenarios.apps.reference import OPTIONS_BEGIN

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    rows = readme[:readme.index(OPTIONS_BEGIN)].splitlines()
    for name, parser in _subcommands().items():
        synopsis = " ".join(re.split(r"(?<!\\)\|", row)[1] for row in rows
                            if re.match(rf"^\| [^|]*`foma {name}\b", row))
        missing = [o for a in parser._actions for o in a.option_strings
                   if o not in ("-h", "--help", "--debug") and not _named(o, synopsis)]
        assert not missing, f"foma {name}: the commands table's synopsis lacks {missing}"



def test_tune_names_its_default_preset_after_the_sweep_and_variant():
    from scenarios.apps.tune import default_out, load_problem

    problem = load_problem("pid_tune", None, None, None, None, None)
    assert default_out(problem) == Path("out") / "pid_tune_foma_pid.yaml"


def test_explain_gives_one_legend_line_per_table_column():
    from scenarios.apps.run import TABLE, table_legend
    from scenarios.outputs.metric_legend import has_entry

    lines = table_legend()
    assert len(lines) == 1 + len(TABLE) + 2  # title, the metric columns, wall and twin time
    for (metric, head, _, _), line in zip(TABLE, lines[1:], strict=False):
        assert has_entry(metric) and line.strip().startswith(head)
    assert build_parser().parse_args(["run", "x.yaml", "--explain"]).explain
