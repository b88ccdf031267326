"""PCASeg without the user interface: decompose mesh files or the meshes of a .blend.

    blender -b [FILE.blend] -P pcaseg_addon/batch.py -- [options]
    blender -c pcaseg [options]          (Blender 4.2+, with the extension enabled)

From a script, with the add-on registered (``pcaseg_addon.register()``; the -P entry
script does that): ``pcaseg_addon.blender.batch.main(["--input", "cow.off"])`` returns
the exit code. Errors are one line on stderr and a non-zero exit code:
2 for a bad option or path, 1 when the work itself fails.
"""

import argparse
import json
import os
import sys

import bpy

from .. import parameters, psb_io
from . import batch_folder, files, mesh_data, run


class BatchError(Exception):
    """A problem with the command line, reported as one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise BatchError(message)


def _parser():
    p = _Parser(
        prog="pcaseg",
        description="Split meshes into a main body and salient parts (PCA-based mesh "
                    "decomposition) and write the results.",
        epilog="Run as:  blender -b [FILE.blend] -P pcaseg_addon/batch.py -- [options]  "
               "or, on Blender 4.2+ with the extension enabled:  blender -c pcaseg [options]. "
               "Without --input or --object every mesh of the open .blend is decomposed.")
    src = p.add_argument_group("input")
    src.add_argument("--input", metavar="MESH", help="a mesh file to decompose, read by this Blender's "
                     f"own importer ({', '.join(files.readable())}); its meshes are added to the "
                     "scene; or a folder of them (see below)")
    src.add_argument("--blend", metavar="FILE.blend", help="open this .blend first "
                     "(the same as giving it before -P)")
    src.add_argument("--object", metavar="NAME", action="append", default=[],
                     help="decompose this object of the .blend (repeat for several); "
                          "default: every mesh object")
    out = p.add_argument_group("output")
    out.add_argument("--output", metavar="OUT.blend", help="save the .blend with the results")
    out.add_argument("--export", metavar="FILE", help="write the scene with Blender's exporter for "
                     f"FILE's extension ({', '.join(files.writable())}); one material per part "
                     "(README: what each format keeps)")
    out.add_argument("--seg", metavar="OUT.seg", help="one label per line per face, in the input's "
                     "face order (0 = body); needs exactly one mesh")
    out.add_argument("--json", metavar="REPORT.json", help="a report: parameters, parts, explained "
                     "variance, seconds per stage, versions")
    out.add_argument("--preview", metavar="OUT.png", help="Workbench renders coloured by part (front, side, "
                     "top, three-quarter views) tiled into one PNG")
    out.add_argument("--armature", action="store_true",
                     help="also build PCASeg's armature with smooth skin weights (as the "
                          "Create Armature button)")
    out.add_argument("--plots", metavar="DIR", help="write <object>_pca.png (faces on PC1 x PC2 and "
                     "PC1 x PC3) and <object>_protrusion.png (histogram) into this folder")
    parameters.add_arguments(p)
    batch_folder.add_options(p)
    return p


def _check(args):
    def readable(path, what):
        if not os.path.isfile(path):
            raise BatchError(f"{what} {path!r} does not exist or is not a file")

    def writable(path, option, ext):
        if ext and not path.lower().endswith(ext):
            raise BatchError(f"{option} {path!r} must end in {ext}")
        batch_folder.make_folder(os.path.dirname(os.path.abspath(path)), f"{option} {path!r}", BatchError)

    if args.input:
        readable(args.input, "--input")
        if args.object:
            raise BatchError("use --input or --object, not both")
        files.check_readable(args.input)
    if args.blend:
        readable(args.blend, "--blend")
    for option, path, ext in (("--output", args.output, ".blend"), ("--seg", args.seg, None),
                              ("--json", args.json, ".json"), ("--preview", args.preview, ".png"),
                              ("--export", args.export, None)):
        if path:
            writable(path, option, ext)
    if args.export:
        files.check_writable(args.export)
    if args.plots:
        batch_folder.make_folder(os.path.abspath(args.plots), f"--plots {args.plots!r}", BatchError)


def main(argv=None):
    """Run the batch command with `argv` (default: the arguments after Blender's --)."""
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        args = _parser().parse_args(argv)
        parameters.check(parameters.given(args))
        if args.input and os.path.isdir(args.input):
            return batch_folder.main(args)
        if batch_folder.file_mode_error(args):
            raise BatchError(batch_folder.file_mode_error(args))
        _check(args)
    except (BatchError, parameters.ParameterError, files.FileError) as exc:
        print(f"pcaseg: error: {str(exc).rstrip('.')} (see --help)", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return exc.code or 0
    try:
        return _run(args)
    except (BatchError, ValueError, OSError, RuntimeError, files.FileError) as exc:  # MeshError is a ValueError
        print(f"pcaseg: error: {exc}", file=sys.stderr)
        return 1


def cli_command(argv):
    """Handler of `blender -c pcaseg` (bpy.utils.register_cli_command)."""
    return main(list(argv))


def _inputs(args, overrides):
    """The Decompositions of this run: the --input file's meshes, else the .blend's."""
    if args.input and args.input.lower().endswith(".off"):
        arrays = mesh_data.MeshArrays.of_faces(*psb_io.read_off(args.input))
        obj, kept = mesh_data.new_object(os.path.splitext(os.path.basename(args.input))[0], arrays)
        # The core gets the file's own numbers (float64, every face), the object what it holds.
        return [run.Decomposition(obj, overrides, arrays=arrays, kept=kept)]
    if args.input:
        objects = files.import_meshes(args.input)
        if not objects:
            raise BatchError(f"{os.path.basename(args.input)} holds no mesh")
        bad = [reason for reason in map(run.why_not_decomposable, objects) if reason]
        if bad:
            raise BatchError(bad[0])
    else:
        objects = _objects(args.object)
    return [run.Decomposition(obj, overrides) for obj in objects]


def _run(args):
    if not hasattr(bpy.types.Object, "pcaseg"):
        raise BatchError("PCASeg is not registered in this Blender: enable the add-on, or "
                         "call pcaseg_addon.register() before batch.main()")
    source = args.input
    if (args.input or "").lower().endswith(".blend"):
        args.blend, args.input = args.input, None  # a .blend is opened, not imported
    if args.blend:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
    overrides = parameters.given(args)
    before = {o.name for o in bpy.data.objects}  # what this run did not make
    jobs = _inputs(args, overrides)
    if args.armature:
        for job in jobs:
            job.outputs = set(job.outputs) | {"armature"}
    if args.seg and len(jobs) != 1:
        raise BatchError(f"--seg needs exactly one mesh, but {len(jobs)} would be decomposed; "
                         "choose one with --object")
    done = []  # (object, result, seconds)
    for job in jobs:
        job.run()
        done.append((job.obj, job.write(), job.seconds))

    for obj, result, seconds in done:
        print(run.summary(obj, result, seconds))
        for message in result.messages:
            print(f"  {message}")
    if args.seg:
        psb_io.write_seg(args.seg, done[0][1].labels)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(report(done, overrides, source=source), fh, indent=2)
    if args.plots:
        from . import images

        for obj, result, _ in done:
            for kind, canvas in images.canvases(result).items():
                path = os.path.join(args.plots, f"{bpy.path.clean_name(obj.name)}_{kind}.png")
                images.save_png(canvas, os.path.abspath(path))
    if args.preview:
        from . import preview

        preview.render_views([obj for obj, _, _ in done], os.path.abspath(args.preview))
    if args.export:
        files.export_scene(args.export)
    if args.output:
        if source and not source.lower().endswith(".blend"):
            made = [o for o in bpy.context.scene.objects if o.name not in before]  # meshes, armatures
            save_new_blend(os.path.abspath(args.output), made, os.path.splitext(os.path.basename(source))[0])
        else:
            bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.output), check_existing=False,
                                        copy=True)
    for option in ("seg", "json", "preview", "plots", "export", "output"):
        if getattr(args, option):
            print(f"wrote {getattr(args, option)}")
    return 0


def save_new_blend(path, objects, scene_name):
    """A .blend of a scene holding only `objects` (with their meshes, materials, armatures):
    what a mesh-file input becomes, without the startup file's Cube, Camera and Light."""
    scene = bpy.data.scenes.new(scene_name)
    try:
        for obj in objects:
            scene.collection.objects.link(obj)
        bpy.data.libraries.write(path, {scene}, fake_user=False)
    finally:
        bpy.data.scenes.remove(scene)


def _objects(names):
    if names:
        objects = []
        for name in names:
            obj = bpy.data.objects.get(name)
            if obj is None:
                meshes = ", ".join(o.name for o in bpy.data.objects if o.type == "MESH") or "none"
                raise BatchError(f"no object named {name!r} (meshes in this file: {meshes})")
            reason = run.why_not_decomposable(obj)
            if reason:
                raise BatchError(reason)
            objects.append(obj)
        return objects
    objects = [o for o in bpy.data.objects if o.type == "MESH" and run.why_not_decomposable(o) is None]
    if not objects:
        raise BatchError("no mesh to decompose: open a .blend with meshes, or give --input")
    return objects


def tree_report(obj, result):
    """The part tree's nodes: names as in Blender, parent, level, faces (with sub-parts),
    and the joint (the ring where the node meets its parent; none for the body)."""
    nodes = [{"node": int(part.label), "name": part.name, "parent": int(part.parent),
              "level": int(part.level), "n_faces": int(part.n_faces),
              "area_fraction": float(part.area_fraction), "joint": None}
             for part in obj.pcaseg.parts]
    for joint in getattr(result, "joints", None) or []:
        if joint.node < len(nodes):
            nodes[joint.node]["joint"] = {"centre": [float(x) for x in joint.centre],
                                          "normal": [float(x) for x in joint.normal],
                                          "radius": float(joint.radius), "kind": joint.kind}
    return nodes


REPORT_VERSION = 1  # of the report's layout: pcaseg_addon/report_schema.json, docs/report-schema.md


def report(done, overrides, source=None):
    """The JSON report of a batch run (a dict); its schema is pcaseg_addon/report_schema.json."""
    return {
        "report_version": REPORT_VERSION,
        "pcaseg_version": _version(),
        "blender_version": bpy.app.version_string,
        "input": source,
        "overrides": overrides,
        "objects": [
            {
                "name": obj.name,
                "n_faces": int(len(result.labels)),
                "n_vertices": len(obj.data.vertices),
                "n_parts": int(result.n_parts),
                "parameters": {k: (v.item() if hasattr(v, "item") else v)
                               for k, v in result.parameters.items()},
                "parts": [dict(info, name=part.name)
                          for info, part in zip(result.parts, obj.pcaseg.parts)],
                "tree": tree_report(obj, result),
                "explained_variance_ratio": [float(x) for x in result.explained_variance_ratio],
                "stage_seconds": result.stage_seconds,
                "seconds": round(seconds, 4),
                "messages": list(result.messages),
            }
            for obj, result, seconds in done
        ],
    }


def _version():
    """PCASeg's version: bl_info's, or, in an installed extension (Blender 4.2+ drops its
    bl_info), the manifest's."""
    package = sys.modules[__name__.rsplit(".", 2)[0]]  # pcaseg_addon, or bl_ext.<repo>.pcaseg
    if hasattr(package, "bl_info"):
        return ".".join(map(str, package.bl_info["version"]))
    import tomllib

    with open(os.path.join(os.path.dirname(package.__file__), "blender_manifest.toml"), "rb") as fh:
        return tomllib.load(fh)["version"]
