"""Shared by the install sessions (extension_session.py, legacy_session.py): they run inside
a Blender (the bpy module or Debian's binary), never under pytest, and report through a
JSON file that tests/install/test_install.py reads.

Only the standard library and bpy: the code under test is the *installed* add-on,
reached through its installed module name, never this repository's pcaseg_addon. The test
mesh comes from the repository's bench/creatures.py (numpy and scipy, not part of the add-on).
"""

import json
import os
import sys
import time
import traceback


class Session:
    """Steps with their seconds and errors, written to `out` as JSON at the end."""

    def __init__(self, out):
        self.out = out
        self.t0 = time.time()
        self.report = {"steps": [], "errors": [], "ok": False}

    def step(self, msg):
        line = "%6.2fs %s" % (time.time() - self.t0, msg)
        self.report["steps"].append(line)
        print("install-session:", line, flush=True)

    def fail(self, msg):
        self.report["errors"].append(msg)
        print("install-session: FAILED:", msg, flush=True)

    def check(self, cond, msg):
        if not cond:
            self.fail(msg)
        return bool(cond)

    def write(self):
        self.report["seconds"] = round(time.time() - self.t0, 2)
        self.report["ok"] = not self.report["errors"]
        os.makedirs(os.path.dirname(os.path.abspath(self.out)), exist_ok=True)
        with open(self.out, "w") as fh:
            json.dump(self.report, fh, indent=2, default=str)

    def run(self, body):
        """body(session); any exception becomes an error; then leave at once with 0/1.

        os._exit: bpy 4.2.23 segfaults at interpreter exit once Python classes were
        registered (docs/testing.md); the JSON file is the result, the exit code agrees.
        """
        try:
            body(self)
        except Exception:
            self.fail("exception:\n" + traceback.format_exc())
        self.write()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0 if self.report["ok"] else 1)


def listing(root):
    """Sorted relative paths of every file and directory under root ([] when absent)."""
    found = []
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            found.append(os.path.relpath(os.path.join(dirpath, name), root))
    return sorted(found)


def scipy_origin():
    """(scipy.__file__, [scipy modules loaded from elsewhere]) once scipy is imported, else (None, [])."""
    mod = sys.modules.get("scipy")
    if mod is None:
        return None, []
    base = os.path.dirname(os.path.realpath(mod.__file__))
    elsewhere = []
    for name, m in list(sys.modules.items()):
        if (name == "scipy" or name.startswith("scipy.")) and getattr(m, "__file__", None):
            if not os.path.realpath(m.__file__).startswith(base + os.sep):
                elsewhere.append("%s: %s" % (name, m.__file__))
    return os.path.realpath(mod.__file__), elsewhere


def decompose_creature(session, bpy, package, n_limbs=4, seed=3, resolution=40):
    """Make a creature with bench/creatures.py, run bpy.ops.pcaseg.decompose()."""
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    if repo not in sys.path:
        sys.path.append(repo)  # last: the installed add-on must not be shadowed
    from bench.creatures import make_creature

    creature = make_creature(n_limbs=n_limbs, seed=seed, resolution=resolution)
    mesh = bpy.data.meshes.new("Creature")
    mesh.from_pydata(creature.vertices.tolist(), [], creature.faces.tolist())
    mesh.update()
    obj = bpy.data.objects.new("Creature", mesh)
    bpy.context.scene.collection.objects.link(obj)
    for other in bpy.context.view_layer.objects:
        other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    op_cls = getattr(bpy.types, "PCASEG_OT_decompose", None)
    session.report["operator_module"] = getattr(op_cls, "__module__", None)
    t = time.time()
    result = bpy.ops.pcaseg.decompose()
    session.report["decompose_result"] = sorted(result)
    session.report["decompose_seconds"] = round(time.time() - t, 2)
    attr = mesh.attributes.get("pcaseg_part")
    session.report["faces"] = len(mesh.polygons)
    session.report["true_parts"] = int(creature.n_parts)
    if attr is not None:
        labels = [0] * len(mesh.polygons)
        attr.data.foreach_get("value", labels)
        session.report["parts_found"] = max(labels)
    else:
        session.report["parts_found"] = None
    session.step("decompose: %s, %d faces, %s parts (true %d), %.2f s"
                 % (session.report["decompose_result"], len(mesh.polygons), session.report["parts_found"],
                    creature.n_parts, session.report["decompose_seconds"]))
    return obj
