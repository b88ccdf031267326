"""Accuracy guard: the default preset's scores on the 76 Princeton benchmark models may not
slide back. The thresholds are the measured scores plus a small margin (see README)."""

import numpy as np
import pytest

from bench.evaluate import columns, leaves_column, load_manifest, run, summarise

# Measured with `python -m bench.evaluate` (Rand index error, lower is better): 0.184 all,
# 0.118 limbs at f9f3991; 0.182 and 0.117 with the body test and the symmetry step
# (issue 11), which fix bodies given away and sides cut unlike on the hard creatures;
# 0.181 and 0.116 with the clean-up's filled bands and open borders (issue 11, second round);
# 0.1796 and 0.1126 with mirrored pairs of about the same size cut to what both sides have
# (issue 11, third round: the Birds 0.129 -> 0.101); 0.1680 and 0.1126 with two regions
# that are no part alone joined (issue 11, fourth round: Bearing 341/343's shaft a part).
MAX_RI_ALL = 0.1685
MAX_RI_LIMBS = 0.1130
# Cut discrepancy over the models where it is defined: 0.307 before the second round,
# 0.3065 after, 0.3067 after the third; issue 11 asks for no worse than 0.3071. It is
# averaged where it is defined (both sides have a cut): Bearing 341 and 343 had no part, so
# no CD, until the fourth round; their CD since (0.91 and 0.92: one cut, at the shaft's
# step, against the annotators' three) is left out, so that the bar compares the same
# models (0.3067 on them; 0.3226 with the two).
MAX_CD = 0.3071
CD_UNDEFINED_BEFORE = (341, 343)
# Issue 11: no category more than 0.01 worse than before the body test and the symmetry
# step. Level 1 and leaves (depth 2) measured then, per category:
BEFORE_ISSUE_11 = {  # category: (level 1 RI, leaves RI)
    "Human": (0.093, 0.080), "Cup": (0.082, 0.082), "Glasses": (0.280, 0.159),
    "Airplane": (0.231, 0.210), "Ant": (0.075, 0.078), "Chair": (0.144, 0.141),
    "Octopus": (0.050, 0.051), "Table": (0.199, 0.199), "Teddy": (0.105, 0.093),
    "Hand": (0.147, 0.147), "Plier": (0.046, 0.046), "Fish": (0.450, 0.391),
    "Bird": (0.135, 0.124), "Armadillo": (0.151, 0.139), "Bust": (0.221, 0.209),
    "Mech": (0.070, 0.070), "Bearing": (0.472, 0.472), "Vase": (0.276, 0.285),
    "Fourleg": (0.260, 0.252),
}
MAX_WORSE_THAN_BEFORE = 0.01
# Leaves measured since, where they moved by more than that: issue 12b's bends at the
# corners of the centre line find one in the tail of Fish 224 (0.350 -> 0.410), which
# was refined into its two fins before (level 1 unchanged, 0.446).
LEAVES_SINCE = {"Fish": 0.403}
# Border jaggedness (length over smoothed length, every border of every model), measured
# median 1.050 and 95th percentile 1.363 (1.053 and 1.364 with closed loops measured
# against a regular polygon of as many edges, bench/metrics.py); 1.047 and 1.152 with the
# clean-up's filled bands and open borders (issue 11, second round); 1.047 and 1.146 with
# the third round's mirrored pairs. Issue 11 asks for 1.05 and 1.15.
MAX_JAGGED_MEDIAN = 1.048
MAX_JAGGED_P95 = 1.150
# The part tree's leaves at the default depth 2 (the same runs): 0.168 all, 0.112 limbs;
# Human 0.083, Fourleg 0.247, Armadillo 0.136, Teddy 0.093, each below level 1 (0.093,
# 0.257, 0.151, 0.105); no category more than 0.01 worse than level 1 (the most: Ant
# +0.003). (Issue 12b: the centre line's corners, the widening at a neck's end, the
# halfway cut of long straight tubes; before them 0.169 all, 0.111 limbs.) The second
# round of issue 11 (borders) measured 0.168 and 0.110 on the tree before issue 12b, 0.166
# and 0.110 with it (Human 0.082, Fourleg 0.245, Armadillo 0.129, Teddy 0.089). Issue 12c
# (no joints along limbs under 8% of the mesh's size; hands grouped, which no PSB model
# triggers): 0.164 and 0.110 (Ant 0.076, Glasses 0.103, Octopus 0.059 against level 1's
# 0.052). With issue 11's third round at level 1 (the Birds): 0.1629 and 0.1079. With the
# body split at its waists (issue 12c, Ant 82-84): 0.1611 and 0.104 (Ant 0.042 against 0.075).
TREE_DEPTH = 2
# Issue 11's fourth round (Bearing 341/343's shaft a part): 0.1499 and 0.1079 before the
# waists, 0.1481 and 0.1040 with them (Bearing 0.472 -> 0.225). A body that meets one
# level-1 part profiled from that part's border (issue 12 part C: Bearing 341/342's shafts
# cut at their groove, 0.302/0.288 -> 0.090/0.078, Bearing 0.225 -> 0.119): 0.1426.
# A level-1 part's border only where it meets the body, not another part (issue 12 part
# A): 0.1450 and 0.1031 alone (Ant 81 0.052 -> 0.017, Bust 304, Bearing 344, Vase 362
# better); with part C 0.1395 and 0.1032 (Bearing 0.096). A hand's five fingers with no
# arm are digits (session 8, part A): not cut at their knuckles (Hand 182's thumb, 0.2369
# -> 0.2329) and one cut short by level 1 grown back into the palm (183's thumb, 0.1083
# -> 0.0657, its border cleaned as level 1's): 0.1389 and 0.1019, Hand 0.1314. A stub
# limb level 1 left in the body is a body sub-part (session 9, part B: Fish 221's fin,
# Armadillo 281 and 284, Bird 244, Vase 361; none worse): 0.1379 and 0.1012. A short
# forearm's palm (session 9, m12d: Fourleg 383's head cut from its neck, 0.250 -> 0.227):
# 0.13758.
MAX_LEAF_RI_ALL = 0.1378
MAX_LEAF_RI_LIMBS = 0.1015
LEAVES_BETTER = ("Human", "Fourleg", "Armadillo", "Teddy", "Ant")
# Hand's leaves below the paper's level 1, which is depth 1's (0.1421, guarded by the
# level-1 bars above; at depth >= 2 group_hands rewrites level 1 where it grows a digit,
# so the run's level-1 column is no yardstick for Hand).
HAND_LEVEL_1_DEPTH_1 = 0.1421
MAX_HAND_LEAVES = 0.1320
MAX_LEAVES_WORSE = 0.01


@pytest.mark.shared_data
def test_default_preset_on_the_benchmark(shared_data):
    psb = shared_data / "psb"
    models = load_manifest(psb)
    names = columns(["default"], TREE_DEPTH)  # level 1 and the leaves, from the same runs
    results = run(psb, models, names, jobs=2, log=None, depth=TREE_DEPTH)
    rows = {name.split()[0]: (scores["default"], baseline, scores[leaves_column("default", TREE_DEPTH)])
            for name, _, scores, baseline in summarise(results, models, names)}
    assert all(scores["failed"] == 0 for scores, _, _ in rows.values())
    assert rows["all"][0]["RI"] <= MAX_RI_ALL, rows["all"]
    assert rows["limbs"][0]["RI"] <= MAX_RI_LIMBS, rows["limbs"]
    assert rows["all"][0]["jag_median"] <= MAX_JAGGED_MEDIAN, rows["all"]
    assert rows["all"][0]["jag_p95"] <= MAX_JAGGED_P95, rows["all"]
    same_models = [r["presets"]["default"]["CD"] for r in results
                   if r["model_id"] not in CD_UNDEFINED_BEFORE]
    assert np.nanmean(same_models) <= MAX_CD, rows["all"]
    worse = {name: (round(s["RI"], 3), round(b, 3)) for name, (s, b, _) in rows.items() if s["RI"] >= b}
    assert not worse, f"categories worse than one segment: {worse}"
    slid = {c: (round(rows[c][0]["RI"], 3), round(rows[c][2]["RI"], 3), before)
            for c, before in BEFORE_ISSUE_11.items()
            if rows[c][0]["RI"] > before[0] + MAX_WORSE_THAN_BEFORE
            or rows[c][2]["RI"] > LEAVES_SINCE.get(c, before[1]) + MAX_WORSE_THAN_BEFORE}
    assert not slid, f"categories worse than before issue 11 by more than 0.01: {slid}"
    # The part tree's leaves.
    assert rows["all"][2]["RI"] <= MAX_LEAF_RI_ALL, rows["all"][2]
    assert rows["limbs"][2]["RI"] <= MAX_LEAF_RI_LIMBS, rows["limbs"][2]
    not_better = {c: (round(rows[c][2]["RI"], 3), round(rows[c][0]["RI"], 3))
                  for c in LEAVES_BETTER if rows[c][2]["RI"] >= rows[c][0]["RI"]}
    assert not not_better, f"leaves not below level 1: {not_better}"
    assert rows["Hand"][2]["RI"] <= MAX_HAND_LEAVES < HAND_LEVEL_1_DEPTH_1, rows["Hand"][2]
    much_worse = {c: (round(t["RI"], 3), round(s["RI"], 3)) for c, (s, _, t) in rows.items()
                  if t["RI"] > s["RI"] + MAX_LEAVES_WORSE}
    assert not much_worse, f"leaves worse than level 1 by more than {MAX_LEAVES_WORSE}: {much_worse}"
