"""Score the default preset on the hard creatures of issue 11.

    python -m bench.hard_creatures [--count 40] [--jobs 2]

Per creature: Rand index error against the generator's parts, parts found / true, the
share of the true body's faces that stay body (label 0) and, on mirror-symmetric ones,
the share of the area whose mirror image carries the mirrored label.
"""

import os

if __name__ == "__main__":
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import argparse
import multiprocessing
import sys

import numpy as np

from bench.creatures import hard_creature
from bench.metrics import mirror_consistency, rand_index_error
from bench.mirror import mirror_of_faces


def score(index, **options):
    """dict(index, ri, n_parts, true_parts, body_kept, mirrored) of one hard creature."""
    from pcaseg_addon.core import decompose

    c = hard_creature(index)
    r = decompose(c.vertices, c.faces, **options)
    mirrored = (mirror_consistency(r.labels, r.face_area, mirror_of_faces(c.vertices, c.faces, c.mirror_plane))
                if c.symmetric else float("nan"))
    return dict(index=index, ri=rand_index_error(r.labels, c.labels), n_parts=r.n_parts,
                true_parts=c.n_parts, body_kept=float(np.mean(r.labels[c.labels == 0] == 0)),
                mirrored=mirrored)


def summary(rows):
    ri = np.array([r["ri"] for r in rows])
    body = np.array([r["body_kept"] for r in rows])
    mirrored = np.array([r["mirrored"] for r in rows if np.isfinite(r["mirrored"])])
    return dict(mean_ri=float(ri.mean()), right=sum(r["n_parts"] == r["true_parts"] for r in rows),
                under=sum(r["n_parts"] < r["true_parts"] for r in rows),
                over=sum(r["n_parts"] > r["true_parts"] for r in rows),
                min_body=float(body.min()), body_ok=int((body >= 0.9).sum()),
                mirrored_ok=int((mirrored >= 0.95).sum()), n_symmetric=len(mirrored),
                min_mirrored=float(mirrored.min()) if len(mirrored) else float("nan"))


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.hard_creatures", description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    with multiprocessing.get_context().Pool(args.jobs) as pool:
        rows = pool.map(score, range(args.count))
    print("| creature | RI | parts / true | body kept | mirrored |\n|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['index']} | {r['ri']:.3f} | {r['n_parts']} / {r['true_parts']} | {r['body_kept']:.2f} | "
              + ("" if not np.isfinite(r["mirrored"]) else f"{r['mirrored']:.3f}") + " |")
    s = summary(rows)
    print(f"\nmean RI {s['mean_ri']:.4f}; right part count {s['right']}/{len(rows)} ({s['under']} under, "
          f"{s['over']} over); body keeps >= 90 % on {s['body_ok']}/{len(rows)} (min {s['min_body']:.2f}); "
          f"mirrored >= 95 % on {s['mirrored_ok']}/{s['n_symmetric']} symmetric (min {s['min_mirrored']:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
