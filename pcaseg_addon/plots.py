"""Pictures of a decomposition drawn with numpy alone (no plotting library in Blender).

``pca_plot`` draws the faces projected on PC1 x PC2 and PC1 x PC3, coloured by part,
with the explained-variance percentages, axis ticks and a legend of the parts (the
paper's Fig. 10); ``protrusion_histogram``
draws the distribution of the protrusion degree (Fig. 9). Both return an (H, W, 3) sRGB
float array, top row first. Imports no bpy.
"""

import numpy as np

from .font import ADVANCE, text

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


# A diverging ramp (cool-warm, Moreland), sampled: blue = negative, grey = 0, red = positive.
_DIVERGING = np.array([(0.230, 0.299, 0.754), (0.384, 0.510, 0.918), (0.553, 0.690, 0.996),
                       (0.722, 0.816, 0.957), (0.865, 0.865, 0.865), (0.958, 0.773, 0.690),
                       (0.958, 0.604, 0.484), (0.865, 0.384, 0.302), (0.706, 0.016, 0.150)])


def _sample(table, t):
    t = np.clip(np.nan_to_num(np.asarray(t, np.float64)), 0.0, 1.0) * (len(table) - 1)
    return np.stack([np.interp(t, np.arange(len(table)), table[:, k]) for k in range(3)], axis=1)


def srgb_ramp(values):
    """(n, 3) sRGB colours of the sequential ramp for values in [0, 1]."""
    return _sample(_RAMP, values)


def srgb_diverging(values):
    """(n, 3) sRGB colours of the diverging ramp for values in [-1, 1] (0 is grey)."""
    return _sample(_DIVERGING, (np.asarray(values, np.float64) + 1.0) / 2.0)


def to_linear(srgb):
    """sRGB to scene-linear (what material and attribute colours hold)."""
    srgb = np.asarray(srgb, np.float64)
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def _frame(canvas, x0, y0, x1, y1, colour=(0.55, 0.55, 0.55)):
    canvas[y0, x0:x1 + 1] = canvas[y1, x0:x1 + 1] = colour
    canvas[y0:y1 + 1, x0] = canvas[y0:y1 + 1, x1] = colour


def _text_width(s, scale=2):
    return len(s) * ADVANCE * scale - scale


def nice_ticks(lo, hi, count=5):
    """Round tick values (steps of 1, 2 or 5 times a power of ten) inside [lo, hi]."""
    span = hi - lo
    if not np.isfinite(span) or span <= 0:
        return np.array([lo])
    raw = span / count
    power = 10.0 ** np.floor(np.log10(raw))
    step = next(k * power for k in (1, 2, 5, 10) if k * power >= raw)
    return np.arange(np.ceil(lo / step), np.floor(hi / step) + 1) * step


def _tick_label(value, ticks):
    step = ticks[1] - ticks[0] if len(ticks) > 1 else 1.0
    decimals = int(max(0, -np.floor(np.log10(step)))) if step > 0 else 0
    text = f"{value:.{decimals}f}"
    return "0" if float(text) == 0 else text


class _Axis:
    """Maps data values in [lo, hi] to pixels in [first, last] (reversed for y)."""

    def __init__(self, values, first, last, reverse=False):
        self.lo, self.hi = (float(values.min()), float(values.max())) if len(values) else (0.0, 1.0)
        if not self.hi > self.lo:
            self.lo, self.hi = self.lo - 0.5, self.hi + 0.5
        self.first, self.last, self.reverse = first, last, reverse

    def __call__(self, v):
        t = (np.asarray(v, np.float64) - self.lo) / (self.hi - self.lo)
        if self.reverse:
            t = 1.0 - t
        return (self.first + t * (self.last - self.first)).astype(int)


def _scatter(canvas, box, x, y, colours, x_name, y_name, dot=2):
    """Dots at data (x, y) in box = (x0, y0, x1, y1) pixels, with ticks on both axes."""
    x0, y0, x1, y1 = box
    _frame(canvas, x0, y0, x1, y1)
    ax = _Axis(x, x0 + 4, x1 - 4 - dot)
    ay = _Axis(y, y0 + 4, y1 - 4 - dot, reverse=True)  # up is positive
    tick = (0.35, 0.35, 0.35)
    xt = nice_ticks(ax.lo, ax.hi)
    for value, px in zip(xt, ax(xt)):
        canvas[y1:y1 + 5, px] = tick
        label = _tick_label(value, xt)
        text(canvas, label, px - _text_width(label) // 2, y1 + 8)
    yt = nice_ticks(ay.lo, ay.hi)
    for value, py in zip(yt, ay(yt)):
        canvas[py, x0 - 5:x0] = tick
        label = _tick_label(value, yt)
        text(canvas, label, x0 - 8 - _text_width(label), py - 7)
    text(canvas, x_name, (x0 + x1) // 2 - _text_width(x_name) // 2, y1 + 28)
    text(canvas, y_name, x0 - 8 - _text_width(y_name), y0 - 22)
    if not len(x):
        return
    px, py = ax(x), ay(y)
    for dx in range(dot):
        for dy in range(dot):
            canvas[py + dy, px + dx] = colours


def _legend(canvas, x, y, names):
    """A column of colour swatches with the parts' names, from pixel (x, y) down."""
    for label, name in enumerate(names):
        top = y + 22 * label
        if top + 16 > canvas.shape[0]:
            text(canvas, "...", x, top)
            return
        canvas[top:top + 14, x:x + 14] = srgb_colour(label)
        text(canvas, name, x + 22, top)


def pca_plot(projection, labels, explained, size=(1120, 500), max_points=40000, names=None):
    """Faces on PC1 x PC2 and PC1 x PC3, coloured by part, with explained variance, axis
    ticks and a legend; `names` are the parts' names (default Body, Part 1, ...)."""
    width, height = size
    canvas = np.ones((height, width, 3))
    projection = np.nan_to_num(np.asarray(projection, np.float64))
    labels = np.asarray(labels)
    n_labels = int(labels.max(initial=0)) + 1
    if names is None:
        names = ["Body"] + [f"Part {k}" for k in range(1, n_labels)]
    order = np.argsort(labels, kind="stable")  # parts drawn over the body
    if len(order) > max_points:  # the same subset every time
        order = order[np.sort(np.random.default_rng(0).choice(len(order), max_points, replace=False))]
    palette = np.array([srgb_colour(k) for k in range(n_labels)])
    colours = palette[labels[order]]
    pct = [100 * float(e) for e in explained]
    legend_width = 150
    half = (width - legend_width) // 2
    for i, k in enumerate((1, 2)):
        left = i * half + 80
        box = (left, 60, left + half - 100, height - 60)
        text(canvas, f"PC1 {pct[0]:.1f}%  /  PC{k + 1} {pct[k]:.1f}%", left, 12)
        _scatter(canvas, box, projection[order, 0], projection[order, k], colours,
                 "PC1", f"PC{k + 1}")
    _legend(canvas, width - legend_width + 10, 60, names)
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
