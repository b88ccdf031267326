"""Body and parts from overlapping neighbourhoods (core/boolean.py, Eq. 9-14)."""

import numpy as np

from pcaseg_addon.core.boolean import split_body_and_parts


def _mask(n, faces):
    out = np.zeros(n, bool)
    out[list(faces)] = True
    return out


def test_overlaps_and_uncovered_faces_are_the_body():
    n1, n2 = _mask(10, range(0, 6)), _mask(10, range(4, 9))
    labels = split_body_and_parts([n1, n2], 10)
    np.testing.assert_array_equal(labels, [1, 1, 1, 1, 0, 0, 2, 2, 2, 0])


def test_three_neighbourhoods_keep_their_order_as_labels():
    hoods = [_mask(9, range(0, 3)), _mask(9, range(2, 6)), _mask(9, range(6, 8))]
    labels = split_body_and_parts(hoods, 9)
    np.testing.assert_array_equal(labels, [1, 1, 0, 2, 2, 2, 3, 3, 0])


def test_no_neighbourhood_means_all_body():
    np.testing.assert_array_equal(split_body_and_parts([], 4), np.zeros(4))


def test_the_papers_two_part_case_covering_the_mesh():
    # G = N1 + N2 covers everything: M = N1 . N2, P1 = N1 . not N2, P2 = N2 . not N1.
    n1, n2 = _mask(6, range(0, 4)), _mask(6, range(2, 6))
    labels = split_body_and_parts([n1, n2], 6)
    np.testing.assert_array_equal(labels == 0, n1 & n2)
    np.testing.assert_array_equal(labels == 1, n1 & ~n2)
    np.testing.assert_array_equal(labels == 2, n2 & ~n1)
