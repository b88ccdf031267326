"""Accuracy guard on the 40 hard creatures of issue 11 (bench/hard_creatures.py): the
reached scores may not slide back. Measured values are in bench/README and the report."""

import numpy as np

from bench.hard_creatures import score, summary

# measured at the commit that added this test: see the module docstring of bench.hard_creatures
MAX_MEAN_RI = 0.035
MIN_RIGHT_COUNT = 36
MIN_BODY_OK = 38
MIN_BODY_KEPT = 0.85
MIN_MIRRORED_OK = 28


def test_forty_hard_creatures():
    rows = [score(index) for index in range(40)]
    s = summary(rows)
    assert s["mean_ri"] <= MAX_MEAN_RI, s
    assert s["right"] >= MIN_RIGHT_COUNT, s
    assert s["body_ok"] >= MIN_BODY_OK and s["min_body"] >= MIN_BODY_KEPT, s
    assert s["mirrored_ok"] >= MIN_MIRRORED_OK, s
    assert np.isfinite(s["min_mirrored"])
