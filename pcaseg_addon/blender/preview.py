"""Batch previews: Workbench renders of decomposed objects from several views, tiled.

``render_views(objects, path)`` renders the objects (and nothing else of the scene:
every other object is hidden from the render meanwhile, so the default cube of a
factory scene never shows) from the front, the side, the top and three-quarters,
each with an orthographic camera that frames the objects' vertices, coloured by
part (the parts' materials), and writes one PNG of the tiles, each labelled with
its view. Which way is up and where the front is come from the mesh itself
(view_axes.py: Z up, or Y up when the mesh stands on Y; a flat mesh face-on, from
the front, the back and both three-quarters). The scene's settings and the
objects' visibility are restored after.
"""

import os
import tempfile

import bpy
import numpy as np

from .. import font, view_axes
from . import images

BACKGROUND = (0.94, 0.94, 0.93)  # sRGB, behind the objects
MARGIN = 1.08  # the objects fill 1 / MARGIN of a tile


def _world_vertices(objects):
    points = []
    for obj in objects:
        mesh = obj.data
        co = np.empty(len(mesh.vertices) * 3, np.float64)
        mesh.vertices.foreach_get("co", co)
        m = np.array(obj.matrix_world, np.float64)
        co = co.reshape(-1, 3)
        points.append(co @ m[:3, :3].T + m[:3, 3])
    return np.concatenate(points) if points else np.zeros((1, 3))


def _camera_basis(direction, up_hint):
    """Right, up and back unit vectors of a camera looking along -direction, the
    picture's up as near up_hint as it can be."""
    back = np.asarray(direction, np.float64)
    back = back / np.linalg.norm(back)
    right = np.cross(np.asarray(up_hint, np.float64), back)
    right /= np.linalg.norm(right)
    return right, np.cross(back, right), back


def _frame(points, direction, up_hint, aspect):
    """(centre, ortho_scale, depth) of a camera along direction framing the points."""
    right, up, back = _camera_basis(direction, up_hint)
    x, y, z = points @ right, points @ up, points @ back
    mid = np.array([(x.max() + x.min()) / 2, (y.max() + y.min()) / 2])
    width, height = x.max() - x.min(), y.max() - y.min()
    # ortho_scale spans the tile's longer side (sensor fit AUTO).
    span = max(width, height * aspect) if aspect >= 1 else max(width / aspect, height)
    span = max(span * MARGIN, 1e-6)
    # a flat mesh seen face-on has no depth: keep the camera a tile's width away
    depth = max(z.max() - z.min(), 0.1 * span)
    centre = mid[0] * right + mid[1] * up + (z.max() + depth) * back
    return centre, right, up, back, span, depth


def render_views(objects, path, size=(800, 600), views=None, columns=2):
    """Render the objects from each view with Workbench and write the tiles as one PNG.

    `views`: [(label, direction towards the camera, picture's up)], default from the
    mesh (view_axes.views). `size` is the whole picture's; each tile gets an equal share.
    """
    from mathutils import Matrix

    objects = list(objects)
    if not objects:
        raise RuntimeError("nothing to preview")
    scene = bpy.context.scene
    points = _world_vertices(objects)
    views = view_axes.views(points) if views is None else views
    rows = -(-len(views) // columns)
    tile_w, tile_h = size[0] // columns, size[1] // rows

    render, shading = scene.render, scene.display.shading
    saved = dict(camera=scene.camera, engine=render.engine, x=render.resolution_x,
                 y=render.resolution_y, pct=render.resolution_percentage, path=render.filepath,
                 fmt=render.image_settings.file_format, mode=render.image_settings.color_mode,
                 transparent=render.film_transparent, light=shading.light,
                 colour=shading.color_type, outline=shading.show_object_outline)
    keep = {obj.name for obj in objects}
    hidden = [o for o in scene.objects if o.name not in keep and not o.hide_render]
    shown = [o for o in objects if o.hide_render]
    cam_data = bpy.data.cameras.new("~pcaseg-preview")
    cam_data.type = "ORTHO"
    cam = bpy.data.objects.new("~pcaseg-preview", cam_data)
    scene.collection.objects.link(cam)
    canvas = np.empty((rows * tile_h, columns * tile_w, 3))
    canvas[:] = BACKGROUND
    folder = tempfile.mkdtemp(prefix="pcaseg-preview-")
    try:
        for o in hidden:
            o.hide_render = True
        for o in shown:
            o.hide_render = False
        scene.camera = cam
        render.engine = "BLENDER_WORKBENCH"
        render.resolution_x, render.resolution_y = tile_w, tile_h
        render.resolution_percentage = 100
        render.image_settings.file_format = "PNG"
        render.image_settings.color_mode = "RGBA"
        render.film_transparent = True
        shading.light = "STUDIO"
        shading.color_type = "MATERIAL"
        shading.show_object_outline = True
        for i, (label, direction, up_hint) in enumerate(views):
            centre, right, up, back, span, depth = _frame(points, direction, up_hint, tile_w / tile_h)
            basis = Matrix([[right[k], up[k], back[k], centre[k]] for k in range(3)]
                           + [[0.0, 0.0, 0.0, 1.0]])
            cam.matrix_world = basis
            cam_data.ortho_scale = span
            cam_data.clip_start = depth * 1e-3
            cam_data.clip_end = depth * 3
            bpy.context.view_layer.update()
            tile_path = os.path.join(folder, f"view{i}.png")
            render.filepath = tile_path
            bpy.ops.render.render(write_still=True)
            if not os.path.isfile(tile_path):
                raise RuntimeError(f"the {label} view of the preview was not rendered")
            rgba = images.read_png(tile_path)
            alpha = rgba[..., 3:4]
            tile = rgba[..., :3] * alpha + np.asarray(BACKGROUND) * (1 - alpha)
            r, c = divmod(i, columns)
            canvas[r * tile_h:(r + 1) * tile_h, c * tile_w:(c + 1) * tile_w] = tile[:tile_h, :tile_w]
            font.text(canvas[r * tile_h:(r + 1) * tile_h, c * tile_w:(c + 1) * tile_w],
                        label, 8, 8, colour=(0.35, 0.35, 0.35))
        # thin separators between the tiles
        for c in range(1, columns):
            canvas[:, c * tile_w] = (0.8, 0.8, 0.8)
        for r in range(1, rows):
            canvas[r * tile_h] = (0.8, 0.8, 0.8)
        images.save_png(canvas, os.path.abspath(path))
    finally:
        scene.camera = saved["camera"]
        render.engine = saved["engine"]
        render.resolution_x, render.resolution_y = saved["x"], saved["y"]
        render.resolution_percentage = saved["pct"]
        render.filepath = saved["path"]
        render.image_settings.file_format = saved["fmt"]
        render.image_settings.color_mode = saved["mode"]
        render.film_transparent = saved["transparent"]
        shading.light, shading.color_type = saved["light"], saved["colour"]
        shading.show_object_outline = saved["outline"]
        for o in hidden:
            o.hide_render = False
        for o in shown:
            o.hide_render = True
        bpy.data.objects.remove(cam)
        bpy.data.cameras.remove(cam_data)
        for name in os.listdir(folder):
            os.remove(os.path.join(folder, name))
        os.rmdir(folder)
    if not os.path.isfile(path):
        raise RuntimeError(f"the preview {path} was not written")
