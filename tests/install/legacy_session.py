"""Install the legacy PCASeg add-on zip in Blender 3.4 - 4.1 as a user would, then remove it.

    blender -b --factory-startup --python-exit-code 1 --python legacy_session.py -- \
        --package pcaseg-X.Y.Z-legacy.zip --out result.json

The caller points BLENDER_USER_SCRIPTS / BLENDER_USER_CONFIG / BLENDER_USER_RESOURCES
(and HOME, TMPDIR) at a temporary directory. Offline. There is no wheel mechanism
before Blender 4.2: scipy must come from the Blender's own Python (Debian's Blender
runs the system python3, where python3-scipy provides it; docs/install.md says how
to get it into Blender's bundled Python elsewhere).

Steps, recorded in the JSON report (tests/install/test_install.py checks it):
 1. bpy.ops.preferences.addon_install(filepath=ZIP): the folder lands in the user
    scripts' addons/;
 2. bpy.ops.preferences.addon_enable(module="pcaseg"); operators registered; where scipy
    comes from;
 3. a creature (bench/creatures.py) decomposed with bpy.ops.pcaseg.decompose();
 4. addon_disable, then addon_remove: the folder is gone;
 then a listing of what is left in the user scripts directory.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from session_util import Session, decompose_creature, listing, scipy_origin  # noqa: E402

MODULE = "pcaseg"


def main(session, args):
    import addon_utils
    import bpy

    rep = session.report
    rep["blender"] = bpy.app.version_string
    rep["python"] = sys.version.split()[0]
    scripts = bpy.utils.user_resource("SCRIPTS")
    rep["user_scripts"] = scripts
    env_scripts = os.environ.get("BLENDER_USER_SCRIPTS", "")
    session.check(env_scripts and os.path.realpath(scripts).startswith(os.path.realpath(env_scripts)),
                  "user scripts %s are not in BLENDER_USER_SCRIPTS %s" % (scripts, env_scripts))
    addons_dir = os.path.join(scripts, "addons")
    rep["addons_before"] = listing(addons_dir)
    session.step("Blender %s, Python %s, user scripts in %s" % (rep["blender"], rep["python"], scripts))

    result = bpy.ops.preferences.addon_install(filepath=args.package, overwrite=True)
    rep["install_result"] = sorted(result)
    target = os.path.join(addons_dir, MODULE)
    rep["installed_files"] = len(listing(target))
    rep["manifest_installed"] = os.path.exists(os.path.join(target, "blender_manifest.toml"))
    session.step("addon_install: %s, %d files in %s" % (rep["install_result"], rep["installed_files"], target))
    if not session.check(result == {"FINISHED"} and os.path.isfile(os.path.join(target, "__init__.py")),
                         "the add-on was not installed into %s" % target):
        return

    mod_info = [m for m in addon_utils.modules(refresh=True) if m.__name__ == MODULE]
    rep["bl_info_version"] = ".".join(map(str, mod_info[0].bl_info["version"])) if mod_info else None
    result = bpy.ops.preferences.addon_enable(module=MODULE)
    rep["enable_result"] = sorted(result)
    loaded_default, loaded_state = addon_utils.check(MODULE)
    rep["enabled"] = bool(loaded_state) and MODULE in bpy.context.preferences.addons
    rep["module_file"] = getattr(sys.modules.get(MODULE), "__file__", None)
    session.check(rep["enabled"], "addon_enable(%r): %s, not enabled" % (MODULE, rep["enable_result"]))
    session.check(str(rep["module_file"]).startswith(os.path.realpath(target)) or
                  str(rep["module_file"]).startswith(target),
                  "the enabled module is %s, not the installed copy in %s" % (rep["module_file"], target))
    rep["operators_registered"] = hasattr(bpy.types, "PCASEG_OT_decompose")
    session.step("addon_enable: %s; module %s" % (rep["enable_result"], rep["module_file"]))

    decompose_creature(session, bpy, MODULE)
    session.check(rep["decompose_result"] == ["FINISHED"], "decompose: %s" % rep["decompose_result"])
    session.check(str(rep.get("operator_module", "")).startswith(MODULE + "."),
                  "the operator comes from %s, not from the installed %s" % (rep.get("operator_module"), MODULE))
    # the scipy the add-on imported for that (lazily, in its core)
    rep["scipy_file"], rep["scipy_modules_elsewhere"] = scipy_origin()
    rep["scipy_version"] = getattr(sys.modules.get("scipy"), "__version__", None)
    session.step("the add-on's scipy: %s from %s" % (rep["scipy_version"], rep["scipy_file"]))

    result = bpy.ops.preferences.addon_disable(module=MODULE)
    rep["disable_result"] = sorted(result)
    rep["operators_after_disable"] = hasattr(bpy.types, "PCASEG_OT_decompose")
    rep["object_property_after_disable"] = hasattr(bpy.types.Object, "pcaseg")
    rep["disabled"] = MODULE not in bpy.context.preferences.addons
    session.step("addon_disable: %s; operators registered: %s" % (rep["disable_result"],
                                                                   rep["operators_after_disable"]))
    session.check(rep["disabled"] and not rep["operators_after_disable"] and not rep["object_property_after_disable"],
                  "still registered after disabling")

    # Blender < 4.2's addon_remove ends with context.area.tag_redraw(): give it an area
    # (blender -b has the startup file's screens, but no area in the context).
    area = next((a for w in bpy.context.window_manager.windows for a in w.screen.areas), None)
    if area is not None and hasattr(bpy.context, "temp_override"):
        with bpy.context.temp_override(window=bpy.context.window_manager.windows[0], area=area):
            result = bpy.ops.preferences.addon_remove(module=MODULE)
    else:
        result = bpy.ops.preferences.addon_remove(module=MODULE)
    rep["remove_result"] = sorted(result)
    rep["installed_after_remove"] = os.path.exists(target)
    rep["left_in_user_scripts"] = listing(scripts)
    session.step("addon_remove: %s; %s exists: %s" % (rep["remove_result"], target, rep["installed_after_remove"]))
    session.step("left under the user scripts directory: %s" % rep["left_in_user_scripts"])


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser(prog="legacy_session.py")
    ap.add_argument("--package", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    s = Session(args.out)
    s.run(lambda session: main(session, args))
