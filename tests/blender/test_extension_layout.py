"""PCASeg works under any package name, as Blender 4.2+ installs it (bl_ext.<repo>.pcaseg),
and with parameters at their limits."""

import importlib
import shutil
import sys

import pytest

from conftest import bpy, limbs_object


def test_works_as_an_extension_package_under_another_name(addon, tmp_path):
    from pcaseg_addon import blender_registration

    root = tmp_path / "bl_ext_test"
    root.mkdir()
    (root / "__init__.py").write_text("")
    shutil.copytree(addon.__path__[0], root / "pcaseg",
                    ignore=shutil.ignore_patterns("__pycache__"))
    sys.path.insert(0, str(tmp_path))
    addon.unregister()
    ext = importlib.import_module("bl_ext_test.pcaseg")
    try:
        ext.register()
        obj = limbs_object()
        assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
        assert len(obj.pcaseg.parts) == 5
        batch = importlib.import_module("bl_ext_test.pcaseg.blender.batch")
        assert batch.main(["--object", obj.name, "--iterations", "10"]) == 0
        assert "bl_ext_test.pcaseg.core" in sys.modules
        assert bpy.types.PCASEG_OT_decompose.__module__.startswith("bl_ext_test.pcaseg.")
        ext.unregister()
        assert not hasattr(bpy.types.Object, "pcaseg")
    finally:
        sys.path.remove(str(tmp_path))
        for name in [n for n in sys.modules if n.startswith("bl_ext_test")]:
            del sys.modules[name]
        if not blender_registration.is_registered():
            addon.register()


@pytest.mark.parametrize("params", [
    dict(delta=0.0), dict(delta=1.0), dict(iterations=0), dict(iterations=10000),
    dict(lam=0.0), dict(lam=1.0), dict(n_base=100000), dict(persistence=1.0),
])
def test_parameters_at_their_limits(addon, params):
    from pcaseg_addon.blender import decompose_object

    obj = limbs_object()
    result = decompose_object(obj, **params)
    assert obj.pcaseg.has_result and len(result.labels) == len(obj.data.polygons)
