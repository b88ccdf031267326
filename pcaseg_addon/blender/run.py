"""Decompose Blender objects: checks, the one route through the core, the background job.

The operator, the batch command and scripts all go through Decomposition:

    from pcaseg_addon.blender import decompose_object, clear_object
    result = decompose_object(bpy.data.objects["Creature"], delta=0.5)
"""

import dataclasses
import threading
import time
import traceback

import bpy

from . import display, mesh_data, results


def core():
    """The core, imported on first use: without scipy the add-on still registers, and
    Decompose says what is missing instead of failing to load."""
    from .. import core as engine
    from ..core import decompose  # noqa: F401  (the ImportError naming scipy, if it is missing)

    return engine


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


class Decomposition:
    """The one route through the core: read an object (main thread), ``run`` the core
    (any thread: it touches no Blender data), ``write`` the result (main thread).

    The operator's Job, the batch command and scripts (decompose_object) all go this way.
    `arrays` replaces reading obj, for an object just made from a file's exact numbers;
    `kept` then marks the file's faces that obj holds (see mesh_data.new_object).
    """

    def __init__(self, obj, overrides=None, outputs=None, arrays=None, kept=None):
        reason = why_not_decomposable(obj)
        if reason:
            raise core().MeshError(reason + ".")
        self.obj, self.name, self.kept = obj, obj.name, kept
        self.arrays = mesh_data.read_object(obj) if arrays is None else arrays
        self.params = parameters(obj, overrides)
        self.outputs = obj.pcaseg.outputs() if outputs is None else outputs
        self.result = None
        self.seconds = 0.0

    def run(self, progress=None):
        """Run the core (raises MeshError, or Cancelled when progress returns False)."""
        t0 = time.perf_counter()
        arrays = self.arrays
        engine = core()
        if not arrays.n_faces:
            raise engine.MeshError(f"{self.name} has no faces.")
        result = engine.decompose(arrays.vertices, arrays.corner_vertex, face_sizes=arrays.face_size,
                                progress=progress, **self.params)
        result.messages[:0] = arrays.messages
        if self.kept is not None and not self.kept.all():
            result.messages.append(f"{int((~self.kept).sum())} faces with repeated vertices were "
                                   "left out of the Blender object (they are in --seg).")
        self.result = result
        self.seconds = time.perf_counter() - t0
        return result

    def write(self):
        """Write the result onto the object; returns it."""
        result = self.result
        if self.kept is not None and not self.kept.all():
            result = _subset(result, self.kept)
            write_result(self.obj, result, mesh_data.read_object(self.obj), self.outputs)
        else:
            write_result(self.obj, result, self.arrays, self.outputs)
        return self.result


def decompose_object(obj, progress=None, outputs=None, **overrides):
    """Decompose obj and write the results onto it; returns the core's DecomposeResult.

    Keyword arguments override the object's settings (any parameter of
    pcaseg_addon/parameters.py); `outputs` overrides which outputs are written (a set, see
    PCASegSettings.outputs). Raises MeshError with a readable message.
    """
    job = Decomposition(obj, overrides, outputs)
    job.run(progress)
    return job.write()


def write_result(obj, result, arrays, outputs, keep=()):
    """Write a finished result onto obj, from Object or Edit Mode (the mode is kept); a
    failure clears what was half written. What the viewport showed is shown again.
    `keep`: outputs of the earlier result to leave as they are (results.write)."""
    with mesh_data.object_mode(obj):
        shown = display.switch_off(obj, bpy.context)
        try:
            results.write(obj, result, arrays, outputs, keep)
            if "armature" in outputs:
                from . import rigging

                rigging.create_armature(bpy.context, obj,
                                        blend=result.parameters.get("blend_width"))
        except Exception:
            results.clear(obj)  # never leave half a result behind
            raise
        display.show(obj, shown)


def clear_object(obj):
    """Remove PCASeg's results from obj, restoring the mesh; True if there were any."""
    with mesh_data.object_mode(obj):
        display.switch_off(obj, bpy.context)
        return results.clear(obj)


def _subset(result, kept):
    """The result restricted to the faces kept in Blender."""
    return dataclasses.replace(result, labels=result.labels[kept], leaves=result.leaves[kept],
                               protrusion=result.protrusion[kept],
                               c1=result.c1[kept], projection=result.projection[kept],
                               face_area=result.face_area[kept])


def summary(obj, result, seconds):
    """One line for the status bar: parts found and time."""
    if result.n_parts == 0:
        return f"{obj.name}: no salient parts, the whole mesh is the body ({seconds:.2f} s)"
    names = ", ".join(p.name for p in obj.pcaseg.parts[1:])
    return f"{obj.name}: body + {result.n_parts} parts ({names}) in {seconds:.2f} s"


class Job:
    """Decompositions of several objects, run on a worker thread one after the other.

    The main thread reads the meshes before (``Job(objects)``) and writes the results
    after (``finish()``). ``cancel()`` stops it at the core's next progress call, and then
    nothing is written.
    """

    def __init__(self, objects, overrides=None):
        self.items = [Decomposition(obj, overrides) for obj in objects]
        self.fraction = 0.0
        self.stage = ""
        self.errors = []  # (object name, message)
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
            engine = core()
        except ImportError as exc:  # no scipy in this Blender: say so instead of a traceback
            self.errors.extend((item.name, str(exc)) for item in self.items)
            return
        count = len(self.items)
        for i, item in enumerate(self.items):
            def progress(fraction, stage, i=i, name=item.name):
                self.fraction = (i + fraction) / count
                self.stage = f"{name}: {stage}" if count > 1 else stage
                return not self._cancel.is_set()

            try:
                item.run(progress)
            except engine.Cancelled:
                return
            except engine.MeshError as exc:
                self.errors.append((item.name, str(exc)))
            except Exception as exc:  # a bug: keep Blender alive, say what happened
                traceback.print_exc()
                self.errors.append((item.name, f"internal error ({type(exc).__name__}: {exc})"))

    def finish(self):
        """Write every finished result (main thread); returns [(obj, result, seconds)]."""
        if self.cancelled:
            return []
        return [(item.obj, item.write(), item.seconds) for item in self.items if item.result is not None]
