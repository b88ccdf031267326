"""Pose PCASeg's armature in Blender and measure the skin (issue 13); compare with
Blender's automatic (bone heat) weights on the same armature.

    .venv/bin/python -m bench.rig_pose                 # creatures 0-5 and PSB 1, 2
    .venv/bin/python -m bench.rig_pose --auto          # also ARMATURE_AUTO side by side

For every mesh: one level-1 limb bone (the first with a child, else the first) is turned
by 60 degrees. Reported: the largest move of a vertex that its bone's subtree does not
weigh (in units of the mesh's size), the largest stretch of an edge in the blend zone,
the largest per-edge weight change in blend zones, the largest weight another limb
carries on a limb's vertex.
"""

import argparse
import math
import sys

import numpy as np

ANGLE = 60.0


def mesh_object(name, vertices, faces):
    import bpy

    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(np.asarray(vertices).tolist(), [], np.asarray(faces).tolist())
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def creature_tree(c):
    """The ground-truth part tree of a bench creature, as rigging.create_armature takes it."""
    names = [f"{n} {j}" for j, n in enumerate(c.leaf_names)]
    names[0] = "Body"
    return c.leaf_labels, c.leaf_parent, c.joints[1:], names


def psb_tree(path):
    """(vertices, faces, tree) of a PSB mesh decomposed with depth 2."""
    from pcaseg_addon.core import decompose
    from pcaseg_addon.psb_io import read_off

    vertices, faces = read_off(path)
    r = decompose(vertices, faces, depth=2)
    return vertices, faces, (r.leaves, r.parent, r.joints, r.node_names)


def weights(obj, names):
    """(n_vertices, len(names)) weights of the vertex groups `names` (0 where absent)."""
    index = {obj.vertex_groups[n].index: i for i, n in enumerate(names) if n in obj.vertex_groups}
    w = np.zeros((len(obj.data.vertices), len(names)))
    for v in obj.data.vertices:
        for g in v.groups:
            if g.group in index:
                w[v.index, index[g.group]] = g.weight
    return w


def positions(obj):
    import bpy

    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    co = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    evaluated.to_mesh_clear()
    return co.reshape(-1, 3)


def edges(obj):
    e = np.empty(len(obj.data.edges) * 2, np.int64)
    obj.data.edges.foreach_get("vertices", e)
    return e.reshape(-1, 2)


def subtree(arm, bone_name):
    bone = arm.data.bones[bone_name]
    return [bone.name] + [b.name for b in bone.children_recursive]


def pick_bone(arm):
    """A level-1 limb bone: the first with children (a chain to bend), else the first."""
    top = [b for b in arm.data.bones if b.parent is not None and b.parent.parent is None]
    chains = [b for b in top if b.children]
    return (chains or top)[0].name


def pose_measure(obj, arm, bone_name, angle=ANGLE, vertex_node=None, parent=None, names=None):
    """Turn bone_name by `angle` degrees about its X axis and measure obj's skin; with the
    rig's vertex_node, parent and names also the largest move of the other limbs' vertices
    (those of nodes neither in the turned subtree nor its parent)."""
    import bpy

    bones = [b.name for b in arm.data.bones]
    w = weights(obj, bones)
    rest = positions(obj)
    size = float(np.linalg.norm(np.ptp(rest, axis=0)))
    inside = [bones.index(n) for n in subtree(arm, bone_name)]
    share = w[:, inside].sum(axis=1)  # the turned limb's share of each vertex
    pose = arm.pose.bones[bone_name]
    pose.rotation_mode = "XYZ"
    pose.rotation_euler = (math.radians(angle), 0.0, 0.0)
    bpy.context.view_layer.update()
    moved = positions(obj)
    pose.rotation_euler = (0.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    e = edges(obj)
    shift = np.linalg.norm(moved - rest, axis=1) / size
    outside = share <= 0
    zone = (share > 0) & (share < 1)
    in_zone = zone[e[:, 0]] | zone[e[:, 1]]
    stretch = np.linalg.norm(moved[e[:, 0]] - moved[e[:, 1]], axis=1) / \
        np.maximum(np.linalg.norm(rest[e[:, 0]] - rest[e[:, 1]], axis=1), 1e-300)
    other = {}
    if vertex_node is not None:
        nodes = [names.index(n) for n in subtree(arm, bone_name)]
        keep = np.isin(vertex_node, nodes + [int(parent[nodes[0]])])
        other = dict(other_limbs_move=float(shift[~keep & (vertex_node >= 0)].max(initial=0.0)))
    return dict(other, bone=bone_name, outside_move=float(shift[outside].max(initial=0.0)),
                outside_vertices=int(outside.sum()),
                zone_stretch=float(stretch[in_zone].max(initial=1.0)),
                zone_shrink=float(stretch[in_zone].min(initial=1.0)),
                zone_vertices=int(zone.sum()))


def bleed(w, parent, vertex_limb):
    """Largest weight a vertex carries from a bone that is neither its own node, nor its
    parent, nor a child (per vertex_limb, the node of each vertex), and the share of
    vertices carrying any such weight above 0.01."""
    n = len(parent)
    ok = np.eye(n, dtype=bool)
    for k in range(1, n):
        ok[k, parent[k]] = ok[parent[k], k] = True
    foreign = w * ~ok[vertex_limb]
    most = foreign.max(axis=1)
    return float(most.max(initial=0.0)), float((most > 0.01).mean())


def edge_weight_change(w, e):
    """Largest and 99th-percentile change of any weight along an edge of a blend zone."""
    change = np.abs(w[e[:, 0]] - w[e[:, 1]]).max(axis=1)
    change = change[change > 0]
    return float(change.max(initial=0.0)), float(np.quantile(change, 0.99)) if len(change) else 0.0


def auto_copy(obj, arm):
    """A copy of obj with no vertex groups, parented to arm with Blender's automatic weights."""
    import bpy

    copy = obj.copy()
    copy.data = obj.data.copy()
    copy.vertex_groups.clear()
    for m in list(copy.modifiers):
        copy.modifiers.remove(m)
    copy.parent = None
    copy.matrix_world = obj.matrix_world
    bpy.context.scene.collection.objects.link(copy)
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    copy.select_set(True)
    arm.select_set(True)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    return copy


def measure(name, obj, arm, rig, auto=False):
    names = list(rig.names)  # the rig's node order (Blender keeps bones in its own)
    vertex_node = rig.vertex_node
    row = dict(mesh=name, vertices=len(obj.data.vertices), bones=len(names))
    w = weights(obj, names)
    row["sum_error"] = float(np.abs(w.sum(axis=1) - 1).max())
    row["bleed_max"], row["bleed_share"] = bleed(w, rig.parent, np.maximum(vertex_node, 0))
    row["edge_change"], row["edge_change_p99"] = edge_weight_change(w, edges(obj))
    bone = pick_bone(arm)
    row.update(pose_measure(obj, arm, bone, vertex_node=vertex_node, parent=rig.parent, names=names))
    if auto:
        copy = auto_copy(obj, arm)
        wa = weights(copy, names)
        row["auto_bleed_max"], row["auto_bleed_share"] = bleed(wa, rig.parent, np.maximum(vertex_node, 0))
        a = pose_measure(copy, arm, bone, vertex_node=vertex_node, parent=rig.parent, names=names)
        row["auto_other_limbs_move"] = a["other_limbs_move"]
        # Outside the turned limb and its blend zone as our weights define them.
        row.update(_auto_outside(copy, arm, bone, w, names))
        row["auto_zone_stretch"] = a["zone_stretch"]
        bpy_remove(copy)
    return row


def _auto_outside(copy, arm, bone, ours, names):
    """Move of the auto-weighted copy's vertices that OUR weights keep out of the turned
    limb and its blend zone (the other limbs and the body)."""
    import bpy

    rest = positions(copy)
    size = float(np.linalg.norm(np.ptp(rest, axis=0)))
    inside = [names.index(n) for n in subtree(arm, bone)]
    outside = ours[:, inside].sum(axis=1) <= 0
    pose = arm.pose.bones[bone]
    pose.rotation_euler = (math.radians(ANGLE), 0.0, 0.0)
    bpy.context.view_layer.update()
    moved = positions(copy)
    pose.rotation_euler = (0.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    shift = np.linalg.norm(moved - rest, axis=1) / size
    return dict(auto_outside_move=float(shift[outside].max(initial=0.0)),
                auto_outside_moved_share=float((shift[outside] > 1e-6).mean()))


def bpy_remove(obj):
    import bpy

    data = obj.data
    bpy.data.objects.remove(obj)
    bpy.data.meshes.remove(data)


def rig_mesh(name, vertices, faces, tree, blend=None):
    import bpy
    from pcaseg_addon.blender import rigging

    obj = mesh_object(name, vertices, faces)
    rig = rigging.build(obj, tree, blend)
    arm = rigging.create_armature(bpy.context, obj, rig=rig)
    return obj, arm, rig


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--auto", action="store_true", help="also Blender's automatic weights")
    p.add_argument("--creatures", type=int, nargs="*", default=list(range(6)))
    p.add_argument("--psb", nargs="*", default=["1", "2"])
    p.add_argument("--blend", type=float, default=None, help="blend width (default: the add-on's)")
    args = p.parse_args(argv)
    import bpy
    import pcaseg_addon
    from bench.creatures import hard_creature
    from pcaseg_addon import blender_registration

    rows = []
    for i in args.creatures:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        if not blender_registration.is_registered():
            pcaseg_addon.register()
        c = hard_creature(i)
        obj, arm, rig = rig_mesh(f"creature{i}", c.vertices, c.faces, creature_tree(c), args.blend)
        rows.append(measure(f"creature {i}", obj, arm, rig, args.auto))
        print(rows[-1], flush=True)
    for k in args.psb:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        if not blender_registration.is_registered():
            pcaseg_addon.register()
        v, f, tree = psb_tree(f"/work/shared/data/psb/off/{k}.off")
        obj, arm, rig = rig_mesh(f"psb{k}", v, f, tree, args.blend)
        rows.append(measure(f"PSB {k}", obj, arm, rig, args.auto))
        print(rows[-1], flush=True)
    keys = [k for k in rows[0] if k != "mesh"]
    print("| mesh | " + " | ".join(keys) + " |")
    for r in rows:
        print(f"| {r['mesh']} | " + " | ".join(
            f"{r.get(k):.3g}" if isinstance(r.get(k), float) else str(r.get(k)) for k in keys) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
