"""Parameter presets: every value sourced, and invalid values rejected with the field named."""

import math

import pytest
import yaml

from scenarios.core.parameters import ParameterError, load_sourced_yaml
from steering.parameters import (
    PRESET_DIR,
    SteeringParams,
    list_plant_presets,
    list_rig_presets,
    load_plant_preset,
    load_rig_preset,
)
from steering.tracking_config import TrackingConfig, list_control_presets, load_control_preset


def test_bundled_presets_load_and_cite_every_value():
    params, sources = load_plant_preset("paper")
    assert set(sources) == set(SteeringParams.model_fields)
    assert all(len(text) > 10 for text in sources.values())
    assert "paper" in list_plant_presets() and "paper_rig" in list_rig_presets()
    assert {"sils", "hils", "hils_table3"} <= set(list_control_presets())
    for name in list_control_presets():
        load_control_preset(name)
    rig, imperfections, _ = load_rig_preset("paper_rig")
    assert rig.backlash_rad > 0.0 and imperfections.actuation_dead_time_s > 0.0


def test_paper_values_are_carried_unchanged():
    p, _ = load_plant_preset("paper")
    assert (p.armature_resistance_ohm, p.armature_inductance_h, p.back_emf_constant_v_s_per_rad) == (0.1, 1e-4, 0.0533)
    assert p.motor_gear_ratio == pytest.approx(16 / 3, rel=1e-15)
    assert (p.column_stiffness_nm_per_rad, p.torsion_bar_stiffness_nm_per_rad, p.linkage_stiffness_nm_per_rad) == (
        42000.0,
        35000.0,
        15500.0,
    )
    assert p.universal_joint_angle_rad == pytest.approx(math.radians(20.0), rel=1e-15)
    sils, _ = load_control_preset("sils")
    hils, _ = load_control_preset("hils_table3")
    assert (sils.inner.p, sils.inner.i_per_s, sils.inner.d_s) == (9.5, 0.01, 2.7)
    assert (sils.outer.p, sils.outer.i_per_s, sils.outer.d_s) == (33.0, 2.7, 0.03)
    assert (hils.inner.p, hils.inner.i_per_s, hils.inner.d_s) == (15.0, 0.01, 6.0)
    assert (hils.outer.p, hils.outer.i_per_s, hils.outer.d_s) == (40.0, 0.15, 0.03)


def _write_variant(tmp_path, edit):
    data = yaml.safe_load((PRESET_DIR / "plant_paper.yaml").read_text())
    edit(data)
    path = tmp_path / "plant_variant.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("torsion_bar_stiffness_nm_per_rad"), "torsion_bar_stiffness_nm_per_rad: Field required"),
        (lambda d: d.update(spring_rate={"value": 1.0, "source": "x"}), "spring_rate: Extra inputs are not permitted"),
        (lambda d: d["armature_resistance_ohm"].update(value=float("nan")), "armature_resistance_ohm"),
        (
            lambda d: d["armature_resistance_ohm"].update(value=-0.1),
            "armature_resistance_ohm: Input should be greater than 0",
        ),
        (
            lambda d: d["forward_efficiency"].update(value=1.2),
            "forward_efficiency: Input should be less than or equal to 1",
        ),
        (lambda d: d["pump_flow_m3_s"].pop("source"), "pump_flow_m3_s: missing 'source'"),
        (lambda d: d["pump_flow_m3_s"].update(value="lots"), "pump_flow_m3_s: Input should be a valid number"),
    ],
)
def test_invalid_values_name_the_field(tmp_path, edit, message):
    path = _write_variant(tmp_path, edit)
    with pytest.raises(ParameterError) as err:
        load_sourced_yaml(path, SteeringParams)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_unknown_presets_and_overrides_are_refused(tmp_path):
    with pytest.raises(ParameterError, match="plant preset 'nope' not found"):
        load_plant_preset("nope")
    with pytest.raises(ParameterError, match="control preset 'nope' not found"):
        load_control_preset("nope")
    bad = tmp_path / "control_bad.yaml"
    bad.write_text("sample_time_s: {value: 0.0, source: x}\n")
    with pytest.raises(ParameterError, match="sample_time_s: Input should be greater than 0"):
        load_sourced_yaml(bad, TrackingConfig)


def test_malformed_yaml_is_one_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("a: {value: 1, source: [unclosed\n")
    with pytest.raises(ParameterError, match="malformed YAML"):
        load_sourced_yaml(path, SteeringParams)
