"""The batch report's JSON Schema (report_schema.json) and a small validator for it.

    from pcaseg_addon import report_schema
    errors = report_schema.validate(json.load(open("cow.json")))   # [] when valid

The validator understands the part of JSON Schema (2020-12) that report_schema.json
uses: type, const, enum, pattern, minLength, minimum, maximum, required, properties,
additionalProperties, items, minItems, maxItems and local $ref ("#/$defs/..."); any
other keyword in a schema is an error, so the schema cannot silently ask for more
than is checked. Annotations ($schema, $id, title, description) are ignored.
No bpy, no third-party package: it runs in every Blender and in plain Python.
"""

import json
import os
import re

try:
    from .parameters import CLI, PARAMETERS
except ImportError:  # run as a script: python3 pcaseg_addon/report_schema.py
    from parameters import CLI, PARAMETERS

SCHEMA_PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "report_schema.json")
ANNOTATIONS = {"$schema", "$id", "title", "description", "$defs"}
KEYWORDS = {"type", "const", "enum", "pattern", "minLength", "minimum", "maximum", "required",
            "properties", "additionalProperties", "items", "minItems", "maxItems", "$ref"}


def load():
    """The report schema as a dict, its parameters and overrides made from the table in
    parameters.py (report_schema.json holds the same, for other validators; a test keeps
    the file in step)."""
    with open(SCHEMA_PATH, encoding="utf-8") as fh:
        schema = json.load(fh)
    schema["$defs"].update(parameter_defs())
    return schema


def write_parameter_defs(path=SCHEMA_PATH):
    """Rewrite the "overrides" and "parameters" definitions of report_schema.json from the
    table (after a parameter was added): ``python3 pcaseg_addon/report_schema.py --update``."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    start, end = text.index('    "overrides": {\n'), text.index('    "part": {\n')
    blocks = []
    for name, definition in parameter_defs().items():
        lines = []
        for key, value in definition.items():
            if key == "properties":
                inner = ",\n".join(f'        "{k}": {json.dumps(v)}' for k, v in value.items())
                lines.append(f'      "properties": {{\n{inner}\n      }}')
            else:
                lines.append(f'      "{key}": {json.dumps(value)}')
        blocks.append(f'    "{name}": {{\n' + ",\n".join(lines) + "\n    },\n")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text[:start] + "".join(blocks) + text[end:])


def parameter_defs():
    """The schema's "parameters" and "overrides" definitions, from the parameter table."""
    def value(p):
        if p.choices:
            return {"enum": [c[0] for c in p.choices]}
        if p.type is bool:
            return {"type": "boolean"}
        if p.type is float and (p.low, p.high) == (0.0, 1.0):
            return {"$ref": "#/$defs/fraction"}
        bounds = {k: v for k, v in (("minimum", p.low), ("maximum", p.high)) if v is not None}
        return {"type": "integer" if p.type is int else "number", **bounds}

    return {
        "overrides": {"type": "object", "additionalProperties": False,
                      "properties": {p.name: value(p) for p in CLI}},
        "parameters": {
            "description": "Every parameter the core ran with (the preset's values with the "
                           "object's settings and the overrides applied).",
            "type": "object", "required": [p.name for p in PARAMETERS], "additionalProperties": False,
            "properties": {p.name: value(p) for p in PARAMETERS}},
    }


def _is_type(value, name):
    if name == "null":
        return value is None
    if name == "boolean":
        return isinstance(value, bool)
    if name == "integer":
        return (isinstance(value, int) and not isinstance(value, bool)) or (
            isinstance(value, float) and value.is_integer())
    if name == "number":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if name == "string":
        return isinstance(value, str)
    if name == "array":
        return isinstance(value, list)
    if name == "object":
        return isinstance(value, dict)
    raise ValueError(f"unknown type {name!r} in the schema")


def _resolve(root, ref):
    if not ref.startswith("#/"):
        raise ValueError(f"only local $ref are supported, got {ref!r}")
    node = root
    for key in ref[2:].split("/"):
        node = node[key.replace("~1", "/").replace("~0", "~")]
    return node


def _check(value, schema, root, path, errors):
    unknown = set(schema) - KEYWORDS - ANNOTATIONS
    if unknown:
        raise ValueError(f"schema at {path or '/'} uses unsupported keywords: {sorted(unknown)}")
    where = path or "/"
    if "$ref" in schema:
        _check(value, _resolve(root, schema["$ref"]), root, path, errors)
    if "type" in schema:
        types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if not any(_is_type(value, t) for t in types):
            errors.append(f"{where}: {value!r} is not of type {' or '.join(types)}")
            return
    if "const" in schema and value != schema["const"]:
        errors.append(f"{where}: {value!r} is not {schema['const']!r}")
    if "enum" in schema and value not in schema["enum"]:
        errors.append(f"{where}: {value!r} is not one of {schema['enum']}")
    if isinstance(value, str):
        if "pattern" in schema and not re.search(schema["pattern"], value):
            errors.append(f"{where}: {value!r} does not match {schema['pattern']!r}")
        if "minLength" in schema and len(value) < schema["minLength"]:
            errors.append(f"{where}: {value!r} is shorter than {schema['minLength']}")
    if _is_type(value, "number"):
        if "minimum" in schema and value < schema["minimum"]:
            errors.append(f"{where}: {value!r} is less than the minimum {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            errors.append(f"{where}: {value!r} is more than the maximum {schema['maximum']}")
    if isinstance(value, dict):
        for key in schema.get("required", ()):
            if key not in value:
                errors.append(f"{where}: {key!r} is missing")
        properties = schema.get("properties", {})
        extra = schema.get("additionalProperties", True)
        for key, item in value.items():
            if key in properties:
                _check(item, properties[key], root, f"{path}/{key}", errors)
            elif extra is False:
                errors.append(f"{where}: {key!r} is not in the schema")
            elif isinstance(extra, dict):
                _check(item, extra, root, f"{path}/{key}", errors)
    if isinstance(value, list):
        if "minItems" in schema and len(value) < schema["minItems"]:
            errors.append(f"{where}: {len(value)} items, fewer than {schema['minItems']}")
        if "maxItems" in schema and len(value) > schema["maxItems"]:
            errors.append(f"{where}: {len(value)} items, more than {schema['maxItems']}")
        if "items" in schema:
            for i, item in enumerate(value):
                _check(item, schema["items"], root, f"{path}/{i}", errors)


def validate(document, schema=None):
    """Every way `document` breaks `schema` (default: the report schema), as readable
    lines with a JSON-pointer-like path; [] when it is valid."""
    schema = load() if schema is None else schema
    errors = []
    _check(document, schema, schema, "", errors)
    return errors


def consistency(document):
    """Checks a schema cannot express: parts labelled 0..n_parts, face counts adding up,
    tree nodes numbered 0..n with every parent before its children."""
    errors = []
    for i, obj in enumerate(document.get("objects", [])):
        labels = [p.get("label") for p in obj.get("parts", [])]
        if labels != list(range(obj.get("n_parts", -1) + 1)):
            errors.append(f"/objects/{i}: part labels {labels} are not 0..n_parts")
        if sum(p.get("n_faces", 0) for p in obj.get("parts", [])) != obj.get("n_faces"):
            errors.append(f"/objects/{i}: the parts' faces do not add up to n_faces")
        share = sum(p.get("area_fraction", 0) for p in obj.get("parts", []))
        if abs(share - 1) > 1e-6:
            errors.append(f"/objects/{i}: the parts' area fractions add up to {share}, not 1")
        tree = obj.get("tree", [])
        nodes = [n.get("node") for n in tree]
        if nodes != list(range(len(tree))) or len(tree) < len(labels):
            errors.append(f"/objects/{i}: tree nodes {nodes} are not 0..n, the parts first")
        for n in tree:
            parent, node = n.get("parent", -1), n.get("node", 0)
            if (node == 0) != (parent == -1) or not -1 <= parent < max(node, 1) \
                    or (node > 0 and (n.get("joint") is None
                                      or n.get("level") != tree[parent].get("level", 0) + 1)):
                errors.append(f"/objects/{i}/tree/{node}: parent {parent}, level or joint "
                              "do not fit the tree")
    return errors


if __name__ == "__main__":  # python3 pcaseg_addon/report_schema.py [--update] REPORT.json ...
    import sys

    if sys.argv[1:] == ["--update"]:
        write_parameter_defs()
        sys.exit(0)
    status = 0
    for name in sys.argv[1:]:
        with open(name, encoding="utf-8") as fh:
            doc = json.load(fh)
        problems = validate(doc) + consistency(doc)
        for line in problems:
            print(f"{name}: {line}")
        status |= bool(problems)
        if not problems:
            print(f"{name}: valid")
    sys.exit(status)
