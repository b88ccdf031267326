"""Hand edits of a result (operators/merge_parts.py ...): read the part tree off the object,
let core/editing.py change it, write every output again through results.write.

What an edit does not change stays: the analysis attributes, the plots, the parameters,
the names of the parts that survive (and their joints when their faces did not move).
"""

import time
from dataclasses import dataclass
from types import SimpleNamespace

import bpy
import numpy as np
from bpy.app.handlers import persistent

from . import display, mesh_data, results, run

# Outputs a hand edit leaves as they are.
KEPT = ("analysis", "plots")
BY_HAND = "By hand: "


def why_not_editable(obj):
    """Why the edit tools cannot act on obj, or None."""
    reason = run.why_no_result(obj)
    if reason:
        return reason
    if results.LEAF_ATTRIBUTE not in obj.data.attributes:
        return "This result is older than the part tree; run Decompose again to edit it"
    return None


def read_tree(obj):
    """The core editing.Tree of obj's result (call in Object Mode)."""
    from ..core import editing

    parts = sorted(obj.pcaseg.parts, key=lambda p: p.label)
    leaves = results.face_values(obj.data, results.LEAF_ATTRIBUTE).astype(np.int64)
    parent = np.array([p.parent for p in parts], np.int64)
    parent[0] = -1
    level = np.array([p.level for p in parts], np.int64)
    return editing.Tree(leaves, parent, [p.name for p in parts], np.arange(len(parts)),
                        editing.body_pieces(parent, level))


def surface(obj):
    """The core editing.Surface of obj's mesh (as it is, unsaved Edit Mode edits included)."""
    from ..core import editing

    arrays = mesh_data.read_object(obj)
    return editing.Surface(arrays.vertices, arrays.corner_vertex, arrays.face_size)


def written_outputs(obj):
    """The outputs the current result has (what Decompose wrote and Create Armature made
    since), so that an edit writes the same ones again."""
    state, mesh = obj.pcaseg, obj.data
    parts = list(state.parts)
    out = set()
    if state.armature is not None:
        out |= {"armature", "vertex_groups", "smooth_weights"}
    elif state.rig_groups:
        out |= {"vertex_groups", "smooth_weights"}
    if any(p.vertex_group for p in parts):
        out.add("vertex_groups")
    if any(p.subtree_group for p in parts):
        out.add("part_groups")
    if any(p.attribute for p in parts):
        out.add("face_masks")
    if state.wrote_face_sets:
        out.add("face_sets")
    if results.PREV_MATERIAL in mesh.attributes:
        out.add("materials")
    if results.PROTRUSION_ATTRIBUTE in mesh.attributes:
        out.add("analysis")
    if state.pca_image is not None:
        out.add("plots")
    return out


def write_tree(obj, before, tree, note, active=None, again=False):
    """Write the edited `tree` (core editing.Tree, made from `before`) onto obj: every
    output again through run.write_result, the report with `note` added. `active`: the
    node to make the list's active row (a node of the new tree). `again`: the last edit
    went on (its note replaced by `note`, still one hand edit)."""
    from ..core.mesh import face_geometry

    state = obj.pcaseg
    outputs = written_outputs(obj)
    with mesh_data.object_mode(obj):
        arrays = mesh_data.read_object(obj)
        old = {p.label: p for p in state.parts}
        same = _unchanged(before, tree)
        joints = _joints(tree, old, same)
        expanded = [old[o].expanded if o in old else True for o in tree.origin.tolist()]
        # The surviving parts keep their colours; a new one takes the first free colour.
        colours = [old[o].colour_index if o in old else -1 for o in tree.origin.tolist()]
        free = (c for c in range(1, 2 * len(colours) + 1) if c not in colours)
        colours = [c if c >= 0 else next(free) for c in colours]
        # A border keeps its Move Cut offset while nothing else moved its faces.
        offsets = [old[o].cut_offset if o in old and kept else 0.0
                   for o, kept in zip(tree.origin.tolist(), same)]
        result = SimpleNamespace(
            labels=tree.labels.astype(np.int32), leaves=tree.leaves.astype(np.int32),
            parent=tree.parent, level=tree.level, joints=joints, names=list(tree.names),
            n_parts=tree.n_parts, face_area=face_geometry(arrays)[0], colour_index=colours,
            parameters=dict(blend_width=state.blend_width),
            explained_variance_ratio=np.array(state.explained_variance),
            stage_seconds=dict(edit=state.seconds),
            messages=state.report.splitlines()[:-1 if again else None] + [BY_HAND + note])
        edits = state.hand_edits - (1 if again else 0)
        run.write_result(obj, result, arrays, outputs, keep=KEPT)
        for part, flag, offset in zip(state.parts, expanded, offsets):
            part.expanded, part.cut_offset = flag, offset
        state.hand_edits = edits + 1
        if active is not None and 0 <= active < len(state.parts):
            state.active_part = active


def _unchanged(before, tree):
    """(n,) for each node of `tree`: the same subtree faces as the node it was in `before`."""
    from ..core import editing

    return [0 <= o < len(before.parent) and np.array_equal(
        editing.subtree_faces(tree, n), editing.subtree_faces(before, o))
        for n, o in enumerate(tree.origin.tolist())]


def _joints(tree, old, same):
    """The joints of the nodes whose faces did not change (the others are measured again
    by whoever needs them: the armature)."""
    from ..core.tree_surface import Joint

    joints = []
    for n in range(1, len(tree.parent)):
        o = int(tree.origin[n])
        part = old.get(o)
        if o <= 0 or part is None or part.joint_radius <= 0 or not same[n]:
            continue
        joints.append(Joint(n, int(tree.parent[n]), np.array(part.joint_centre),
                            np.array(part.joint_normal), part.joint_radius))
    return joints


def preview(obj, leaves, tree, corners=None):
    """The cheap outputs of `leaves` (same numbering as `tree`) while a cut moves: the part
    and leaf attributes, the material indices and face sets, the viewport colours
    (`corners`: display.topology of the mesh, kept by the caller). The rest follows at
    the end with write_tree."""
    mesh = obj.data
    state = obj.pcaseg
    from ..core.editing import level_one

    leaves = np.asarray(leaves, np.int32)
    mesh.attributes[results.LEAF_ATTRIBUTE].data.foreach_set("value", leaves)
    labels = level_one(tree.parent, tree.pieces())[leaves].astype(np.int32)
    mesh.attributes[results.PART_ATTRIBUTE].data.foreach_set("value", labels)
    if results.PREV_MATERIAL in mesh.attributes:
        results.set_material_indices(mesh, leaves + state.n_user_slots)
    if state.wrote_face_sets and results.FACE_SET in mesh.attributes:
        mesh.attributes[results.FACE_SET].data.foreach_set("value", leaves + 1)
    if state.display == "PARTS":
        display.apply(obj, corners=corners)  # (updates the mesh)
    else:
        mesh.update()


def active_node(obj, part=-1):
    """Node `part`, or (part < 0) the results list's active row."""
    parts = obj.pcaseg.parts
    if part >= 0:
        return part
    i = obj.pcaseg.active_part
    return parts[i].label if 0 <= i < len(parts) else 0


def selected_faces(obj):
    """(m,) the face selection (call in Object Mode: Edit Mode's is saved there)."""
    mesh = obj.data
    faces = np.empty(len(mesh.polygons), bool)
    mesh.polygons.foreach_get("select", faces)
    return faces


def selected_edges(obj):
    """(k, 2) vertex pairs of the selected edges (Object Mode)."""
    mesh = obj.data
    sel = np.empty(len(mesh.edges), bool)
    mesh.edges.foreach_get("select", sel)
    pairs = np.empty(len(mesh.edges) * 2, np.int32)
    mesh.edges.foreach_get("vertices", pairs)
    return pairs.reshape(-1, 2)[sel]


def apply_edit(operator, obj, change):
    """Run change(tree) -> (new tree, note, active node) on obj's result and write it;
    the operator's return value. A MeshError becomes the operator's error message."""
    from ..core import MeshError

    try:
        finish_cut(obj)  # a live Move Cut first
        with mesh_data.object_mode(obj):
            before = read_tree(obj)
            tree, note, active = change(before)
            write_tree(obj, before, tree, note, active)
    except MeshError as exc:
        operator.report({"ERROR"}, str(exc))
        return {"CANCELLED"}
    operator.report({"INFO"}, note)
    return {"FINISHED"}


# --- Move Cut, live ---------------------------------------------------------------------
# Move Cut's slider (obj.pcaseg.cut_offset) and its modal drag take the same steps: each
# one writes the cheap outputs (preview) and notes the cut in cut_pending; finish_cut
# writes every output. The slider has no "released" event, so a live cut is finished
# SETTLE_SECONDS after its last step, or sooner by whatever comes first: another edit,
# undo or redo (a slider's undo step holds the state at release), saving the file.
SETTLE_SECONDS = 1.0


@dataclass
class Slide:
    """What the steps of one live cut share: the tree and the rings at the press."""

    key: tuple  # (result_stamp, node, faces): valid while these stay
    tree: object
    ring: object
    corners: tuple  # display.topology
    area: np.ndarray  # (m,) face areas
    start: float  # the part's cut_offset at the press
    joint_radius: float


_slides = {}  # object name -> Slide
_settle_due = {}  # object name -> time.monotonic() at which to finish its cut


def _key(obj, node):
    return obj.pcaseg.result_stamp, node, len(obj.data.polygons)


def _slide(obj, node):
    from ..core import editing

    slide = _slides.get(obj.name_full)
    if slide is not None and slide.key == _key(obj, node):
        return slide
    finish_cut(obj)  # another part's live cut first
    tree, shape = read_tree(obj), surface(obj)
    ring = editing.rings(shape, tree, node)
    part = obj.pcaseg.parts[node]
    slide = Slide(_key(obj, node), tree, ring, display.topology(obj.data), shape.area,
                  part.cut_offset, part.joint_radius)
    _slides[obj.name_full] = slide
    return slide


def slide_cut(obj, node, offset):
    """One step of a live Move Cut (Object Mode): node's border at `offset` ring radii from
    where it was before Move Cut moved it (its cut_offset), the cheap outputs written.
    Raises MeshError where the part would vanish (the step is not taken)."""
    from ..core import MeshError, editing

    slide = _slide(obj, node)
    moved = float(offset) - slide.start
    leaves = editing.cut_leaves(slide.tree, slide.ring, moved)
    if not editing.in_subtree(slide.tree.parent, node)[leaves].any():
        raise MeshError(f"That would leave nothing of {slide.tree.names[node]}; use Merge "
                        "Parts to remove it.")
    preview(obj, leaves, slide.tree, slide.corners)
    state = obj.pcaseg
    part = state.parts[node]
    part.cut_offset = offset
    # The list's figures that change: the part's (with its sub-parts), the body's own.
    total = slide.area.sum() or 1.0
    changed = [(part, editing.in_subtree(slide.tree.parent, node)[leaves])]
    if slide.tree.parent[node] == 0:
        changed.append((state.parts[0], leaves == 0))
    for item, faces in changed:
        item.n_faces = int(faces.sum())
        item.area_fraction = float(min(slide.area[faces].sum() / total, 1.0))
    # A moved border's joint is measured again when every output is written.
    part.joint_radius = slide.joint_radius if moved == 0 else 0.0
    state.cut_pending, state.cut_part = moved, part.name


def cut_note(name, moved):
    return f"moved the cut of {name} by {moved:+.2f} radii"


def finish_cut(obj):
    """Write a live Move Cut to every output (as any hand edit: write_tree); True if there
    was one."""
    from ..core import editing

    _slides.pop(obj.name_full, None)
    _settle_due.pop(obj.name_full, None)
    state = obj.pcaseg
    if not state.cut_pending or not state.has_result:
        return False
    # Sliding the same border on (a slider dragged again, or paused for longer than
    # SETTLE_SECONDS) is the same hand edit: one note with the whole way it moved. It is,
    # if the report still ends with the note of the last Move Cut, which was of this part.
    name, moved = state.cut_part, state.cut_pending
    last = state.report.splitlines()[-1:] or [""]
    again = bool(state.hand_edits) and last[0] == BY_HAND + cut_note(name, state.cut_moved)
    total = moved + (state.cut_moved if again else 0.0)
    with mesh_data.object_mode(obj):
        tree = read_tree(obj)
        active = active_node(obj)
        write_tree(obj, tree, editing.tidy(tree.leaves, tree.parent, tree.names,
                                             body_piece=tree.pieces()),
                   cut_note(name, total), active, again)
    state.cut_pending, state.cut_moved = 0.0, total
    return True


def slide_cut_of_active_part(obj, offset):
    """The slider's step (PCASegSettings.cut_offset): the active part's border live."""
    from ..core import MeshError

    state = obj.pcaseg
    i = state.active_part
    if obj.mode == "EDIT" or why_not_editable(obj) or not 0 < i < len(state.parts):
        return
    try:
        slide_cut(obj, state.parts[i].label, offset)
    except MeshError:
        return  # the slider stops where the part still has faces
    finish_later(obj)


def finish_later(obj):
    _settle_due[obj.name_full] = time.monotonic() + SETTLE_SECONDS
    if not bpy.app.timers.is_registered(_settle):
        bpy.app.timers.register(_settle, first_interval=SETTLE_SECONDS)


def _settle():
    now = time.monotonic()
    for name, due in list(_settle_due.items()):
        if due <= now:
            obj = bpy.data.objects.get(name)
            if obj is None or obj.mode == "EDIT":
                _settle_due.pop(name, None)
                continue
            finish_cut(obj)
    return max(min(_settle_due.values()) - now, 0.01) if _settle_due else None


@persistent
def _finish_all(*_args):
    """After undo, redo or loading (the state may be a live cut's) and before saving."""
    _slides.clear()
    _settle_due.clear()
    for obj in bpy.data.objects:
        if obj.type == "MESH" and obj.pcaseg.cut_pending and obj.mode != "EDIT":
            finish_cut(obj)


_HANDLERS = ("undo_post", "redo_post", "load_post", "save_pre")


def register():
    for name in _HANDLERS:
        getattr(bpy.app.handlers, name).append(_finish_all)


def unregister():
    for name in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if _finish_all in handlers:
            handlers.remove(_finish_all)
    if bpy.app.timers.is_registered(_settle):
        bpy.app.timers.unregister(_settle)
    _slides.clear()
    _settle_due.clear()
