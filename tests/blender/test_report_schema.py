"""The batch report against its JSON Schema (pcaseg_addon/report_schema.json), and the
small validator itself."""

import copy
import json

import pytest

from conftest import bpy

from pcaseg_addon import report_schema
from test_batch_folder import creature_off


def _main(*argv):
    from pcaseg_addon.blender import batch

    return batch.main([str(a) for a in argv])


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    import pcaseg_addon
    from pcaseg_addon import blender_registration

    bpy.ops.wm.read_factory_settings(use_empty=True)
    if not blender_registration.is_registered():
        pcaseg_addon.register()
    folder = tmp_path_factory.mktemp("schema")
    path = folder / "creature.off"
    creature_off(path, 4, 2)
    out = folder / "creature.json"
    assert _main("--input", path, "--json", out, "--delta", 0.4, "--no-boundary-cleanup") == 0
    return json.load(open(out))


def test_batch_report_follows_the_schema(report):
    assert report_schema.validate(report) == []
    assert report_schema.consistency(report) == []
    assert report["report_version"] == 1 and report["blender_version"] == bpy.app.version_string
    assert report["input"].endswith("creature.off")
    assert report["overrides"] == {"delta": 0.4, "boundary_cleanup": False}
    [obj] = report["objects"]
    assert obj["parameters"]["delta"] == 0.4 and obj["parameters"]["boundary_cleanup"] is False
    assert obj["n_parts"] == 4 and len(obj["parts"]) == 5


def test_report_of_a_blend_has_no_input(addon, tmp_path):
    from conftest import limbs_object

    limbs_object("A")
    blend = tmp_path / "a.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    out = tmp_path / "a.json"
    assert _main("--blend", blend, "--json", out, "--iterations", 30) == 0
    doc = json.load(open(out))
    assert doc["input"] is None
    assert report_schema.validate(doc) == [] and report_schema.consistency(doc) == []


@pytest.mark.parametrize("change, words", [
    (lambda d: d.pop("pcaseg_version"), "'pcaseg_version' is missing"),
    (lambda d: d.update(report_version=2), "/report_version: 2 is not 1"),
    (lambda d: d.update(surprise=1), "'surprise' is not in the schema"),
    (lambda d: d["objects"][0].update(n_faces="many"), "/objects/0/n_faces: 'many' is not of type integer"),
    (lambda d: d["objects"][0]["parts"][1].update(area_fraction=1.5), "/objects/0/parts/1/area_fraction: 1.5 is more"),
    (lambda d: d["objects"][0]["parameters"].update(preset="fast"), "/objects/0/parameters/preset: 'fast' is not one of"),
    (lambda d: d["objects"][0]["stage_seconds"].pop("pca"), "/objects/0/stage_seconds: 'pca' is missing"),
    (lambda d: d["objects"][0].update(n_parts=True), "is not of type integer"),
    (lambda d: d.update(objects=[]), "/objects: 0 items, fewer than 1"),
    (lambda d: d.update(blender_version="four"), "does not match"),
    (lambda d: d["objects"][0]["messages"].append(3), "/objects/0/messages/0: 3 is not of type string"),
])
def test_validator_finds_what_is_wrong(report, change, words):
    doc = copy.deepcopy(report)
    change(doc)
    errors = report_schema.validate(doc)
    assert any(words in e for e in errors), errors


def test_consistency_checks(report):
    doc = copy.deepcopy(report)
    doc["objects"][0]["parts"][2]["n_faces"] += 1
    doc["objects"][0]["n_parts"] = 3
    errors = report_schema.consistency(doc)
    assert len(errors) == 2 and "labels" in errors[0] and "add up to n_faces" in errors[1]


def test_validator_refuses_keywords_it_does_not_check():
    with pytest.raises(ValueError, match="unsupported keywords"):
        report_schema.validate(1, {"type": "integer", "multipleOf": 2})
    assert report_schema.validate(3.0, {"type": "integer"}) == []
    assert report_schema.validate(None, {"type": ["string", "null"]}) == []


def test_schema_file_is_valid_json_schema_where_jsonschema_exists(report):
    jsonschema = pytest.importorskip("jsonschema", reason="jsonschema is not installed here "
                                     "(the in-repo validator covers the tests)")
    schema = report_schema.load()
    validator = getattr(jsonschema, "Draft202012Validator", None)
    if validator is None:
        pytest.skip(f"jsonschema {getattr(jsonschema, '__version__', '?')} predates draft 2020-12")
    validator.check_schema(schema)
    validator(schema).validate(report)
