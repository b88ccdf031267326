"""PCASeg without the user interface: decompose mesh files or the meshes of a .blend.

    blender -b [FILE.blend] -P pcaseg_addon/batch.py -- [options]
    blender -c pcaseg [options]          (Blender 4.2+, with the extension enabled)

From a script: ``pcaseg_addon.batch.main(["--input", "cow.off", "--json", "cow.json"])``
returns the exit code. Errors are one line on stderr and a non-zero exit code:
2 for a bad option or path, 1 when the work itself fails.
"""

import argparse
import importlib
import json
import os
import sys
import time

MESH_EXTENSIONS = (".off", ".obj", ".ply", ".stl")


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
    src.add_argument("--input", metavar="MESH", help="a mesh file to decompose (.obj, .ply, .stl, .off); "
                     "it is added to the scene as a new object; or a folder of them (see below)")
    src.add_argument("--blend", metavar="FILE.blend", help="open this .blend first "
                     "(the same as giving it before -P)")
    src.add_argument("--object", metavar="NAME", action="append", default=[],
                     help="decompose this object of the .blend (repeat for several); "
                          "default: every mesh object")
    out = p.add_argument_group("output")
    out.add_argument("--output", metavar="OUT.blend", help="save the .blend with the results")
    out.add_argument("--seg", metavar="OUT.seg", help="one label per line per face, in the input's "
                     "face order (0 = body); needs exactly one mesh")
    out.add_argument("--json", metavar="REPORT.json", help="a report: parameters, parts, explained "
                     "variance, seconds per stage, versions")
    out.add_argument("--preview", metavar="OUT.png", help="Workbench renders coloured by part (front, side, "
                     "top, three-quarter views) tiled into one PNG")
    out.add_argument("--plots", metavar="DIR", help="write <object>_pca.png (faces on PC1 x PC2 and "
                     "PC1 x PC3) and <object>_protrusion.png (histogram) into this folder")
    par = p.add_argument_group("parameters (default: each object's saved settings, else the paper's)")
    par.add_argument("--delta", type=float, metavar="D", help="smoothing step δ in [0, 1] (0.5)")
    par.add_argument("--iterations", type=int, metavar="N", help="smoothing iterations (100)")
    par.add_argument("--lambda", dest="lam", type=float, metavar="L",
                     help="coordinate weight λ in [0, 1] (1/3)")
    par.add_argument("--preset", choices=("default", "paper"), help="method variant (default)")
    par.add_argument("--base-patches", dest="n_base", type=int, metavar="K",
                     help="base patches for the protrusion degree (automatic)")
    par.add_argument("--part-filtering", dest="persistence", type=float, metavar="F",
                     help="ignore bumps rising less than this share of the first component's "
                          "range (0.08)")
    par.add_argument("--no-boundary-cleanup", dest="boundary_cleanup", action="store_false",
                     default=None, help="keep the saw-toothed part borders")
    _folder().add_options(p)
    return p


def _folder():
    return importlib.import_module(_package().__name__ + ".batch_folder")


def _package():
    """pcaseg_addon (or the installed extension) whether run as a script or imported."""
    if __package__:
        return importlib.import_module(__package__)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if root not in sys.path:
        sys.path.insert(0, root)
    return importlib.import_module("pcaseg_addon")


def _check(args):
    def readable(path, what):
        if not os.path.isfile(path):
            raise BatchError(f"{what} {path!r} does not exist or is not a file")

    def writable(path, option, ext):
        if ext and not path.lower().endswith(ext):
            raise BatchError(f"{option} {path!r} must end in {ext}")
        _folder().make_folder(os.path.dirname(os.path.abspath(path)), f"{option} {path!r}", BatchError)

    if args.input:
        readable(args.input, "--input")
        if not args.input.lower().endswith(MESH_EXTENSIONS):
            raise BatchError(f"--input {args.input!r} is not a mesh file ({', '.join(MESH_EXTENSIONS)})")
        if args.object:
            raise BatchError("use --input or --object, not both")
    if args.blend:
        readable(args.blend, "--blend")
    for option, value, low, high in (("--delta", args.delta, 0, 1), ("--lambda", args.lam, 0, 1),
                                     ("--iterations", args.iterations, 0, None),
                                     ("--base-patches", args.n_base, 1, None),
                                     ("--part-filtering", args.persistence, 0, 1)):
        if value is not None and not (low <= value and (high is None or value <= high)):
            bounds = f"between {low} and {high}" if high is not None else f"at least {low}"
            raise BatchError(f"{option} must be {bounds}, got {value}")
    for option, path, ext in (("--output", args.output, ".blend"), ("--seg", args.seg, None),
                              ("--json", args.json, ".json"), ("--preview", args.preview, ".png")):
        if path:
            writable(path, option, ext)
    if args.plots:
        _folder().make_folder(os.path.abspath(args.plots), f"--plots {args.plots!r}", BatchError)


def main(argv=None):
    """Run the batch command with `argv` (default: the arguments after Blender's --)."""
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        args = _parser().parse_args(argv)
        if args.input and os.path.isdir(args.input):
            return _folder().main(_package(), args)
        if _folder().file_mode_error(args):
            raise BatchError(_folder().file_mode_error(args))
        _check(args)
    except BatchError as exc:
        print(f"pcaseg: error: {exc} (see --help)", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return exc.code or 0
    pkg = _package()
    from_core = importlib.import_module(pkg.__name__ + ".core")
    try:
        return _run(pkg, args)
    except (BatchError, from_core.MeshError, OSError, RuntimeError) as exc:
        print(f"pcaseg: error: {exc}", file=sys.stderr)
        return 1


def cli_command(argv):
    """Handler of `blender -c pcaseg` (bpy.utils.register_cli_command)."""
    return main(list(argv))


def _run(pkg, args):
    import bpy

    name = pkg.__name__
    registration = importlib.import_module(name + ".blender_registration")
    run = importlib.import_module(name + ".blender.run")
    mesh_data = importlib.import_module(name + ".blender.mesh_data")
    results = importlib.import_module(name + ".blender.results")
    core = importlib.import_module(name + ".core")
    meshio = importlib.import_module(name + ".core.meshio")

    if args.blend:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
    if not registration.is_registered():
        registration.register()
    overrides = {k: v for k, v in dict(delta=args.delta, iterations=args.iterations, lam=args.lam,
                                       preset=args.preset, n_base=args.n_base,
                                       persistence=args.persistence,
                                       boundary_cleanup=args.boundary_cleanup).items()
                 if v is not None}
    done = []  # (object, result, seconds)
    if args.input:
        t0 = time.perf_counter()
        vertices, faces = meshio.read_mesh(args.input)
        obj, kept = mesh_from_arrays(os.path.splitext(os.path.basename(args.input))[0], vertices, faces)
        result = core.decompose(vertices, faces, **run.parameters(obj, overrides))
        if not kept.all():
            result.messages.append(f"{int((~kept).sum())} faces with repeated vertices were left "
                                   "out of the Blender object (they are in --seg).")
        results.write(obj, _subset(result, kept), mesh_data.read_object(obj), obj.pcaseg.outputs())
        done.append((obj, result, time.perf_counter() - t0))
    else:
        objects = _objects(bpy, run, args.object)
        if args.seg and len(objects) != 1:
            raise BatchError(f"--seg needs exactly one mesh, but {len(objects)} would be decomposed; "
                             "choose one with --object")
        for obj in objects:
            t0 = time.perf_counter()
            result = run.decompose_object(obj, **overrides)
            done.append((obj, result, time.perf_counter() - t0))

    for obj, result, seconds in done:
        print(run.summary(obj, result, seconds))
        for message in result.messages:
            print(f"  {message}")
    if args.seg:
        meshio.write_seg(args.seg, done[0][1].labels)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(report(pkg, done, overrides, source=args.input), fh, indent=2)
    if args.plots:
        images = importlib.import_module(name + ".blender.images")
        for obj, result, _ in done:
            for kind, canvas in images.canvases(result).items():
                path = os.path.join(args.plots, f"{bpy.path.clean_name(obj.name)}_{kind}.png")
                images.save_png(canvas, os.path.abspath(path))
    if args.preview:
        render_preview([obj for obj, _, _ in done], os.path.abspath(args.preview))
    if args.output:
        if args.input:
            save_new_blend(os.path.abspath(args.output), [obj for obj, _, _ in done],
                           os.path.splitext(os.path.basename(args.input))[0])
        else:
            bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.output), check_existing=False,
                                        copy=True)
    for option in ("seg", "json", "preview", "plots", "output"):
        if getattr(args, option):
            print(f"wrote {getattr(args, option)}")
    return 0


def save_new_blend(path, objects, scene_name):
    """A .blend of a scene holding only `objects` (with their meshes and materials): what a
    mesh-file input becomes, without the startup file's Cube, Camera and Light."""
    import bpy

    scene = bpy.data.scenes.new(scene_name)
    try:
        for obj in objects:
            scene.collection.objects.link(obj)
        bpy.data.libraries.write(path, {scene}, fake_user=False)
    finally:
        bpy.data.scenes.remove(scene)


def _objects(bpy, run, names):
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


def mesh_from_arrays(name, vertices, faces):
    """A new mesh object from arrays, faces in the given order; returns (object, kept) where
    kept marks the faces Blender can hold (at least 3 distinct vertices)."""
    import bpy
    import numpy as np

    if isinstance(faces, np.ndarray) and faces.ndim == 2:
        sizes = np.full(len(faces), faces.shape[1], np.int64)
        flat = faces.reshape(-1).astype(np.int64)
    else:
        sizes = np.array([len(f) for f in faces], np.int64)
        flat = np.concatenate([np.asarray(f, np.int64) for f in faces]) if len(faces) else np.zeros(0, np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    # A face with a repeated vertex has fewer distinct corners than corners.
    face_of = np.repeat(np.arange(len(sizes)), sizes)
    order = np.lexsort((flat, face_of))
    dup = np.zeros(len(flat), bool)
    dup[order[1:]] = (flat[order[1:]] == flat[order[:-1]]) & (face_of[order[1:]] == face_of[order[:-1]])
    kept = (sizes >= 3) & (np.bincount(face_of, weights=dup, minlength=len(sizes)) == 0)
    corner_kept = np.repeat(kept, sizes)
    flat, sizes = flat[corner_kept], sizes[kept]
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)

    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(vertices))
    mesh.vertices.foreach_set("co", np.asarray(vertices, np.float32).reshape(-1))
    mesh.loops.add(len(flat))
    mesh.loops.foreach_set("vertex_index", flat.astype(np.int32))
    mesh.polygons.add(len(sizes))
    mesh.polygons.foreach_set("loop_start", starts.astype(np.int32))
    if bpy.app.version < (4, 0, 0):  # from 4.0 the sizes follow from loop_start
        mesh.polygons.foreach_set("loop_total", sizes.astype(np.int32))
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj, kept


def _subset(result, kept):
    """The result restricted to the faces kept in Blender."""
    import dataclasses

    if kept.all():
        return result
    return dataclasses.replace(result, labels=result.labels[kept], protrusion=result.protrusion[kept],
                               c1=result.c1[kept], projection=result.projection[kept],
                               face_area=result.face_area[kept])


REPORT_VERSION = 1  # of the report's layout: pcaseg_addon/report_schema.json, docs/report-schema.md


def report(pkg, done, overrides, source=None):
    """The JSON report of a batch run (a dict); its schema is pcaseg_addon/report_schema.json."""
    import bpy

    version = _version(pkg)
    return {
        "report_version": REPORT_VERSION,
        "pcaseg_version": version,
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
                "explained_variance_ratio": [float(x) for x in result.explained_variance_ratio],
                "stage_seconds": result.stage_seconds,
                "seconds": round(seconds, 4),
                "messages": list(result.messages),
            }
            for obj, result, seconds in done
        ],
    }


def _version(pkg):
    """PCASeg's version: bl_info's, or, in an installed extension (Blender 4.2+ drops its
    bl_info), the manifest's."""
    if hasattr(pkg, "bl_info"):
        return ".".join(map(str, pkg.bl_info["version"]))
    import tomllib

    with open(os.path.join(os.path.dirname(pkg.__file__), "blender_manifest.toml"), "rb") as fh:
        return tomllib.load(fh)["version"]


def render_preview(objects, path, size=(800, 600)):
    """Workbench renders of the objects alone (front, side, top, three-quarter), coloured
    by part and tiled into one PNG (blender/preview.py); the scene is restored after."""
    pkg = _package()
    importlib.import_module(pkg.__name__ + ".blender.preview").render_views(objects, path, size)


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    if code:
        sys.exit(code)
