"""The viewport legend of the Show choice: a colour ramp with its ticks, or the parts'
colour swatches, drawn with gpu and blf in the bottom-left corner of a 3D viewport."""

import blf
import gpu
from gpu_extras.batch import batch_for_shader

BACKDROP = (0.0, 0.0, 0.0, 0.55)
TEXT = (0.95, 0.95, 0.95, 1.0)
MAX_SWATCHES = 12


def _shader(name):
    # Blender 3.4 knows both names; later versions only the one without "2D_".
    try:
        return gpu.shader.from_builtin(name)
    except ValueError:
        return gpu.shader.from_builtin("2D_" + name)


def _font_size(size):
    try:
        blf.size(0, size)
    except TypeError:  # Blender 3.x wants a dpi
        blf.size(0, size, 72)


def _rectangles(rects, colours):
    """Filled rectangles (x0, y0, x1, y1), each in one RGBA colour or, with a pair of
    colours, shaded from the left colour to the right one."""
    pos, col, idx = [], [], []
    for (x0, y0, x1, y1), colour in zip(rects, colours):
        left, right = colour if len(colour) == 2 else (colour, colour)
        base = len(pos)
        pos += [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        col += [left, right, right, left]
        idx += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    shader = _shader("SMOOTH_COLOR")
    batch_for_shader(shader, "TRIS", {"pos": pos, "color": col}, indices=idx).draw(shader)


def _text(x, y, text):
    blf.position(0, x, y, 0)
    blf.color(0, *TEXT)
    blf.draw(0, text)


def draw(context, legend):
    """Draw legend (display.corner_colours' second value) in context's region."""
    scale = context.preferences.system.ui_scale
    size = int(11 * scale)
    _font_size(size)
    pad, line = int(8 * scale), int(16 * scale)
    x0, y0 = int(60 * scale), int(40 * scale)  # clear of the toolbar and the navigation bar
    gpu.state.blend_set("ALPHA")
    if "swatches" in legend:
        swatches = legend["swatches"][:MAX_SWATCHES]
        more = len(legend["swatches"]) - len(swatches)
        width = max(blf.dimensions(0, name)[0] for name, _ in swatches) + line + 3 * pad
        width = max(width, blf.dimensions(0, legend["title"])[0] + 2 * pad)
        rows = len(swatches) + (1 if more else 0)
        height = (rows + 1) * line + 2 * pad
        _rectangles([(x0, y0, x0 + width, y0 + height)], [BACKDROP])
        top = y0 + height - pad - line
        _text(x0 + pad, top + 4 * scale, legend["title"])
        boxes = []
        for i, (name, srgb) in enumerate(swatches):
            y = top - (i + 1) * line
            boxes.append(((x0 + pad, y + 2 * scale, x0 + pad + line - 4 * scale, y + line - 2 * scale),
                          (*srgb, 1.0)))
        _rectangles([b for b, _ in boxes], [c for _, c in boxes])
        for i, (name, _) in enumerate(swatches):
            _text(x0 + pad + line + pad // 2, top - (i + 1) * line + 5 * scale, name)
        if more:
            _text(x0 + pad, top - (len(swatches) + 1) * line + 5 * scale, f"and {more} more")
    else:
        bar_w, bar_h = int(220 * scale), int(14 * scale)
        width, height = bar_w + 2 * pad, bar_h + 2 * line + 2 * pad
        _rectangles([(x0, y0, x0 + width, y0 + height)], [BACKDROP])
        bx, by = x0 + pad, y0 + pad + line
        colours = legend["ramp"]
        n = len(colours) - 1
        _rectangles([(bx + bar_w * i / n, by, bx + bar_w * (i + 1) / n, by + bar_h)
                     for i in range(n)],
                    [((*colours[i], 1.0), (*colours[i + 1], 1.0)) for i in range(n)])
        _text(bx, by + bar_h + 5 * scale, legend["title"])
        for t, label in legend["ticks"]:
            w = blf.dimensions(0, label)[0]
            x = min(max(bx + t * bar_w - w / 2, bx), bx + bar_w - w)
            _rectangles([(bx + t * bar_w - scale, by - 3 * scale, bx + t * bar_w + scale, by)],
                        [TEXT])
            _text(x, by - line + 2 * scale, label)
    gpu.state.blend_set("NONE")

