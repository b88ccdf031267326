"""Pictures of a decomposition drawn with numpy alone (no plotting library in Blender).

``pca_plot`` draws the faces projected on PC1 x PC2 and PC1 x PC3, coloured by part,
with the explained-variance percentages (the paper's Fig. 10); ``protrusion_histogram``
draws the distribution of the protrusion degree (Fig. 9). Both return an (H, W, 3) sRGB
float array, top row first. Imports no bpy.
"""

import numpy as np

from .font import text

# sRGB colours: a light neutral body and well-separated hues for the parts (Tableau 10).
BODY = "#d8d4cc"
PALETTE = ("#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#b07aa1", "#edc948",
           "#76b7b2", "#ff9da7", "#9c755f", "#2f4b7c", "#a05195", "#bcbd22")


def srgb_colour(label):
    """(r, g, b) in [0, 1], sRGB, of part `label` (0 is the body)."""
    code = BODY if label == 0 else PALETTE[(label - 1) % len(PALETTE)]
    rgb = np.array([int(code[i:i + 2], 16) / 255 for i in (1, 3, 5)])
    if label > len(PALETTE):  # second round of the palette: darker, still distinct
        rgb *= 0.7 ** ((label - 1) // len(PALETTE))
    return rgb


# An easy-to-read ramp (viridis, sampled): dark blue = low, yellow = high.
_RAMP = np.array([(0.267, 0.005, 0.329), (0.283, 0.141, 0.458), (0.254, 0.265, 0.530),
                  (0.207, 0.372, 0.553), (0.164, 0.471, 0.558), (0.128, 0.567, 0.551),
                  (0.135, 0.659, 0.518), (0.267, 0.749, 0.441), (0.478, 0.821, 0.318),
                  (0.741, 0.873, 0.150), (0.993, 0.906, 0.144)])


def srgb_ramp(values):
    """(n, 3) sRGB colours for values in [0, 1]."""
    t = np.clip(np.nan_to_num(np.asarray(values, np.float64)), 0.0, 1.0) * (len(_RAMP) - 1)
    return np.stack([np.interp(t, np.arange(len(_RAMP)), _RAMP[:, k]) for k in range(3)], axis=1)


def to_linear(srgb):
    """sRGB to scene-linear (what material and attribute colours hold)."""
    srgb = np.asarray(srgb, np.float64)
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def _frame(canvas, x0, y0, x1, y1, colour=(0.55, 0.55, 0.55)):
    canvas[y0, x0:x1 + 1] = canvas[y1, x0:x1 + 1] = colour
    canvas[y0:y1 + 1, x0] = canvas[y0:y1 + 1, x1] = colour


def _scatter(canvas, box, x, y, colours, dot=2):
    """Dots at data (x, y) scaled into box = (x0, y0, x1, y1) pixels."""
    x0, y0, x1, y1 = box
    _frame(canvas, x0, y0, x1, y1)
    if not len(x):
        return

    def to_pixels(v, lo, hi):
        lo_v, hi_v = float(v.min()), float(v.max())
        span = hi_v - lo_v if hi_v > lo_v else 1.0
        return lo + 4 + ((v - lo_v) / span * (hi - lo - 8 - dot)).astype(int)

    px = to_pixels(x, x0, x1)
    py = to_pixels(-y, y0, y1)  # up is positive
    for dx in range(dot):
        for dy in range(dot):
            canvas[py + dy, px + dx] = colours


def pca_plot(projection, labels, explained, size=(1000, 460), max_points=40000):
    """Faces on PC1 x PC2 and PC1 x PC3, coloured by part, with explained variance."""
    width, height = size
    canvas = np.ones((height, width, 3))
    projection = np.nan_to_num(np.asarray(projection, np.float64))
    labels = np.asarray(labels)
    order = np.argsort(labels, kind="stable")  # parts drawn over the body
    if len(order) > max_points:  # the same subset every time
        order = order[np.sort(np.random.default_rng(0).choice(len(order), max_points, replace=False))]
    palette = np.array([srgb_colour(k) for k in range(int(labels.max(initial=0)) + 1)])
    colours = palette[labels[order]]
    pct = [100 * float(e) for e in explained]
    half = width // 2
    for i, k in enumerate((1, 2)):
        left = i * half + 20
        box = (left, 50, left + half - 40, height - 20)
        text(canvas, f"PC1 {pct[0]:.1f}%  /  PC{k + 1} {pct[k]:.1f}%", left, 16)
        _scatter(canvas, box, projection[order, 0], projection[order, k], colours)
    return canvas


def protrusion_histogram(protrusion, area=None, size=(600, 360), bins=40):
    """Area-weighted distribution of the protrusion degree, bars coloured by a ramp."""
    width, height = size
    canvas = np.ones((height, width, 3))
    p = np.clip(np.nan_to_num(np.asarray(protrusion, np.float64)), 0.0, 1.0)
    weights = None if area is None else np.asarray(area, np.float64)
    counts, _ = np.histogram(p, bins=bins, range=(0.0, 1.0), weights=weights)
    x0, y0, x1, y1 = 30, 50, width - 20, height - 40
    text(canvas, "protrusion", x0, 16)
    _frame(canvas, x0, y0, x1, y1)
    peak = counts.max() if len(counts) and counts.max() > 0 else 1.0
    edges = np.linspace(x0 + 2, x1 - 1, bins + 1).astype(int)
    colours = srgb_ramp((np.arange(bins) + 0.5) / bins)
    for b in range(bins):
        top = y1 - int((y1 - y0 - 4) * counts[b] / peak)
        canvas[top:y1, edges[b]:max(edges[b + 1] - 1, edges[b] + 1)] = colours[b]
    text(canvas, "0", x0, y1 + 8)
    text(canvas, "1", x1 - 10, y1 + 8)
    return canvas
