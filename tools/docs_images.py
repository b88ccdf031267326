"""The README's panel, Show, F3 and plot pictures, cut from the GUI test's screenshots.

    ./run_tests.sh gui && .venv/bin/python -m tools.docs_images [--gui build/test-results/gui]

tests/gui (Debian's Blender 3.4 under Xvfb, 1600x900) saves the whole window and crops of
the sidebar and the 3D viewport; this keeps the part worth showing of each, as 8-bit RGB
PNGs in docs/images/:

- panel.png: the sidebar at its default width, top (settings, Advanced) and scrolled to
  the results, side by side;
- show-parts.png, show-protrusion.png, show-c1.png, show-off.png: the viewport with each
  Show choice and its legend;
- f3-search.png: F3 "decompose" finding Decompose in the Object menu;
- pca-plot.png: the PCA plot image Decompose makes;
- status-finished.png, status-cancelled.png: the status bar after Decompose and after Esc;
- edit-1-assign.png, edit-2-move-cut.png, edit-3-redecompose.png: fixing a result by hand
  (faces selected in Edit Mode with the edit tools in the sidebar, the Cut slider of a
  part while it moves, the result after Re-decompose Part).
"""

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _load(path):
    import bpy

    image = bpy.data.images.load(str(path))
    w, h = image.size
    pixels = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(h, w, 4)[::-1, :, :3]  # top row first


def _save(rgb, path):
    import bpy

    h, w, _ = rgb.shape
    image = bpy.data.images.new(path.stem, w, h)
    rgba = np.concatenate([rgb, np.ones((h, w, 1), np.float32)], axis=2)[::-1]
    image.pixels.foreach_set(rgba.astype(np.float32).ravel())
    image.filepath_raw = str(path)
    image.file_format = "PNG"
    bpy.context.scene.render.image_settings.color_mode = "RGB"
    bpy.context.scene.render.image_settings.compression = 100
    image.save_render(str(path))
    bpy.data.images.remove(image)
    print(f"{path.relative_to(ROOT)}: {w}x{h}, {path.stat().st_size // 1024} KB")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gui", type=Path, default=ROOT / "build" / "test-results" / "gui")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "images")
    args = parser.parse_args(argv)
    gui, out = args.gui, args.out
    top, bottom = _load(gui / "panel.png"), _load(gui / "panel-results.png")
    gap = np.full((top.shape[0], 12, 3), 0.18, np.float32)
    _save(np.concatenate([top, gap, bottom], axis=1), out / "panel.png")
    for mode in ("parts", "protrusion", "c1", "off"):
        view = _load(gui / f"show-{mode}.png")
        _save(view[100:760, 54:974], out / f"show-{mode}.png")  # the creature and the legend
    window = _load(gui / "f3_search.png")
    _save(window[400:700, 420:1000], out / "f3-search.png")
    _save(_load(gui / "pca-plot.png"), out / "pca-plot.png")
    for name in ("status-finished.png", "status-cancelled.png"):
        _save(_load(gui / name), out / name)
    # The hand edits: the creature and the sidebar (with the Cut slider under the list).
    for shot, name, top, left in (("edit-assign-selected.png", "edit-1-assign.png", 60, 380),
                                  ("edit-cut-slider-live.png", "edit-2-move-cut.png", 60, 380),
                                  ("edit-redecompose.png", "edit-3-redecompose.png", 60, 380)):
        view = _load(gui / shot)
        _save(np.concatenate([view[top:720, left:960], view[top:720, -222:-22]], axis=1),
              out / name)


if __name__ == "__main__":
    main()
