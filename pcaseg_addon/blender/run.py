"""Decompose Blender objects: checks, the script function, and the background job.

The operator, the batch command and scripts all go through here:

    from pcaseg_addon.blender import decompose_object, clear_object
    result = decompose_object(bpy.data.objects["Creature"], delta=0.5)
"""

import threading
import time
import traceback

import bpy

from . import mesh_data, results


def why_not_decomposable(obj):
    """A sentence saying why obj cannot be decomposed, or None when it can."""
    if obj is None:
        return "Select a mesh object first"
    if obj.type != "MESH":
        return f"{obj.name} is not a mesh ({obj.type.lower().replace('_', ' ')})"
    for what, data in (("object", obj), ("mesh", obj.data)):
        if data.library is not None:
            return (f"The {what} {data.name} is linked from the library "
                    f"{data.library.filepath}; make it local first")
    if obj.data.override_library is not None:
        return (f"The mesh {obj.data.name} is a library override, whose geometry data cannot "
                "be changed; make it local first")
    if not len(obj.data.polygons) and obj.mode != "EDIT":
        return f"{obj.name} has no faces"
    return None


def why_no_result(obj):
    """Why the part tools (select, split) cannot act on obj, or None."""
    if obj is None or obj.type != "MESH" or not obj.pcaseg.has_result:
        return "Run Decompose on the active mesh first"
    if results.PART_ATTRIBUTE not in obj.data.attributes:
        return f"The {results.PART_ATTRIBUTE} attribute is gone; run Decompose again"
    return why_not_decomposable(obj)


def allowed(cls, reason):
    """An operator's poll from a why_* sentence: True when there is none, else False with
    the sentence as the message Blender shows on the greyed-out button."""
    if reason:
        cls.poll_message_set(reason)
        return False
    return True


def targets(context):
    """The editable mesh objects to decompose (active first) and notes on what was skipped."""
    active = context.active_object
    chosen, skipped, meshes = [], [], set()
    for obj in [active] + [o for o in context.selected_objects if o != active]:
        if obj is None:
            continue
        reason = why_not_decomposable(obj)
        if reason is None and obj.data.name in meshes:
            # Linked duplicates share one mesh: decompose it once.
            reason = f"{obj.name} shares its mesh with an object already decomposed"
        if reason is None:
            chosen.append(obj)
            meshes.add(obj.data.name)
        elif obj is not active:
            skipped.append(reason)
    return chosen, skipped


def parameters(obj, overrides=None):
    """The object's settings as keyword arguments of core.decompose, with overrides."""
    params = obj.pcaseg.parameters()
    params.update({k: v for k, v in (overrides or {}).items() if k in params})
    return params


def decompose_object(obj, progress=None, outputs=None, **overrides):
    """Decompose obj and write the results onto it; returns the core's DecomposeResult.

    Keyword arguments override the object's settings (delta, iterations, lam, preset,
    n_base, persistence, boundary_cleanup); `outputs` overrides which outputs are
    written (a set, see PCASegSettings.outputs). Raises MeshError with a readable message.
    """
    from ..core import MeshError, decompose

    reason = why_not_decomposable(obj)
    if reason:
        raise MeshError(reason + ".")
    arrays = mesh_data.read_object(obj)
    if not arrays.n_faces:
        raise MeshError(f"{obj.name} has no faces.")
    result = decompose(arrays.vertices, arrays.corner_vertex, face_sizes=arrays.face_size,
                                           progress=progress, **parameters(obj, overrides))
    result.messages[:0] = arrays.notes
    write_result(obj, result, arrays, outputs)
    return result


def write_result(obj, result, arrays, outputs=None):
    """Write a finished result onto obj, from Object or Edit Mode (the mode is kept)."""
    outputs = obj.pcaseg.outputs() if outputs is None else outputs
    with mesh_data.object_mode(obj):
        try:
            results.write(obj, result, arrays, outputs)
            if "armature" in outputs:
                from . import rigging

                rigging.create_armature(bpy.context, obj)
        except Exception:
            results.clear(obj)  # never leave half a result behind
            raise


def clear_object(obj):
    """Remove PCASeg's results from obj, restoring the mesh; True if there were any."""
    with mesh_data.object_mode(obj):
        return results.clear(obj)


def summary(obj, result, seconds):
    """One line for the status bar: parts found and time."""
    if result.n_parts == 0:
        return f"{obj.name}: no salient parts, the whole mesh is the body ({seconds:.2f} s)"
    names = ", ".join(p.name for p in obj.pcaseg.parts[1:])
    return f"{obj.name}: body + {result.n_parts} parts ({names}) in {seconds:.2f} s"


class Job:
    """Runs the core on a worker thread for several objects, one after the other.

    The main thread reads the meshes before (``Job(objects)``) and writes the results
    after (``finish()``); the worker touches no Blender data. ``cancel()`` stops it at
    the core's next progress call, and then nothing is written.
    """

    def __init__(self, objects, overrides=None):
        self.items = []
        for obj in objects:
            arrays = mesh_data.read_object(obj)
            self.items.append(dict(name=obj.name, obj=obj, arrays=arrays,
                                   params=parameters(obj, overrides)))
        self.fraction = 0.0
        self.stage = ""
        self.errors = []  # (object name, message)
        self.started = time.perf_counter()
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name="pcaseg", daemon=True)

    def start(self):
        self._thread.start()
        return self

    @property
    def done(self):
        return not self._thread.is_alive()

    @property
    def cancelled(self):
        return self._cancel.is_set()

    def cancel(self):
        self._cancel.set()

    def wait(self):
        self._thread.join()

    def _run(self):
        try:
            from ..core import Cancelled, MeshError, decompose
        except ImportError as exc:  # no scipy in this Blender: say so instead of a traceback
            self.errors.extend((item["name"], str(exc)) for item in self.items)
            return

        count = len(self.items)
        for i, item in enumerate(self.items):
            def progress(fraction, stage, i=i):
                self.fraction = (i + fraction) / count
                self.stage = f"{item['name']}: {stage}" if count > 1 else stage
                return not self._cancel.is_set()

            item["t0"] = time.perf_counter()
            try:
                arrays = item["arrays"]
                if not arrays.n_faces:
                    raise MeshError(f"{item['name']} has no faces.")
                item["result"] = decompose(arrays.vertices, arrays.corner_vertex,
                                           face_sizes=arrays.face_size, progress=progress,
                                           **item["params"])
                item["result"].messages[:0] = arrays.notes
            except Cancelled:
                return
            except MeshError as exc:
                self.errors.append((item["name"], str(exc)))
            except Exception as exc:  # a bug: keep Blender alive, say what happened
                traceback.print_exc()
                self.errors.append((item["name"], f"internal error ({type(exc).__name__}: {exc})"))
            item["seconds"] = time.perf_counter() - item["t0"]

    def finish(self):
        """Write every finished result (main thread); returns [(obj, result, seconds)]."""
        done = []
        if self.cancelled:
            return done
        for item in self.items:
            result = item.get("result")
            if result is None:
                continue
            obj = item["obj"]
            write_result(obj, result, item["arrays"])
            done.append((obj, result, item["seconds"]))
        return done
