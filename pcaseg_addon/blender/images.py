"""The PCA plot and protrusion histogram as Blender images, packed into the .blend."""

import bpy
import numpy as np

from .. import plots


def to_pixels(canvas):
    """Blender's pixel order (bottom row first, RGBA floats) from an (H, W, 3) canvas."""
    h, w, _ = canvas.shape
    rgba = np.concatenate([canvas, np.ones((h, w, 1))], axis=2)[::-1]
    return rgba.astype(np.float32).ravel()


def canvases(result):
    """{"pca": canvas, "protrusion": canvas} for a core result."""
    names = [part["name"] for part in result.parts]
    return {"pca": plots.pca_plot(result.projection, result.labels, result.explained_variance_ratio,
                                  names=names),
            "protrusion": plots.protrusion_histogram(result.protrusion, result.face_area)}


def _image(name, canvas):
    h, w, _ = canvas.shape
    image = bpy.data.images.new(name, w, h)
    image.pixels.foreach_set(to_pixels(canvas))
    image.update()  # else the Image Editor draws a stale texture
    return image


def write_plots(obj, result):
    """New images "PCASeg PCA <object>" and "PCASeg Protrusion <object>" on obj's result."""
    state = obj.pcaseg
    pictures = canvases(result)
    for prop, key, title in (("pca_image", "pca", "PCA"), ("protrusion_image", "protrusion", "Protrusion")):
        image = _image(f"PCASeg {title} {obj.name}", pictures[key])
        image.pack()  # generated pixels are lost on save unless packed
        setattr(state, prop, image)


def remove_plots(obj):
    state = obj.pcaseg
    for prop in ("pca_image", "protrusion_image"):
        image = getattr(state, prop)
        setattr(state, prop, None)
        if image is not None and image.library is None:
            bpy.data.images.remove(image)


def save_png(canvas, path):
    """Write a canvas as a PNG file through a temporary Blender image."""
    image = _image("~pcaseg-plot", canvas)
    try:
        image.filepath_raw = path
        image.file_format = "PNG"
        image.save()
    finally:
        bpy.data.images.remove(image)


def read_png(path):
    """(H, W, 4) float sRGB pixels (RGBA) of a PNG file, top row first."""
    image = bpy.data.images.load(path)
    try:
        w, h = image.size
        pixels = np.empty(w * h * 4, np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(h, w, 4)[::-1]
