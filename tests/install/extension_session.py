"""Install the PCASeg extension package as a user would, in a throw-away profile, then remove it.

    PYTHON extension_session.py --package pcaseg-X.Y.Z-linux_x64.zip --repo-dir DIR --out result.json

PYTHON is a Python with the bpy module (4.2+) and numpy but *no* scipy, so that the
only scipy there is the one in the package's wheels. The caller points
BLENDER_USER_RESOURCES (and HOME, TMPDIR) at a temporary directory: the user's real
Blender profile is never read or written. Offline: nothing here needs the network
(Blender's online access stays off).

Steps, each recorded in the JSON report (tests/install/test_install.py checks it):
 1. scipy cannot be imported before the install;
 2. a local user extensions repository in --repo-dir (bpy.ops.preferences.extension_repo_add);
 3. bpy.ops.extensions.package_install_files(filepath=..., repo=..., enable_on_install=True);
 4. the add-on is enabled as bl_ext.<repo>.pcaseg, its operators registered, the wheels
    unpacked into the extensions' site-packages (.local/lib/pythonX.Y/site-packages);
 5. a creature (bench/creatures.py) decomposed with bpy.ops.pcaseg.decompose();
    the scipy the add-on imported for it comes from those wheels, from this Python's wheel
    only (cp311 or cp313, not the other one);
 6. disabled (bpy.ops.preferences.addon_disable): operators and properties gone;
 7. uninstalled (bpy.ops.extensions.package_uninstall): the package directory and the
    unpacked wheels gone;
 8. the repository removed (extension_repo_remove, remove_files=True);
 then a listing of what is left under the user resources directory.
"""

import argparse
import importlib.util
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from session_util import Session, decompose_creature, listing, scipy_origin  # noqa: E402

EXT_ID = "pcaseg"


def main(session, args):
    rep = session.report
    rep["python"] = sys.version.split()[0]
    rep["executable"] = sys.executable
    spec = importlib.util.find_spec("scipy")
    rep["scipy_before"] = getattr(spec, "origin", None)
    if not session.check(spec is None, "this Python can import scipy before the install (%s): the test "
                         "would not show that the package's wheels are used" % rep["scipy_before"]):
        return
    session.step("no scipy in this Python before the install")

    import bpy  # first: it puts Blender's scripts/modules (addon_utils) on sys.path
    import addon_utils

    rep["blender"] = bpy.app.version_string
    rep["online_access"] = bool(getattr(bpy.app, "online_access", False))
    user_resources = os.environ.get("BLENDER_USER_RESOURCES", "")
    rep["user_resources"] = user_resources
    extensions_dir = bpy.utils.user_resource("EXTENSIONS")
    rep["extensions_dir"] = extensions_dir
    session.check(user_resources and os.path.realpath(extensions_dir).startswith(os.path.realpath(user_resources)),
                  "the extensions directory %s is not inside BLENDER_USER_RESOURCES %s"
                  % (extensions_dir, user_resources))
    session.check(not rep["online_access"], "Blender's online access is on")
    session.step("Blender %s, Python %s, extensions in %s" % (rep["blender"], rep["python"], extensions_dir))

    # 2. a local repository
    repos = bpy.context.preferences.extensions.repos
    before = {r.module for r in repos}
    result = bpy.ops.preferences.extension_repo_add(
        name="PCASeg install test", type="LOCAL", use_custom_directory=True, custom_directory=args.repo_dir)
    new = [r for r in repos if r.module not in before]
    if not session.check(result == {"FINISHED"} and len(new) == 1, "extension_repo_add: %s" % result):
        return
    repo = new[0]
    repo_index = list(repos).index(repo)
    rep["repo_module"] = repo.module
    rep["repo_directory"] = repo.directory
    session.step("repository %r (module %s) in %s" % (repo.name, repo.module, repo.directory))

    # 3. install from disk, enable on install
    result = bpy.ops.extensions.package_install_files(
        filepath=args.package, repo=repo.module, enable_on_install=True)
    rep["install_result"] = sorted(result)
    module = "bl_ext.%s.%s" % (repo.module, EXT_ID)
    rep["module"] = module
    pkg_dir = os.path.join(repo.directory, EXT_ID)
    rep["installed_files"] = len(listing(pkg_dir))
    session.step("package_install_files: %s, %d files in %s" % (rep["install_result"], rep["installed_files"],
                                                                 pkg_dir))
    if not session.check(result == {"FINISHED"} and os.path.isdir(pkg_dir), "the package was not installed"):
        return

    # 4. enabled, operators, scipy from the wheels
    enabled = module in bpy.context.preferences.addons
    loaded, loaded_state = addon_utils.check(module)
    rep["enabled"] = bool(enabled and loaded_state)
    session.check(rep["enabled"], "%s is not enabled after install (in prefs: %s, loaded: %s)"
                  % (module, enabled, loaded_state))
    rep["operators_registered"] = hasattr(bpy.types, "PCASEG_OT_decompose")
    session.check(rep["operators_registered"], "PCASEG_OT_decompose is not registered")
    site = os.path.join(extensions_dir, ".local", "lib", "python%d.%d" % sys.version_info[:2], "site-packages")
    rep["wheel_site_packages"] = site
    rep["site_packages_on_path"] = site in sys.path
    rep["wheel_site_contents"] = sorted(os.listdir(site)) if os.path.isdir(site) else None
    session.step("wheels unpacked into %s: %s" % (site, rep["wheel_site_contents"]))
    # 5. decompose; the add-on imports scipy itself (lazily, in its core), not this script
    decompose_creature(session, bpy, module)
    session.check(rep["decompose_result"] == ["FINISHED"], "decompose: %s" % rep["decompose_result"])
    session.check(str(rep.get("operator_module", "")).startswith(module + "."),
                  "the operator comes from %s, not from the installed %s" % (rep.get("operator_module"), module))
    origin, elsewhere = scipy_origin()
    if not session.check(origin, "the add-on decomposed without importing scipy"):
        return
    scipy = sys.modules["scipy"]
    rep["scipy_file"] = origin
    rep["scipy_version"] = scipy.__version__
    rep["numpy_version"] = sys.modules["numpy"].__version__ if "numpy" in sys.modules else None
    rep["scipy_modules_elsewhere"] = elsewhere
    session.check(origin.startswith(os.path.realpath(site) + os.sep),
                  "scipy comes from %s, not from the extension's wheels in %s" % (origin, site))
    session.check(not elsewhere, "scipy modules from elsewhere: %s" % elsewhere)
    wheel_tags = []
    for entry in rep["wheel_site_contents"] or []:
        if entry.startswith("scipy-") and entry.endswith(".dist-info"):
            with open(os.path.join(site, entry, "WHEEL")) as fh:
                wheel_tags += [line.split(":", 1)[1].strip() for line in fh if line.startswith("Tag:")]
    rep["scipy_wheel_tags"] = wheel_tags
    session.step("the add-on's scipy: %s from %s (wheel tags %s)" % (scipy.__version__, origin, wheel_tags))

    # 6. disable
    result = bpy.ops.preferences.addon_disable(module=module)
    rep["disable_result"] = sorted(result)
    rep["disabled"] = module not in bpy.context.preferences.addons
    rep["operators_after_disable"] = hasattr(bpy.types, "PCASEG_OT_decompose")
    rep["object_property_after_disable"] = hasattr(bpy.types.Object, "pcaseg")
    rep["wheel_site_after_disable"] = sorted(os.listdir(site)) if os.path.isdir(site) else None
    session.step("addon_disable: %s; operators registered: %s; wheels dir: %s"
                 % (rep["disable_result"], rep["operators_after_disable"], rep["wheel_site_after_disable"]))
    session.check(rep["disabled"] and not rep["operators_after_disable"] and not rep["object_property_after_disable"],
                  "still registered after disabling")

    # 7. uninstall
    result = bpy.ops.extensions.package_uninstall(repo_index=repo_index, pkg_id=EXT_ID)
    rep["uninstall_result"] = sorted(result)
    rep["package_dir_after_uninstall"] = os.path.exists(pkg_dir)
    rep["wheel_site_after_uninstall"] = sorted(os.listdir(site)) if os.path.isdir(site) else None
    rep["repo_after_uninstall"] = listing(repo.directory)
    session.step("package_uninstall: %s; package dir exists: %s; wheels dir: %s; repository: %s"
                 % (rep["uninstall_result"], rep["package_dir_after_uninstall"], rep["wheel_site_after_uninstall"],
                    rep["repo_after_uninstall"]))

    # 8. remove the repository and its files
    repo_dir = repo.directory
    result = bpy.ops.preferences.extension_repo_remove(index=repo_index, remove_files=True)
    rep["repo_remove_result"] = sorted(result)
    rep["repo_dir_after_remove"] = os.path.exists(repo_dir)
    rep["repos_after"] = [r.module for r in bpy.context.preferences.extensions.repos]
    rep["left_in_user_resources"] = listing(user_resources)
    session.step("extension_repo_remove: %s; repository directory exists: %s"
                 % (rep["repo_remove_result"], rep["repo_dir_after_remove"]))
    session.step("left under BLENDER_USER_RESOURCES: %s" % rep["left_in_user_resources"])


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--package", required=True)
    ap.add_argument("--repo-dir", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    s = Session(args.out)
    s.run(lambda session: main(session, args))
