"""Pictures of posed rigs (issue 13): a hard creature and a PSB human with PCASeg's armature
and smooth weights, a limb chain bent, rendered with Workbench (skin in X-ray so that the
bones, drawn as octahedra, show through).

    .venv/bin/python -m bench.rig_pictures docs/images
"""

import math
import sys
from pathlib import Path

import numpy as np

from bench import rig_pose


def bone_mesh(arm, name="Bones"):
    """The posed bones as octahedra (Blender's own bone shape), one mesh in world space."""
    import bpy

    verts, faces = [], []
    for pb in arm.pose.bones:
        head = np.array(arm.matrix_world @ pb.head)
        tail = np.array(arm.matrix_world @ pb.tail)
        y = tail - head
        length = np.linalg.norm(y)
        if length <= 0:
            continue
        y /= length
        x = np.array(arm.matrix_world.to_3x3() @ pb.x_axis)
        z = np.cross(x, y)
        r = 0.1 * length
        mid = head + 0.1 * length * y
        base = len(verts)
        verts += [head, mid + r * x, mid + r * z, mid - r * x, mid - r * z, tail]
        for i in range(4):
            a, b = base + 1 + i, base + 1 + (i + 1) % 4
            faces += [(base, b, a), (a, b, base + 5)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([list(map(float, v)) for v in verts], [], faces)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def render(objects, path, view=(0.0, -1.0, 0.25), up=(0.0, 0.0, 1.0), size=(900, 900)):
    import bpy
    from mathutils import Vector

    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.film_transparent = False
    shading = scene.display.shading
    shading.color_type = "OBJECT"
    shading.show_xray = True
    shading.xray_alpha = 0.3
    points = np.concatenate([np.array([list(o.matrix_world @ Vector(c)) for c in o.bound_box])
                             for o in objects])
    centre = 0.5 * (points.min(0) + points.max(0))
    extent = float(np.ptp(points, axis=0).max())
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = 1.15 * extent
    cam = bpy.data.objects.new("Camera", cam_data)
    scene.collection.objects.link(cam)
    direction = Vector(view).normalized()
    cam.location = Vector(centre.tolist()) - 3 * extent * direction
    y = Vector(up) - Vector(up).dot(direction) * direction  # the picture's up
    y.normalize()
    x = direction.cross(y)  # right-handed: X = Y x Z with Z = -direction
    from mathutils import Matrix

    cam.rotation_euler = Matrix((x, y, -direction)).transposed().to_euler()
    cam_data.clip_end = 10 * extent
    scene.camera = cam
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)


def posed(obj, arm, turns):
    import bpy

    for name, degrees, axis in turns:
        pb = arm.pose.bones[name]
        pb.rotation_mode = "XYZ"
        angles = [0.0, 0.0, 0.0]
        angles[axis] = math.radians(degrees)
        pb.rotation_euler = angles
    bpy.context.view_layer.update()
    obj.color = (0.75, 0.75, 0.78, 1.0)
    bones = bone_mesh(arm)
    bones.color = (1.0, 0.45, 0.05, 1.0)
    return bones


def chain(arm, first):
    names = [first]
    bone = arm.data.bones[first]
    while len(bone.children) == 1:
        bone = bone.children[0]
        names.append(bone.name)
    return names


def main(argv=None):
    import bpy
    import pcaseg_addon
    from bench.creatures import hard_creature
    from pcaseg_addon import blender_registration

    out = Path((argv or sys.argv[1:] or ["docs/images"])[0])
    out.mkdir(parents=True, exist_ok=True)
    jobs = [("rig-creature.png", "creature"), ("rig-human.png", "human")]
    for filename, kind in jobs:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        if not blender_registration.is_registered():
            pcaseg_addon.register()
        if kind == "creature":
            c = hard_creature(5)
            obj, arm, rig = rig_pose.rig_mesh("Creature", c.vertices, c.faces, rig_pose.creature_tree(c))
            view = (0.3, -1.0, 0.3)
        else:
            v, f, tree = rig_pose.psb_tree("/work/shared/data/psb/off/2.off")
            obj, arm, rig = rig_pose.rig_mesh("Human", v, f, tree)
            # Facing the front: across the mirror plane's normal and the body's bone.
            up = rig.tail[0] - rig.head[0]
            side = rig.mirror_plane[:3] if rig.mirror_plane is not None else np.array([1.0, 0, 0])
            front = np.cross(up, side)
            front = front / np.linalg.norm(front)
            view = tuple((front + 0.8 * side - 0.1 * up / np.linalg.norm(up)).tolist())
        first = rig_pose.pick_bone(arm)
        if kind == "creature":  # the longest limb, seen across its bend
            top = [b for b in arm.data.bones if b.parent is not None and b.parent.parent is None]
            first = max(top, key=lambda b: sum(arm.data.bones[n].length
                                               for n in chain(arm, b.name))).name
            axis = arm.matrix_world.to_3x3() @ arm.data.bones[first].x_axis
            view = tuple(axis)
        turns = [(n, 45.0 if i == 0 else 60.0, 0) for i, n in enumerate(chain(arm, first))]
        bones = posed(obj, arm, turns)
        up = tuple((rig.tail[0] - rig.head[0]).tolist()) if kind == "human" else (0.0, 0.0, 1.0)
        render([obj, bones], out / filename, view, up)
        print("wrote", out / filename, "turned", [t[0] for t in turns])
    return 0


if __name__ == "__main__":
    sys.exit(main())
