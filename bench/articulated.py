"""The part tree on articulated creatures with known leaves and joints.

    python -m bench.articulated [--count 30] [--depth 4] [--jobs 2] [--csv OUT]

Creature i (bench/creatures.py): 2-5 limbs of two or three segments bending by 30-60
degrees at their joints, every third with hands of 3-5 fingers, a head on a neck on every
other one, mirror-symmetric on every other one. Per creature: the Rand index error against
the true leaves of level 1 (what depth 1 gives) and of the tree's leaves, the number of leaves found and true, and for every joint inside a
limb (segment to segment, palm to finger) the distance from the nearest joint the tree
found in the same level-1 part, over that limb's length (1.0 when the part has none).
The summary also gives how many joints were found at all, the median error of those, and
the figures of the 20 creatures without hands (on the 10 with hands level 1 already fails:
their fingers come out as parts of their own and the arm stays in the body).

Depth 4 by default: in the tree's chain (a node keeps the part before its joint, a child
takes the rest) a limb of three segments with a hand needs level 4 for its palm (the segments
at levels 1-3, the palm at 4; its fingers hang beside the palm at depth 4, below it at 5),
a two-segment arm with a hand 3, a limb without a hand its segment count. Creatures 6, 15
and 18 have such arms (at depth 4 they gain 5, 3 and 4 leaves over depth 3). At depth 5
9 and 12 come out right only by an over-split making up for a miss, and 0 and 27
over-split (docs/part-tree.md).
"""

import argparse
import csv
import multiprocessing
import os
import sys
import time

import numpy as np

from bench.creatures import make_creature
from bench.metrics import rand_index_error

# Targets of issue 12.
MAX_LEAF_RI = 0.06
MIN_COUNT_RIGHT = 25  # of 30
MAX_MEDIAN_JOINT_ERROR = 0.05


def articulated_creature(i, resolution=None):
    return make_creature(n_limbs=2 + i % 4, seed=2000 + i, resolution=resolution,
                         max_bend_degrees=60.0, segments=(2, 3),
                         fingers=(3, 5) if i % 3 == 0 else 0, head=i % 2 == 0,
                         symmetric=i % 2 == 1)


def joint_errors(creature, result):
    """Per true joint inside a limb: distance to the nearest found joint of level >= 2 in
    the same level-1 part (matched by overlap), over the limb's length."""
    parent, part, centres = creature.leaf_parent, creature.leaf_part, creature.joints
    truth = creature.labels
    found_part = np.zeros(len(result.parent), np.int64)
    for node in range(1, len(result.parent)):
        top = node
        while result.parent[top] > 0:
            top = result.parent[top]
        found_part[node] = top
    # Each true part -> the found level-1 part covering most of its faces.
    errors = []
    for p in range(1, creature.n_parts + 1):
        faces = truth == p
        found = np.bincount(result.labels[faces], minlength=result.n_parts + 1)
        match = int(np.argmax(found))
        attach = [j for j in range(len(parent)) if part[j] == p and parent[j] == 0]
        inner = [j for j in range(len(parent)) if part[j] == p and parent[j] > 0]
        if not inner or not attach:
            continue
        span = np.linalg.norm(creature.vertices[creature.faces[faces]].mean(1) - centres[attach[0]],
                              axis=1).max()
        ours = [jt.centre for jt in result.joints
                if match > 0 and found_part[jt.node] == match and result.level[jt.node] >= 2]
        for j in inner:
            if not ours:
                errors.append(1.0)
            else:
                errors.append(float(np.min(np.linalg.norm(np.array(ours) - centres[j], axis=1)) / span))
    return errors


def evaluate_one(args):
    i, depth = args
    from pcaseg_addon.core import decompose

    c = articulated_creature(i)
    t0 = time.perf_counter()
    r = decompose(c.vertices, c.faces, depth=depth)
    seconds = time.perf_counter() - t0
    return dict(creature=i, faces=len(c.faces), true_leaves=len(np.unique(c.leaf_labels)),
                leaves=len(np.unique(r.leaves)), parts=int(r.n_parts), true_parts=int(c.n_parts),
                leaf_RI=rand_index_error(r.leaves, c.leaf_labels),
                level1_RI=rand_index_error(r.labels, c.leaf_labels),
                joint_errors=joint_errors(c, r), seconds=seconds)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.articulated", description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=30)
    parser.add_argument("--depth", type=int, default=4)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--csv", default=None)
    args = parser.parse_args(argv)
    tasks = [(i, args.depth) for i in range(args.count)]
    if args.jobs > 1:
        with multiprocessing.get_context().Pool(args.jobs) as pool:
            rows = pool.map(evaluate_one, tasks, chunksize=1)
    else:
        rows = [evaluate_one(t) for t in tasks]
    print("| creature | faces | parts (true) | leaves (true) | level-1 RI | leaf RI | joints | median joint error |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        med = np.median(r["joint_errors"]) if r["joint_errors"] else float("nan")
        print(f"| {r['creature']} | {r['faces']} | {r['parts']} ({r['true_parts']}) | {r['leaves']} "
              f"({r['true_leaves']}) | {r['level1_RI']:.3f} | {r['leaf_RI']:.3f} | "
              f"{len(r['joint_errors'])} | {med:.3f} |")
    errors = np.concatenate([r["joint_errors"] for r in rows]) if rows else np.zeros(0)
    leaf_ri = float(np.mean([r["leaf_RI"] for r in rows]))
    right = sum(r["leaves"] == r["true_leaves"] for r in rows)
    print(f"\ndepth {args.depth}: mean leaf RI {leaf_ri:.3f} (target <= {MAX_LEAF_RI}), "
          f"mean level-1 RI {np.mean([r['level1_RI'] for r in rows]):.3f}; leaf count right on "
          f"{right} of {len(rows)} (target >= {MIN_COUNT_RIGHT}); median joint-centre error "
          f"{np.median(errors) if len(errors) else float('nan'):.3f} of the limb's length over "
          f"{len(errors)} joints (target <= {MAX_MEDIAN_JOINT_ERROR}); "
          f"{np.mean([r['seconds'] for r in rows]):.2f} s per creature")
    # The same split by what fails: missed joints (no joint found in the part: error 1.0)
    # against the placement of those found, and the creatures without hands alone.
    found = errors[errors < 1.0]
    print(f"joints found {len(found)} of {len(errors)}, median error of those found "
          f"{np.median(found) if len(found) else float('nan'):.3f}")
    plain = [r for r in rows if r["creature"] % 3 != 0]
    if plain and len(plain) < len(rows):
        plain_errors = np.concatenate([r["joint_errors"] for r in plain])
        print(f"without hands ({len(plain)}): mean leaf RI "
              f"{np.mean([r['leaf_RI'] for r in plain]):.3f} (level 1 "
              f"{np.mean([r['level1_RI'] for r in plain]):.3f}), leaf count right on "
              f"{sum(r['leaves'] == r['true_leaves'] for r in plain)}, median joint-centre error "
              f"{np.median(plain_errors) if len(plain_errors) else float('nan'):.3f}, joints found "
              f"{int((plain_errors < 1.0).sum())} of {len(plain_errors)}")
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["creature", "faces", "parts", "true_parts", "leaves", "true_leaves",
                        "level1_RI", "leaf_RI", "joint_errors", "seconds"])
            for r in rows:
                w.writerow([r["creature"], r["faces"], r["parts"], r["true_parts"], r["leaves"],
                            r["true_leaves"], f"{r['level1_RI']:.6f}", f"{r['leaf_RI']:.6f}",
                            " ".join(f"{e:.4f}" for e in r["joint_errors"]), f"{r['seconds']:.3f}"])
    return 0


if __name__ == "__main__":
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    sys.exit(main())
