"""Pictures of the part tree: every leaf its own colour, joints as black rings.

    python -m bench.tree_pictures OUT.png MESH [MESH ...] [--depth 3] [--views front,side]

MESH is a mesh file, psb:ID for a benchmark model or articulated:N for creature N of
bench/articulated.py. Rendered in numpy (no Blender):
each face is splatted as points in proportion to its area, z-buffered, flat-shaded, so it
runs headless anywhere the core runs.
"""

import argparse
import struct
import sys
import zlib
from pathlib import Path

import numpy as np

from pcaseg_addon import contact_sheet
from pcaseg_addon.core import decompose
from bench.meshes import read_mesh

# ../shared/data next to the repository (or to the worktrees' folder).
PSB = next((p / "shared" / "data" / "psb" for p in Path(__file__).resolve().parents[1:4]
            if (p / "shared" / "data" / "psb").is_dir()), Path("../shared/data/psb"))
VIEWS = {"front": (0.0, -1.0, 0.0), "side": (1.0, 0.0, 0.0), "top": (0.0, 0.0, 1.0),
         "3/4": (1.0, -1.4, 0.8), "back": (0.0, 1.0, 0.0), "psb": (0.0, 0.0, 1.0)}


def palette(n):
    """n well-separated colours (golden-ratio hues), body grey."""
    hue = (np.arange(n) * 0.618034) % 1.0
    sat, val = np.where(np.arange(n) % 2, 0.55, 0.8), np.where(np.arange(n) % 3 == 1, 0.75, 0.95)
    k = (np.array([5, 3, 1])[None, :] + hue[:, None] * 6) % 6
    rgb = val[:, None] - val[:, None] * sat[:, None] * np.clip(np.minimum(k, 4 - k), 0, 1)
    rgb[0] = (0.72, 0.72, 0.72)
    return rgb


def render(vertices, faces, colour, direction, size=360, rings=()):
    """(size, size, 3) picture of the triangle mesh seen from `direction`."""
    back = np.asarray(direction, float)
    back /= np.linalg.norm(back)
    up_hint = np.array([0.0, 0.0, 1.0]) if abs(back[2]) < 0.99 else np.array([0.0, 1.0, 0.0])
    right = np.cross(up_hint, back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    tri = vertices[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(normal, axis=1)
    normal /= np.maximum(2 * area, 1e-300)[:, None]
    x, y = vertices @ right, vertices @ up
    lo = np.array([x.min(), y.min()])
    span = max(x.max() - x.min(), y.max() - y.min()) * 1.05
    scale = size / span
    offset = (size - np.array([x.max() - x.min(), y.max() - y.min()]) * scale) / 2
    pixel_area = (1 / scale) ** 2
    n_pts = np.clip(np.ceil(4 * area / pixel_area).astype(np.int64), 1, 400)
    face = np.repeat(np.arange(len(faces)), n_pts)
    rng = np.random.default_rng(0)
    u, v = rng.random(len(face)), rng.random(len(face))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    p = tri[face, 0] + u[:, None] * (tri[face, 1] - tri[face, 0]) + v[:, None] * (tri[face, 2] - tri[face, 0])
    px = ((p @ right - lo[0]) * scale + offset[0]).astype(np.int64)
    py = ((p @ up - lo[1]) * scale + offset[1]).astype(np.int64)
    depth = p @ back
    ok = (px >= 0) & (px < size) & (py >= 0) & (py < size)
    px, py, depth, face = px[ok], py[ok], depth[ok], face[ok]
    pix = (size - 1 - py) * size + px
    order = np.lexsort((-depth, pix))
    first = order[np.r_[True, pix[order][1:] != pix[order][:-1]]]
    image = np.ones((size * size, 3)) * 0.97
    light = np.array([0.3, 0.2, 1.0]) @ np.stack([right, up, back])
    light /= np.linalg.norm(light)
    shade = 0.35 + 0.65 * np.abs(normal[face[first]] @ light)
    image[pix[first]] = colour[face[first]] * shade[:, None]
    zbuf = np.full(size * size, -np.inf)
    zbuf[pix[first]] = depth[first]
    image = image.reshape(size, size, 3)
    zbuf = zbuf.reshape(size, size)
    for centre, normal_j, radius in rings:
        a = np.cross(normal_j, [1.0, 0, 0] if abs(normal_j[0]) < 0.9 else [0, 1.0, 0])
        a /= np.linalg.norm(a)
        b = np.cross(normal_j, a)
        t = np.linspace(0, 2 * np.pi, 200)
        q = centre + radius * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * b)
        qx = ((q @ right - lo[0]) * scale + offset[0]).astype(np.int64)
        qy = size - 1 - ((q @ up - lo[1]) * scale + offset[1]).astype(np.int64)
        qd = q @ back
        for dx in (0, 1):
            for dy in (0, 1):
                xx, yy = np.clip(qx + dx, 0, size - 1), np.clip(qy + dy, 0, size - 1)
                front = qd >= zbuf[yy, xx] - 0.15 * radius
                image[yy[front], xx[front]] = 0.0
                image[yy[~front], xx[~front]] = image[yy[~front], xx[~front]] * 0.5 + 0.25
    return image


def save_png(canvas, path):
    """Write an (H, W, 3) canvas of floats in [0, 1] as an 8-bit PNG."""
    pixels = (np.clip(canvas, 0, 1) * 255 + 0.5).astype(np.uint8)
    h, w, _ = pixels.shape
    raw = b"".join(b"\x00" + pixels[i].tobytes() for i in range(h))

    def chunk(tag, data):
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
    Path(path).write_bytes(png)


def load(spec):
    if spec.startswith("articulated:"):
        from bench.articulated import articulated_creature

        c = articulated_creature(int(spec.split(":")[1]))
        return (f"articulated {spec.split(':')[1]}", c.vertices, c.faces)
    if spec.startswith("psb:"):
        return (f"PSB {spec[4:]}", *read_mesh(PSB / "off" / f"{spec[4:]}.off"))
    return (Path(spec).stem, *read_mesh(spec))


def tree_tiles(name, vertices, faces, depth, views, size=360, **options):
    faces = np.asarray(faces, np.int64)
    r = decompose(vertices, faces, depth=depth, **options)
    colour = palette(len(r.parent))[r.leaves]
    rings = [(j.centre, j.normal, j.radius) for j in r.joints if r.level[j.node] >= 2]
    leaves = len(np.unique(r.leaves))
    tiles = []
    for view in views:
        tile = render(vertices, faces, colour, VIEWS[view], size, rings)
        contact_sheet.text(tile, view, 6, size - 14, colour=(0.4, 0.4, 0.4))
        tiles.append((name, tile, f"{r.n_parts} parts, {leaves} leaves, depth {depth}"))
    return tiles, r


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.tree_pictures")
    parser.add_argument("out")
    parser.add_argument("meshes", nargs="+")
    parser.add_argument("--depth", type=int, default=3)
    parser.add_argument("--views", default="front,side")
    parser.add_argument("--size", type=int, default=360)
    args = parser.parse_args(argv)
    views = args.views.split(",")
    tiles = []
    for spec in args.meshes:
        name, v, f = load(spec)
        t, r = tree_tiles(name, v, f, args.depth, views, args.size)
        tiles += t
        print(f"{name}: {len(r.parent)} nodes, levels {np.bincount(r.level).tolist()}", flush=True)
    save_png(contact_sheet.contact_sheet(tiles, columns=len(views) * (2 if len(views) < 3 else 1),
                                         tile_width=args.size, aspect=1.0), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
