"""A contact sheet: many previews tiled into one picture, each with its name, numpy only.

``contact_sheet(tiles, columns=None, tile_width=400)`` takes [(name, (H, W, 3) sRGB
canvas or None)] and returns one canvas; a missing preview (a mesh that failed) is a
grey tile with its name and "failed", written with font.py. Imports no bpy (``blender/images.py`` saves a canvas as PNG and reads one back).
"""

import numpy as np

from .font import ADVANCE, text


def fit_name(name, width, scale=2):
    """`name` shortened with '..' in the middle to fit `width` pixels."""
    most = max(width // (ADVANCE * scale), 4)
    if len(name) <= most:
        return name
    keep = most - 2
    return name[:(keep + 1) // 2] + ".." + name[len(name) - keep // 2:]


def _resize(canvas, width):
    """Nearest-pixel-centre area average to `width` (keeps the aspect ratio)."""
    h, w = canvas.shape[:2]
    if w == width:
        return canvas
    height = max(1, round(h * width / w))
    if width < w:  # box filter: average the source pixels of each target pixel
        ys = np.linspace(0, h, height + 1).astype(int)
        xs = np.linspace(0, w, width + 1).astype(int)
        rows = np.add.reduceat(canvas, ys[:-1], axis=0) / np.diff(ys)[:, None, None]
        return np.add.reduceat(rows, xs[:-1], axis=1) / np.diff(xs)[None, :, None]
    yi = (np.arange(height) * h / height).astype(int)
    xi = (np.arange(width) * w / width).astype(int)
    return canvas[yi][:, xi]


def contact_sheet(tiles, columns=None, tile_width=400, background=(1.0, 1.0, 1.0),
                  caption_height=40, aspect=0.75):
    """One (H, W, 3) canvas tiling [(name, canvas or None, note)] in reading order.

    Each tile is scaled to `tile_width` and gets its name and, on a second line, its
    note (e.g. "failed" or "4 parts, 3999 faces") underneath. `columns` defaults to about a square sheet.
    """
    tiles = list(tiles)
    n = max(len(tiles), 1)
    columns = columns or int(np.ceil(np.sqrt(n)))
    rows = int(np.ceil(n / columns))
    tile_height = int(round(tile_width * aspect))
    cell_h, gap = tile_height + caption_height, 6
    sheet = np.empty((rows * cell_h + (rows + 1) * gap, columns * tile_width + (columns + 1) * gap, 3))
    sheet[:] = background
    for i, (name, canvas, note) in enumerate(tiles):
        r, c = divmod(i, columns)
        x0, y0 = gap + c * (tile_width + gap), gap + r * (cell_h + gap)
        cell = sheet[y0:y0 + cell_h, x0:x0 + tile_width]
        if canvas is None:
            cell[:tile_height] = (0.85, 0.82, 0.82)
            text(cell, "failed", 10, tile_height // 2 - 7, colour=(0.6, 0.1, 0.1))
        else:
            small = _resize(np.asarray(canvas, np.float64)[..., :3], tile_width)[:tile_height]
            cell[:small.shape[0]] = small
        room = tile_width - 8
        text(cell, fit_name(name, room), 4, tile_height + 5)
        if note:
            text(cell, fit_name(note, room), 4, tile_height + 22, colour=(0.4, 0.4, 0.4))
    return sheet
