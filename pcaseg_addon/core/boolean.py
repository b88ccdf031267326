"""Boolean operations that split the main body from the parts (paper §2.5, Eq. 9-14)."""

import numpy as np

from .cores import by_slices


def split_body_and_parts(neighbourhoods, n_faces, tick=None):
    """Main body M and clean parts P_k from K labelled neighbourhoods N_1..N_K.

    Eq. 9/13 generalised to K parts: M = the union of all pairwise overlaps N_i . N_j,
    and P_k = N_k . not(N_j for j != k) (Eq. 12/14), which equals N_k . not M.
    The paper assumes the neighbourhoods cover the object (G = N_1 + ... + N_K); where
    they do not, the uncovered faces not(G) are neither a part nor an overlap, so they are
    added to the body: M = sum_{i<j} N_i N_j + not(G). With the paper's zero cut this
    changes nothing when G covers the mesh; with per-part cut levels the overlaps are
    empty and not(G) is the whole body.
    Returns labels: 0 for the body, k for faces of P_k (k = 1..K, in the input order).
    Face by face, so in slices of faces with tick() between them.
    """
    if not neighbourhoods:
        return np.zeros(n_faces, np.int64)

    def faces(rows):
        stack = np.vstack([hood[rows] for hood in neighbourhoods])
        count = stack.sum(0)
        body = (count >= 2) | (count == 0)
        owner = np.argmax(stack & ~body, axis=0)
        return np.where(body, 0, owner + 1).astype(np.int64)

    return by_slices(tick, n_faces, faces)
