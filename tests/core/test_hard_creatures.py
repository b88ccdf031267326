"""Accuracy guard on the 40 hard creatures of issue 11 (bench/hard_creatures.py): the
reached scores may not slide back. Measured values are in bench/README and the report."""

import numpy as np

from bench.hard_creatures import score, summary

# `python -m bench.hard_creatures` measured: mean RI 0.0278, right part count 36/40 (4
# under), body keeps >= 90 % on 38/40 (min 0.89), mirrored >= 95 % on 29/30 (min 0.929);
# with the border clean-up's filled islands and open borders (issue 11, second round):
# mean RI 0.0246, 36/40, body 39/40 (min 0.89, creature 25: six limbs on a small body,
# each cut a little into it), mirrored 30/30 (min 0.972); with mirrored pairs of
# about the same size cut to what both sides have (issue 11, third round): mean RI
# 0.0232, 36/40, body 40/40 (min 0.93), mirrored 30/30 (min 0.972).
# Issue 11 asks for <= 0.04, >= 36, all 40 and all 30.
MAX_MEAN_RI = 0.0235
MIN_RIGHT_COUNT = 36
MIN_BODY_OK = 40
MIN_BODY_KEPT = 0.92
MIN_MIRRORED_OK = 30
MIN_MIRRORED = 0.95


def test_forty_hard_creatures():
    rows = [score(index) for index in range(40)]
    s = summary(rows)
    assert s["mean_ri"] <= MAX_MEAN_RI, s
    assert s["right"] >= MIN_RIGHT_COUNT, s
    assert s["body_ok"] >= MIN_BODY_OK and s["min_body"] >= MIN_BODY_KEPT, s
    assert s["mirrored_ok"] >= MIN_MIRRORED_OK, s
    assert s["min_mirrored"] >= MIN_MIRRORED, s
