"""Hand edits of a result (operators/merge_parts.py ...): read the part tree off the object,
let core/editing.py change it, write every output again through results.write.

What an edit does not change stays: the analysis attributes, the plots, the parameters,
the names of the parts that survive (and their joints when their faces did not move).
"""

from types import SimpleNamespace

import bpy
import numpy as np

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
    return editing.Tree(leaves, parent, [p.name for p in parts], np.arange(len(parts)))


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


def write_tree(obj, before, tree, note, active=None):
    """Write the edited `tree` (core editing.Tree, made from `before`) onto obj: every
    output again through run.write_result, the report with `note` added. `active`: the
    node to make the list's active row (a node of the new tree)."""
    from ..core.mesh import face_geometry

    state = obj.pcaseg
    outputs = written_outputs(obj)
    with mesh_data.object_mode(obj):
        arrays = mesh_data.read_object(obj)
        old = {p.label: p for p in state.parts}
        joints = _joints(before, tree, old)
        expanded = [old[o].expanded if o in old else True for o in tree.origin.tolist()]
        result = SimpleNamespace(
            labels=tree.labels.astype(np.int32), leaves=tree.leaves.astype(np.int32),
            parent=tree.parent, level=tree.level, joints=joints, names=list(tree.names),
            n_parts=tree.n_parts, face_area=face_geometry(arrays)[0],
            parameters=dict(blend_width=state.blend_width),
            explained_variance_ratio=np.array(state.explained_variance),
            stage_seconds=dict(edit=state.seconds),
            messages=state.report.splitlines() + [BY_HAND + note])
        edits = state.hand_edits
        run.write_result(obj, result, arrays, outputs, keep=KEPT)
        for part, flag in zip(state.parts, expanded):
            part.expanded = flag
        state.hand_edits = edits + 1
        if active is not None and 0 <= active < len(state.parts):
            state.active_part = active


def _joints(before, tree, old):
    """The joints of the nodes whose faces did not change (the others are measured again
    by whoever needs them: the armature)."""
    from ..core import editing
    from ..core.part_tree import Joint

    joints = []
    for n in range(1, len(tree.parent)):
        o = int(tree.origin[n])
        part = old.get(o)
        if o <= 0 or part is None or part.joint_radius <= 0:
            continue
        same = np.array_equal(editing.subtree_faces(tree, n), editing.subtree_faces(before, o))
        if same:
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
    labels = level_one(tree.parent)[leaves].astype(np.int32)
    mesh.attributes[results.PART_ATTRIBUTE].data.foreach_set("value", labels)
    if results.PREV_MATERIAL in mesh.attributes:
        mesh.polygons.foreach_set("material_index", leaves + state.n_user_slots)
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
        with mesh_data.object_mode(obj):
            before = read_tree(obj)
            tree, note, active = change(before)
            write_tree(obj, before, tree, note, active)
    except MeshError as exc:
        operator.report({"ERROR"}, str(exc))
        return {"CANCELLED"}
    operator.report({"INFO"}, note)
    return {"FINISHED"}
