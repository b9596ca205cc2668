"""The scenario and sweep schemas as references: ``foma schema`` prints the pydantic models' JSON Schema,
the committed schema files and ``docs/scenario-schema.md`` are current (``python -m
scenarios.apps.reference --write`` regenerates them), and every bundled YAML file names its schema in
its first line and validates against it (with ``jsonschema`` when installed, else through pydantic,
which the schema is generated from)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from scenarios.apps import reference as R
from scenarios.apps.cli import main

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = ROOT / "scenarios" / "library"
BUNDLED = [(p, "scenario") for p in sorted(LIBRARY.glob("*.yaml"))] + \
          [(p, "sweep") for p in sorted((LIBRARY / "sweeps").glob("*.yaml"))]
REGENERATE = "stale: regenerate with python -m scenarios.apps.reference --write"

try:
    import jsonschema
except ImportError:  # the pydantic models are checked instead
    jsonschema = None


@pytest.mark.parametrize("kind", ["scenario", "sweep"])
def test_committed_json_schema_is_the_generated_one(kind):
    assert json.loads(R.SCHEMA_FILES[kind].read_text(encoding="utf-8")) == R.json_schema(kind), REGENERATE
    assert R.SCHEMA_FILES[kind].read_text(encoding="utf-8") == R.json_text(kind), REGENERATE


def test_markdown_reference_is_current():
    assert R.MARKDOWN_FILE.read_text(encoding="utf-8") == R.schema_markdown(), REGENERATE


def test_markdown_has_one_table_per_section():
    text = R.schema_markdown()
    for kind in ("scenario", "sweep"):
        schema = R.json_schema(kind)
        for name, model in schema["$defs"].items():
            assert f"### {name}\n" in text
            for key in model["properties"]:
                assert f"| `{key}` |" in text, (name, key)
    assert "| `speed_km_h` | number | required | > 0, <= 120 | constant forward speed [km/h] |" in text
    assert "| `base_step_s` | number | `0.001` | > 0, <= 0.01 |" in text


@pytest.mark.parametrize(("argv", "expected"), [
    (["schema"], lambda: R.json_text("scenario")),
    (["schema", "--sweep"], lambda: R.json_text("sweep")),
    (["schema", "--markdown"], R.schema_markdown),
])
def test_foma_schema_prints_it(capsys, argv, expected):
    assert main(argv) == 0
    assert capsys.readouterr().out == expected()


@pytest.mark.parametrize(("path", "kind"), BUNDLED, ids=[p.stem for p, _ in BUNDLED])
def test_bundled_file_declares_its_schema_and_validates(path, kind):
    first = path.read_text(encoding="utf-8").splitlines()[0]
    prefix = "# yaml-language-server: $schema="
    assert first.startswith(prefix), f"{path.name}: first line must be {prefix}..."
    target = (path.parent / first[len(prefix):]).resolve()
    assert target == R.SCHEMA_FILES[kind].resolve()
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    if jsonschema is not None:
        schema = json.loads(target.read_text(encoding="utf-8"))
        jsonschema.Draft202012Validator.check_schema(schema)
        jsonschema.Draft202012Validator(schema).validate(data)
    if kind == "scenario":
        from scenarios.runtime.schema import parse_scenario

        parse_scenario(data, str(path))
    else:
        from scenarios.apps.sweep import Sweep

        Sweep.model_validate(data)


@pytest.mark.skipif(jsonschema is None, reason="jsonschema is not installed (pydantic checks the files instead)")
@pytest.mark.parametrize(("change", "word"), [
    (lambda d: d.update(speed_kmh=40), "speed_kmh"),  # unknown key
    (lambda d: d.update(speed_km_h=500), "500"),  # out of range
    (lambda d: d["manoeuvre"].update(kind="zigzag"), "zigzag"),  # unknown kind
    (lambda d: d.pop("duration_s"), "duration_s"),  # missing
])
def test_the_json_schema_refuses_what_pydantic_refuses(change, word):
    from scenarios.core.parameters import ParameterError
    from scenarios.runtime.schema import parse_scenario

    data = yaml.safe_load((LIBRARY / "broadside_105mm_8x8.yaml").read_text(encoding="utf-8"))
    change(data)
    with pytest.raises(jsonschema.ValidationError, match=word):
        jsonschema.validate(data, json.loads(R.SCHEMA_FILES["scenario"].read_text(encoding="utf-8")))
    with pytest.raises(ParameterError):
        parse_scenario(data, "changed.yaml")


def test_factory_defaults_are_in_the_schema():
    props = R.json_schema("scenario")["properties"]
    assert props["variants"]["default"] == ["driver_only", "foma_pid", "foma_lqr", "foma_ff", "foma_mpc",
                                                "ideal_actuator"]
    assert props["sensors"]["default"]["heading_noise_deg"] == 0.0
    assert props["schema_version"]["const"] == 1
