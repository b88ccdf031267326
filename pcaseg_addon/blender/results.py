"""Write a decomposition onto a mesh object, rename its parts, and clear it again.

Everything PCASeg writes is either under a ``pcaseg`` name, recorded in
``object.pcaseg.parts``, or a PCASeg-marked material in a slot after the user's
own. Whatever PCASeg overwrites (material indices, face sets, face maps) is
first copied into a hidden ``.pcaseg_prev_*`` attribute, so that Clear puts the
mesh back bit for bit. Vertex positions are never written. Call these in
Object Mode (``mesh_data.object_mode``), through run.write_result and run.clear_object,
which also switch the viewport display off and on around them.
"""

import bpy
import numpy as np

from .. import plots
from . import images

PART_ATTRIBUTE = "pcaseg_part"
LEAF_ATTRIBUTE = "pcaseg_leaf"  # the finest node of the part tree of every face
PROTRUSION_ATTRIBUTE = "pcaseg_protrusion"
C1_ATTRIBUTE = "pcaseg_c1"
DISPLAY_ATTRIBUTE = "pcaseg_display"  # corner colours for the viewport (display.py)
OWN_ATTRIBUTES = (PART_ATTRIBUTE, LEAF_ATTRIBUTE, PROTRUSION_ATTRIBUTE, C1_ATTRIBUTE,
                  DISPLAY_ATTRIBUTE)
PREV_MATERIAL = ".pcaseg_prev_material_index"
PREV_FACE_SET = ".pcaseg_prev_face_set"
PREV_FACE_MAP = ".pcaseg_prev_face_map"
FACE_SET = ".sculpt_face_set"
MATERIAL_PREFIX = "PCASeg "
MATERIAL_MARK = "pcaseg_colour"  # custom property on PCASeg's materials: palette index

HAS_FACE_MAPS = bpy.app.version < (4, 0, 0)


def part_colour(label):
    """RGBA (scene linear, as material.diffuse_color wants) of part `label`; 0 is the body."""
    return (*plots.to_linear(plots.srgb_colour(label)).tolist(), 1.0)


def mask_attribute_name(part_name):
    """Name of a part's boolean face attribute (vertex groups already use the bare name)."""
    return f"{part_name} faces"


def subtree_group_name(part_name):
    """Name of the vertex group of a part with all its sub-parts."""
    return f"{part_name} (all)"


def tree_of(result):
    """(leaves, parent, level, names, joints) of a result; a result without a tree (made
    by a script from labels alone) is the one-level tree of its labels."""
    labels = np.asarray(result.labels, np.int32)
    if getattr(result, "leaves", None) is None:
        k = int(result.n_parts)
        parent = np.r_[-1, np.zeros(k, np.int64)]
        names = ["Body"] + [f"Part {i}" for i in range(1, k + 1)]
        return labels, parent, np.r_[0, np.ones(k, np.int64)], names, []
    from ..core import part_tree

    parent = np.asarray(result.parent, np.int64)
    # A hand-edited tree (blender/edits.py) brings the parts' own names.
    names = list(getattr(result, "names", None) or part_tree.node_names(parent, result.level))
    return (np.asarray(result.leaves, np.int32), parent, np.asarray(result.level, np.int64),
            names, list(result.joints))


def in_subtree(parent, node):
    """(n_nodes,) True for `node` and its descendants (core.tree_surface.in_subtree)."""
    from ..core import tree_surface

    return tree_surface.in_subtree(parent, node)


def node_faces(parent, leaves, node):
    """(n_faces,) True for the faces of `node` with its sub-parts; for the body its own
    faces (else it would be every face)."""
    if node == 0:
        return leaves == 0
    return in_subtree(parent, node)[leaves]


def subtree_faces(obj, node):
    """(n_faces,) True for the faces of part-tree node `node` and of its sub-parts (for
    the body, node 0: its own faces)."""
    mesh = obj.data
    parts = obj.pcaseg.parts
    if LEAF_ATTRIBUTE not in mesh.attributes:  # a result from before the part tree
        return face_values(mesh, PART_ATTRIBUTE) == node
    parent = np.array([p.parent for p in parts], np.int64)
    leaves = face_values(mesh, LEAF_ATTRIBUTE)
    if not 0 <= node < len(parent):
        return np.zeros(len(leaves), bool)
    return node_faces(parent, leaves, node)


# --- small attribute helpers ------------------------------------------------------------

def _get(mesh, name):
    return mesh.attributes.get(name)


def _remove(mesh, name):
    attr = mesh.attributes.get(name)
    if attr is not None:
        mesh.attributes.remove(attr)


def face_values(mesh, name, dtype=np.int32):
    """The values of face attribute `name` as an array (one foreach_get)."""
    values = np.empty(len(mesh.polygons), dtype)
    mesh.attributes[name].data.foreach_get("value", values)
    return values


def _write(mesh, name, data_type, values):
    """A new FACE attribute holding `values`; returns its name. Only PCASeg's own names
    are replaced; any other name that is taken gets a ".001"-style suffix instead."""
    if name in OWN_ATTRIBUTES or name.startswith(".pcaseg_") or name == FACE_SET:
        _remove(mesh, name)
    attr, candidate, i = None, name, 0
    while attr is None:
        # new() refuses (returns None) a name that a vertex group already has.
        attr = mesh.attributes.new(candidate, data_type, "FACE")
        i += 1
        candidate = f"{name}.{i:03d}"
    attr.data.foreach_set("value", values)
    return attr.name


class ActiveIndices:
    """Keeps the user's active vertex group, attribute, face map and material slot."""

    def __init__(self, obj):
        self.obj = obj
        self.vgroup = obj.vertex_groups.active_index
        self.slot = obj.active_material_index
        active = obj.data.attributes.active
        self.attribute = active.name if active is not None else None
        self.face_map = obj.face_maps.active_index if HAS_FACE_MAPS else None

    def restore(self):
        obj = self.obj
        if len(obj.vertex_groups):
            obj.vertex_groups.active_index = min(self.vgroup, len(obj.vertex_groups) - 1)
        obj.active_material_index = min(self.slot, max(len(obj.material_slots) - 1, 0))
        if self.attribute is not None and self.attribute in obj.data.attributes:
            obj.data.attributes.active = obj.data.attributes[self.attribute]
        if HAS_FACE_MAPS and len(obj.face_maps):
            obj.face_maps.active_index = min(self.face_map, len(obj.face_maps) - 1)


# --- write -------------------------------------------------------------------------------

def write(obj, result, arrays, outputs, keep=()):
    """Write `result` (a core DecomposeResult for `arrays`, read from obj) onto obj.

    Replaces any earlier PCASeg result first, so running twice equals running once.
    `outputs` is a set from PCASegSettings.outputs(); `keep` names outputs of the earlier
    result that stay as they are ("analysis", "plots": what a hand edit does not change).
    """
    mesh = obj.data
    labels = np.asarray(result.labels, np.int32)
    if len(labels) != len(mesh.polygons):
        raise RuntimeError(f"{obj.name} changed while it was being decomposed; run Decompose again.")
    state = obj.pcaseg
    clear(obj, keep)
    active = ActiveIndices(obj)
    n_parts = int(result.n_parts)

    leaves, parent, level, names, joints = tree_of(result)
    n_nodes = len(parent)
    area = np.asarray(result.face_area, np.float64)
    own_faces = np.bincount(leaves, minlength=n_nodes)
    own_area = np.bincount(leaves, weights=area, minlength=n_nodes)
    faces, area_of = own_faces.copy(), own_area.copy()
    # A part counts with its sub-parts; the body only its own faces (else it is everything).
    for n in reversed(range(1, n_nodes)):  # children come after their parents
        if parent[n] > 0:
            faces[parent[n]] += faces[n]
            area_of[parent[n]] += area_of[n]
    total = area.sum() or 1.0
    colour_index = getattr(result, "colour_index", None)
    colour_index = range(n_nodes) if colour_index is None else colour_index
    state.parts.clear()
    for n in range(n_nodes):
        part = state.parts.add()
        part.label = n
        part.parent = int(parent[n])
        part.level = int(level[n])
        part["name"] = names[n]  # item assignment: no rename callback yet
        part.applied_name = names[n]
        part.colour_index = int(colour_index[n])
        part.colour = part_colour(part.colour_index)
        part.n_faces = int(faces[n])
        part.area_fraction = float(min(area_of[n] / total, 1.0))
    for joint in joints:
        part = state.parts[joint.node]
        part.joint_centre = [float(x) for x in joint.centre]
        part.joint_normal = [float(x) for x in joint.normal]
        part.joint_radius = float(joint.radius)

    _write(mesh, PART_ATTRIBUTE, "INT", labels)
    _write(mesh, LEAF_ATTRIBUTE, "INT", leaves)
    if "analysis" in outputs and "analysis" not in keep:
        _write(mesh, PROTRUSION_ATTRIBUTE, "FLOAT", np.asarray(result.protrusion, np.float32))
        _write(mesh, C1_ATTRIBUTE, "FLOAT", np.asarray(result.c1, np.float32))
    if "plots" in outputs and "plots" not in keep:
        images.write_plots(obj, result)
    if "face_masks" in outputs:
        for part in state.parts:
            part.attribute = _write(mesh, mask_attribute_name(part.name), "BOOLEAN",
                                    node_faces(parent, leaves, part.label))
        if HAS_FACE_MAPS:
            _write_face_maps(obj, state, leaves)
    if "face_sets" in outputs:
        if FACE_SET in mesh.attributes:
            _write(mesh, PREV_FACE_SET, "INT", face_values(mesh, FACE_SET))
            _remove(mesh, FACE_SET)
        # Face set ids start at 1.
        _write(mesh, FACE_SET, "INT", leaves + 1)
        state.wrote_face_sets = True
    if "vertex_groups" in outputs and "smooth_weights" in outputs:
        from . import rigging

        rigging.write_weights(obj, rigging.build(obj, blend=result.parameters.get("blend_width")))
    elif "vertex_groups" in outputs:
        _write_vertex_groups(obj, state, leaves, arrays, result.face_area, n_nodes - 1)
    if "part_groups" in outputs and level.max(initial=0) > 1:
        _write_part_groups(obj, state, labels, arrays, result.face_area, n_parts)
    if "materials" in outputs:
        _write_materials(obj, state, leaves)

    state.has_result = True
    state.explained_variance = [float(x) for x in result.explained_variance_ratio[:4]]
    state.seconds = float(sum(result.stage_seconds.values()))
    state.report = "\n".join(result.messages)
    state.active_part = 0
    active.restore()
    mesh.update()


def vertex_weights(labels, arrays, face_area, n_parts):
    """(n_vertices, n_parts + 1) skinning weights: the share of each vertex's surrounding
    face area that lies in each part. Rows sum to 1; vertices on no face get all zeros."""
    n = len(arrays.vertices)
    corner_face = arrays.corner_face
    area = np.asarray(face_area, np.float64)
    # A tiny floor so that vertices touching only zero-area faces still get weights.
    area = area + 1e-12 * (area.mean() if len(area) and area.mean() > 0 else 1.0)
    corner_area = area[corner_face]
    k = n_parts + 1
    index = arrays.corner_vertex * k + labels[corner_face]
    share = np.bincount(index, weights=corner_area, minlength=n * k).reshape(n, k)
    total = share.sum(axis=1, keepdims=True)
    return np.divide(share, total, out=np.zeros_like(share), where=total > 0)


def _write_vertex_groups(obj, state, leaves, arrays, face_area, n_nodes):
    """One group per node of the tree, over the faces it owns (its leaf faces): the
    groups of a vertex sum to 1, the set an armature deforms with."""
    weights = vertex_weights(leaves, arrays, face_area, n_nodes)
    for part in state.parts:
        group = obj.vertex_groups.new(name=part.name)
        part.vertex_group = group.name
        fill_group(group, weights[:, part.label])


def _write_part_groups(obj, state, labels, arrays, face_area, n_parts):
    """One more group per level-1 part, over the part with all its sub-parts."""
    weights = vertex_weights(labels, arrays, face_area, n_parts)
    for part in state.parts:
        if part.level == 1:
            group = obj.vertex_groups.new(name=subtree_group_name(part.name))
            part.subtree_group = group.name
            fill_group(group, weights[:, part.label])


def fill_group(group, w):
    """Add the vertices with weight w > 0 to `group`."""
    inside = np.flatnonzero(w >= 1.0)
    if len(inside):
        group.add(inside.tolist(), 1.0, "REPLACE")
    # VertexGroup.add takes one weight per call, so border vertices go by distinct weight.
    border = np.flatnonzero((w > 0.0) & (w < 1.0))
    values, which = np.unique(w[border], return_inverse=True)
    order = np.argsort(which, kind="stable")
    for value, members in zip(values, np.split(border[order], np.cumsum(np.bincount(which))[:-1])):
        group.add(members.tolist(), float(value), "REPLACE")


def _write_face_maps(obj, state, labels):
    """Blender < 4.0: real face maps. A face is in one face map at most, so the user's
    assignment is saved and restored by Clear."""
    mesh = obj.data
    state.had_face_maps = len(mesh.face_maps) > 0
    if state.had_face_maps:
        values = np.empty(len(mesh.polygons), np.int32)
        mesh.face_maps[0].data.foreach_get("value", values)
        _write(mesh, PREV_FACE_MAP, "INT", values)
    first = len(obj.face_maps)
    for part in state.parts:
        part.face_map = obj.face_maps.new(name=part.name).name
    if not len(mesh.face_maps):
        mesh.face_maps.new()
    mesh.face_maps[0].data.foreach_set("value", (labels + first).astype(np.int32))


def _material(name, label):
    """PCASeg's material for a part name and colour (`label`: part_colour's), shared by
    every object that uses it."""
    full = MATERIAL_PREFIX + name
    mat = bpy.data.materials.get(full)
    if mat is not None and mat.library is None and mat.get(MATERIAL_MARK) == label:
        return mat
    mat = bpy.data.materials.new(full)
    mat[MATERIAL_MARK] = label
    colour = part_colour(label)
    mat.diffuse_color = colour  # what Solid mode shows
    if bpy.app.version < (5, 0, 0):
        mat.use_nodes = True  # from 5.0 materials always have nodes
    bsdf = mat.node_tree.nodes.get("Principled BSDF") if mat.node_tree else None
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = colour
    return mat


def _write_materials(obj, state, labels):
    mesh = obj.data
    state.had_material_index = "material_index" in mesh.attributes
    previous = _material_indices(mesh)
    _write(mesh, PREV_MATERIAL, "INT", previous)
    state.n_user_slots = len(mesh.materials)
    for part in state.parts:
        mesh.materials.append(_material(part.name, part.colour_index))
    set_material_indices(mesh, (labels + state.n_user_slots).astype(np.int32))


def _material_indices(mesh):
    """Every face's material index (0 where the mesh has none)."""
    if bpy.app.version >= (4, 0, 0):  # an attribute: read at a fraction of the polygons' cost
        attr = mesh.attributes.get("material_index")
        if attr is None:
            return np.zeros(len(mesh.polygons), np.int32)
        return face_values(mesh, "material_index")
    previous = np.empty(len(mesh.polygons), np.int32)
    mesh.polygons.foreach_get("material_index", previous)
    return previous


def set_material_indices(mesh, values):
    """(Through the attribute where Blender has one: Move Cut's live step writes them; the
    polygons' foreach_set took 21 ms of a 100k-face step.)"""
    if bpy.app.version >= (4, 0, 0):
        attr = mesh.attributes.get("material_index") or mesh.attributes.new(
            "material_index", "INT", "FACE")
        attr.data.foreach_set("value", values)
    else:
        mesh.polygons.foreach_set("material_index", values)


# --- rename ------------------------------------------------------------------------------

def rename_part(obj, part):
    """Propagate a part's new name to its vertex group, attribute, face map and material."""
    new = part.name.strip()
    if not new or new == part.applied_name:
        if part.name != part.applied_name:
            part["name"] = part.applied_name  # refuse an empty name without a callback loop
        return
    mesh = obj.data
    group = obj.vertex_groups.get(part.vertex_group) if part.vertex_group else None
    if group is not None:
        group.name = new
        part.vertex_group = group.name
    from . import rigging

    rigging.rename_node(obj, part.label, new)  # the bone and its skin weights
    group = obj.vertex_groups.get(part.subtree_group) if part.subtree_group else None
    if group is not None:
        group.name = subtree_group_name(new)
        part.subtree_group = group.name
    attr = _get(mesh, part.attribute) if part.attribute else None
    if attr is not None:
        attr.name = mask_attribute_name(new)
        part.attribute = attr.name
    if HAS_FACE_MAPS and part.face_map:
        fmap = obj.face_maps.get(part.face_map)
        if fmap is not None:
            fmap.name = new
            part.face_map = fmap.name
    slot = obj.pcaseg.n_user_slots + part.label
    if PREV_MATERIAL in mesh.attributes and slot < len(mesh.materials) and _is_own(mesh.materials[slot]):
        old = mesh.materials[slot]
        mesh.materials[slot] = _material(new, part.colour_index)
        if old.users == 0:
            bpy.data.materials.remove(old)
    part["name"] = new
    part.applied_name = new


def _is_own(mat):
    return mat is not None and mat.library is None and MATERIAL_MARK in mat


# --- clear -------------------------------------------------------------------------------

def clear(obj, keep=()):
    """Remove everything PCASeg wrote on obj and restore what it overwrote (but the
    outputs named in `keep`, see write). Returns True when there was something to clear."""
    mesh = obj.data
    state = obj.pcaseg
    from . import rigging

    rigged = rigging.remove(obj)
    found = state.has_result or any(n in mesh.attributes for n in OWN_ATTRIBUTES)
    if not found:
        return rigged
    active = ActiveIndices(obj)
    for part in state.parts:
        for name in (part.vertex_group, part.subtree_group):
            group = obj.vertex_groups.get(name) if name else None
            if group is not None:
                obj.vertex_groups.remove(group)
        if part.attribute:
            _remove(mesh, part.attribute)
    if HAS_FACE_MAPS:
        _clear_face_maps(obj, state)
    if state.wrote_face_sets:
        _remove(mesh, FACE_SET)
        if PREV_FACE_SET in mesh.attributes:
            _write(mesh, FACE_SET, "INT", face_values(mesh, PREV_FACE_SET))
            _remove(mesh, PREV_FACE_SET)
    _clear_materials(obj, state)
    if "plots" not in keep:
        images.remove_plots(obj)
    for name in OWN_ATTRIBUTES:
        if "analysis" not in keep or name not in (PROTRUSION_ATTRIBUTE, C1_ATTRIBUTE):
            _remove(mesh, name)
    state.parts.clear()
    state.has_result = False
    state.hand_edits = 0
    state.cut_pending = state.cut_moved = 0.0
    state.cut_part = ""
    state.result_stamp += 1
    state.wrote_face_sets = False
    state.report = ""
    state.explained_variance = (0.0, 0.0, 0.0, 0.0)
    active.restore()
    mesh.update()
    return True


def _clear_face_maps(obj, state):
    names = {p.face_map for p in state.parts if p.face_map}
    # Ours were appended after the user's: removing them leaves the user's indices as they were.
    for fmap in reversed(list(obj.face_maps)):
        if fmap.name in names:
            obj.face_maps.remove(fmap)
    mesh = obj.data
    if PREV_FACE_MAP in mesh.attributes and len(mesh.face_maps):
        mesh.face_maps[0].data.foreach_set("value", face_values(mesh, PREV_FACE_MAP))
    elif names and len(mesh.face_maps) and not state.had_face_maps:
        mesh.face_maps.remove(mesh.face_maps[0])
    _remove(mesh, PREV_FACE_MAP)


def _clear_materials(obj, state):
    mesh = obj.data
    if PREV_MATERIAL not in mesh.attributes:
        return
    previous = face_values(mesh, PREV_MATERIAL)
    removed = []
    if all(_is_own(m) for m in mesh.materials):
        # pop() of the last slot leaves an empty slot on the object; clear() does not.
        removed = list(mesh.materials)
        mesh.materials.clear()
    for index in reversed(range(state.n_user_slots, len(mesh.materials))):
        if _is_own(mesh.materials[index]):
            removed.append(mesh.materials.pop(index=index))
    set_material_indices(mesh, previous)
    if not state.had_material_index:
        _remove(mesh, "material_index")
    _remove(mesh, PREV_MATERIAL)
    for mat in removed:
        if mat is not None and mat.users == 0:
            bpy.data.materials.remove(mat)
