"""Score PCASeg on the Princeton Segmentation Benchmark development subset.

    python -m bench.evaluate [--psb DIR] [--presets default,paper] [--models 1,2,21-24]
                             [--depth N] [--jobs 2] [--csv OUT]

Each model is segmented once per preset and compared with every human segmentation;
metrics are averaged over the ground truths, then over the models of each category, then
over all models and over the limb categories. ``one-segment`` is a built-in preset that
labels every face 0 (the trivial baseline of peer-scores.md). With ``--depth N`` (N > 1)
each preset gets a second column, ``PRESET leaves:N``: the leaves of the part tree of that
depth, side by side with level 1 (the same run gives both). Nothing is cached between runs.
"""

import os

if __name__ == "__main__":
    # Worker processes share 2 cores; threaded BLAS inside each would oversubscribe them.
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import argparse
import csv
import multiprocessing
import sys
import time
from pathlib import Path

import numpy as np

from pcaseg_addon.psb_io import read_off, read_seg
from bench.metrics import METRIC_NAMES, SegmentationEvaluator, rand_index_error

DEFAULT_PSB = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "psb"
ONE_SEGMENT = "one-segment"
LIMB_CATEGORIES = ("Human", "Ant", "Octopus", "Teddy", "Hand", "Plier", "Bird", "Armadillo", "Fourleg")
TABLE_METRICS = ("RI", "HD", "GCE", "LCE", "CD")


def load_manifest(psb_dir):
    """[{'model_id': int, 'category': str, 'faces': int}] in MANIFEST.tsv order."""
    with open(Path(psb_dir) / "MANIFEST.tsv", newline="") as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    return [{"model_id": int(r["model_id"]), "category": r["category"], "faces": int(r["faces"])} for r in rows]


def load_model(psb_dir, model_id):
    """(vertices, faces, list of ground-truth label arrays) of one benchmark model."""
    psb_dir = Path(psb_dir)
    vertices, faces = read_off(psb_dir / "off" / f"{model_id}.off")
    seg_paths = sorted((psb_dir / "seg" / str(model_id)).glob("*.seg*"))
    if not seg_paths:
        raise FileNotFoundError(f"no ground-truth segmentation for model {model_id} in {psb_dir / 'seg'}")
    truths = [read_seg(p) for p in seg_paths]
    for path, truth in zip(seg_paths, truths):
        if truth.size != len(faces):
            raise ValueError(f"{path.name} has {truth.size} labels for {len(faces)} faces")
    return vertices, faces, truths


LEAVES = " leaves:"
_last_run = {}


def leaves_column(preset, depth):
    """The column name of the part tree's leaves: 'default leaves:3'."""
    return f"{preset}{LEAVES}{int(depth)}"


def segment(vertices, faces, preset, depth=1):
    """(labels, n_parts) of one column; ``one-segment`` is the every-face-0 baseline,
    'PRESET leaves:N' the leaves of the part tree of depth N (n_parts: leaves - 1).

    The column PRESET at depth N and 'PRESET leaves:N' come from one decompose() run (level
    1 does not depend on the depth), kept for the next call on the same mesh."""
    if preset == ONE_SEGMENT:
        return np.zeros(len(faces), np.int64), 0
    from pcaseg_addon.core import decompose

    name, _, tree_depth = preset.partition(LEAVES)
    run_depth = int(tree_depth) if tree_depth else int(depth)
    key = (name, run_depth)
    # The arrays themselves are kept with the result (an id alone could be reused).
    if (_last_run.get("key") != key or _last_run.get("vertices") is not vertices
            or _last_run.get("faces") is not faces):
        _last_run.clear()
        _last_run.update(key=key, vertices=vertices, faces=faces,
                         result=decompose(vertices, faces, preset=name, depth=run_depth))
    result = _last_run["result"]
    if tree_depth:
        return np.asarray(result.leaves), len(np.unique(result.leaves)) - 1
    return np.asarray(result.labels), int(result.n_parts)


def evaluate_model(psb_dir, model_id, presets, segmenter=segment, depth=1):
    """Metrics of one model for each preset, averaged over its ground truths.

    Returns {'model_id', 'n_faces', 'n_truths', 'one_segment_RI', 'presets': {preset:
    {metric: value, 'seconds', 'n_parts', 'error'}}}. ``segmenter(v, f, preset)`` returns
    (labels, n_parts); a failure is recorded in 'error' with NaN metrics, not raised.
    """
    vertices, faces, truths = load_model(psb_dir, model_id)
    evaluator = SegmentationEvaluator(vertices, faces)
    one = np.zeros(len(faces), np.int64)
    out = {
        "model_id": int(model_id),
        "n_faces": len(faces),
        "n_truths": len(truths),
        "one_segment_RI": float(np.mean([rand_index_error(one, t) for t in truths])),
        "human_segments": float(np.median([len(np.unique(t)) for t in truths])),
        "presets": {},
    }
    for preset in presets:
        t0 = time.perf_counter()
        try:
            labels, n_parts = (segmenter(vertices, faces, preset) if depth == 1
                               else segmenter(vertices, faces, preset, depth))
            seconds = time.perf_counter() - t0
            scores = evaluator.evaluate_mean(labels, truths)
            scores.update(seconds=seconds, n_parts=n_parts, error="",
                          jaggedness=evaluator.border_jaggedness(labels).tolist())
        except Exception as exc:  # one broken model must not sink a 76-model run
            scores = {name: float("nan") for name in METRIC_NAMES}
            scores.update(seconds=time.perf_counter() - t0, n_parts=0, error=f"{type(exc).__name__}: {exc}",
                          jaggedness=[])
        out["presets"][preset] = scores
    return out


def _evaluate_task(args):
    return evaluate_model(*args)


def columns(presets, depth=1):
    """The presets, each followed by its leaves column when depth > 1."""
    out = []
    for preset in presets:
        out.append(preset)
        if depth > 1 and preset != ONE_SEGMENT:
            out.append(leaves_column(preset, depth))
    return out


def run(psb_dir, models, presets, jobs=2, log=sys.stderr, depth=1):
    """evaluate_model over ``models`` (manifest rows), biggest first, in ``jobs`` processes.
    With depth > 1, ``presets`` should come from columns(presets, depth)."""
    order = sorted(models, key=lambda m: -m["faces"])  # big ones first balances the workers
    tasks = [(str(psb_dir), m["model_id"], tuple(presets), segment, depth) for m in order]
    category = {m["model_id"]: m["category"] for m in models}
    results = {}

    def note(result):
        results[result["model_id"]] = result
        timing = ", ".join(
            f"{p} {s['seconds']:.2f}s" + (f" FAILED ({s['error']})" if s["error"] else "")
            for p, s in result["presets"].items()
        )
        if log:
            print(f"[{len(results)}/{len(tasks)}] model {result['model_id']} ({category[result['model_id']]}, "
                  f"{result['n_faces']} faces): {timing}", file=log, flush=True)

    if jobs <= 1 or len(tasks) <= 1:
        for task in tasks:
            note(_evaluate_task(task))
    else:
        with multiprocessing.get_context().Pool(jobs) as pool:
            for result in pool.imap_unordered(_evaluate_task, tasks):
                note(result)
    return [results[m["model_id"]] for m in models]


def _mean(values):
    values = np.asarray(values, np.float64)
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if finite.size else float("nan")


def summarise(results, models, presets):
    """Rows [(name, n_models, {preset: {metric: mean}}, one_segment_RI)] per category, all, limbs."""
    category = {m["model_id"]: m["category"] for m in models}
    groups = {}
    for r in results:
        groups.setdefault(category[r["model_id"]], []).append(r)
    named = list(groups.items())
    named.append((f"all {len(results)}", results))
    limbs = [r for r in results if category[r["model_id"]] in LIMB_CATEGORIES]
    if limbs:
        named.append((f"limbs {len(limbs)}", limbs))
    rows = []
    for name, members in named:
        per_preset = {}
        for preset in presets:
            ok = [r["presets"][preset] for r in members if not r["presets"][preset]["error"]]
            per_preset[preset] = {key: _mean([s[key] for s in ok]) for key in (*METRIC_NAMES, "seconds")}
            per_preset[preset]["failed"] = len(members) - len(ok)
            # segments (parts + body) against the median of the human segmentations
            counts = [(r["presets"][preset]["n_parts"] + 1, r["human_segments"]) for r in members
                      if not r["presets"][preset]["error"]]
            per_preset[preset]["count"] = (sum(n < h for n, h in counts), sum(n == h for n, h in counts),
                                           sum(n > h for n, h in counts))
            jagged = np.concatenate([np.asarray(s["jaggedness"], float) for s in ok] or [np.zeros(0)])
            per_preset[preset]["jag_median"] = float(np.median(jagged)) if jagged.size else float("nan")
            per_preset[preset]["jag_p95"] = float(np.percentile(jagged, 95)) if jagged.size else float("nan")
        rows.append((name, len(members), per_preset, _mean([r["one_segment_RI"] for r in members])))
    return rows


def _fmt(value):
    return "n/a" if not np.isfinite(value) else f"{value:.3f}"


def format_table(rows, presets):
    """Markdown table: per preset RI, HD, GCE, LCE, CD; then the one-segment RI."""
    header = ["category", "models"]
    for preset in presets:
        header += [f"{preset} {TABLE_METRICS[0]}", *TABLE_METRICS[1:], "parts </=/> human",
                   "jagged med", "jagged p95"]
    header.append("one-segment RI")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, n_models, per_preset, one_segment_ri in rows:
        summary_row = name.startswith(("all ", "limbs "))
        cells = [f"**{name}**" if summary_row else name, str(n_models)]
        for preset in presets:
            cells += [_fmt(per_preset[preset][key]) for key in TABLE_METRICS]
            cells.append("/".join(map(str, per_preset[preset]["count"])))
            cells += [_fmt(per_preset[preset][key]) for key in ("jag_median", "jag_p95")]
        cells.append(_fmt(one_segment_ri))
        if summary_row:
            cells[2:] = [f"**{c}**" for c in cells[2:]]
        lines.append("| " + " | ".join(cells) + " |")
    overall = next(r for r in rows if r[0].startswith("all "))[2]
    lines.append("")
    lines.append("Mean seconds per model (segmentation only): " + ", ".join(
        f"{p} {overall[p]['seconds']:.2f}" for p in presets))
    failed = {p: overall[p]["failed"] for p in presets if overall[p]["failed"]}
    if failed:
        lines.append("Failed models (left out of the means): " + ", ".join(f"{p} {n}" for p, n in failed.items()))
    lines.append("Lower is better everywhere. CD is averaged over the ground truths where it is defined "
                 "(both segmentations have a cut); n/a when it never is. \"parts </=/> human\": models "
                 "with fewer, as many and more segments (parts + body) than the median human "
                 "segmentation. \"jagged\": every border's length over its length after smoothing "
                 "its own points (1 = smooth), median and 95th percentile over the borders.")
    return "\n".join(lines)


def write_csv(path, results, models):
    category = {m["model_id"]: m["category"] for m in models}
    fields = ["model_id", "category", "n_faces", "n_truths", "preset", "seconds", "n_parts",
              "human_segments", *METRIC_NAMES, "jagged_median", "one_segment_RI", "error"]
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        for r in results:
            for preset, scores in r["presets"].items():
                writer.writerow({
                    "model_id": r["model_id"], "category": category[r["model_id"]], "n_faces": r["n_faces"],
                    "n_truths": r["n_truths"], "preset": preset, "one_segment_RI": f"{r['one_segment_RI']:.6f}",
                    "seconds": f"{scores['seconds']:.4f}", "n_parts": scores["n_parts"], "error": scores["error"],
                    "human_segments": r["human_segments"],
                    "jagged_median": f"{np.median(scores['jaggedness']):.4f}" if scores["jaggedness"] else "",
                    **{name: f"{scores[name]:.6f}" for name in METRIC_NAMES},
                })


def parse_model_ids(text):
    """'1,2,21-24' -> [1, 2, 21, 22, 23, 24]."""
    ids = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        low, _, high = part.partition("-")
        ids += list(range(int(low), int(high) + 1)) if high else [int(low)]
    return ids


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.evaluate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--psb", default=str(DEFAULT_PSB), help="benchmark folder (off/, seg/, MANIFEST.tsv)")
    parser.add_argument("--presets", default="default,paper",
                        help=f"comma-separated decompose presets, or {ONE_SEGMENT} (default: default,paper)")
    parser.add_argument("--models", default="", help="model ids, e.g. 1,2,21-24 (default: every model)")
    parser.add_argument("--depth", type=int, default=1,
                        help="part-tree depth; above 1 each preset also gets its leaves column")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--csv", default=None, help="also write per-model scores to this CSV file")
    args = parser.parse_args(argv)

    psb_dir = Path(args.psb)
    if not (psb_dir / "MANIFEST.tsv").is_file():
        parser.error(f"no MANIFEST.tsv in {psb_dir} (point --psb at the benchmark folder)")
    presets = [p.strip() for p in args.presets.split(",") if p.strip()]
    known = [ONE_SEGMENT]
    if any(p != ONE_SEGMENT for p in presets):
        from pcaseg_addon.core import PRESETS

        known += list(PRESETS)
    unknown = [p for p in presets if p not in known]
    if unknown or not presets:
        parser.error(f"unknown preset(s) {', '.join(unknown) or '(none given)'}; choose from {', '.join(known)}")
    models = load_manifest(psb_dir)
    if args.models:
        wanted = parse_model_ids(args.models)
        missing = sorted(set(wanted) - {m["model_id"] for m in models})
        if missing:
            parser.error(f"model(s) {', '.join(map(str, missing))} are not in {psb_dir / 'MANIFEST.tsv'}")
        models = [m for m in models if m["model_id"] in set(wanted)]

    if args.depth < 1:
        parser.error("--depth must be at least 1")
    presets = columns(presets, args.depth)
    t0 = time.perf_counter()
    results = run(psb_dir, models, presets, jobs=args.jobs, depth=args.depth)
    print(format_table(summarise(results, models, presets), presets))
    print(f"{len(models)} models, presets {', '.join(presets)}, {args.jobs} jobs, "
          f"{time.perf_counter() - t0:.1f} s wall time.")
    if args.csv:
        write_csv(args.csv, results, models)
        print(f"Per-model scores written to {args.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
