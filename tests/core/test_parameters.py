"""The parameter table: presets, the one range check, the command line and the report
schema made from it."""

import argparse
import json

import pytest

from pcaseg_addon import parameters, report_schema
from pcaseg_addon.parameters import PARAMETERS, ParameterError, check, resolve


def test_every_row_is_complete():
    for p in PARAMETERS:
        assert p.type in (float, int, bool, str), p.name
        assert p.default is not None or set(p.presets) == {"default", "paper"}, p.name
        if p.in_panel:
            assert p.tooltip and p.flag, p.name
        if p.type is str:
            assert p.choices, p.name


def test_resolve_fills_defaults_and_preset_values():
    params = resolve(preset="paper", delta=0.25, persistence=None)
    assert params["delta"] == 0.25 and params["iterations"] == 100
    assert params["persistence"] == 0.08 and params["cut"] == "zero"
    assert set(params) == {p.name for p in PARAMETERS}
    assert resolve()["preset"] == "default" and resolve()["persistence"] == 0.10
    assert isinstance(resolve(iterations=5.0)["iterations"], int)


@pytest.mark.parametrize("values, words", [
    (dict(delta=1.5), "Smoothing Step δ (delta, --delta) must be between 0 and 1, got 1.5."),
    (dict(iterations=2.5), "Iterations (iterations, --iterations) must be a whole number between 0 and 10000"),
    (dict(n_base=0), "Base Patches (n_base, --base-patches) must be a whole number at least 1, got 0."),
    (dict(lam=float("nan")), "Coordinate Weight λ (lam, --lambda) must be between 0 and 1, got nan."),
    (dict(preset="x"), "Preset (preset, --preset) must be one of 'default', 'paper', got 'x'."),
    (dict(cut="x"), "cut must be one of 'neck', 'merge', 'zero', got 'x'."),
    (dict(band_width="wide"), "band_width must be a number, got 'wide'."),
])
def test_one_message_names_the_parameter(values, words):
    with pytest.raises(ParameterError) as info:
        check(values)
    assert words in str(info.value)


def test_unknown_options_are_type_errors():
    with pytest.raises(TypeError, match="unexpected option 'colour'"):
        check(dict(colour=1))


def test_command_line_round_trip():
    parser = argparse.ArgumentParser()
    parameters.add_arguments(parser)
    args = parser.parse_args(["--delta", "0.3", "--lambda", "0.25", "--preset", "paper",
                              "--base-patches", "64", "--no-boundary-cleanup"])
    given = parameters.given(args)
    assert given == dict(delta=0.3, lam=0.25, preset="paper", n_base=64, boundary_cleanup=False)
    again = parameters.given(parser.parse_args(parameters.to_argv(given)))
    assert again == given
    assert parameters.given(parser.parse_args([])) == {}
    text = parser.format_help()
    for p in parameters.CLI:
        assert p.flag in text


def test_the_schema_file_matches_the_table():
    with open(report_schema.SCHEMA_PATH, encoding="utf-8") as fh:
        written = json.load(fh)["$defs"]
    for name, generated in report_schema.parameter_defs().items():
        assert written[name] == generated, (f"report_schema.json's {name} differ from parameters.py: "
                                            "python3 pcaseg_addon/report_schema.py --update")


def test_updating_the_schema_file_rewrites_only_those_definitions(tmp_path):
    copy = tmp_path / "schema.json"
    original = open(report_schema.SCHEMA_PATH, encoding="utf-8").read()
    copy.write_text(original.replace('"minimum": 0, "maximum": 10000', '"minimum": 3'), encoding="utf-8")
    report_schema.write_parameter_defs(str(copy))
    assert copy.read_text(encoding="utf-8") == original
